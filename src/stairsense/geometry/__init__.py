"""Geometry the methods share: depth to points, the floor frame, rigid transforms."""

from stairsense.geometry.frames import (
    camera_to_floor,
    floor_from_camera_rotation,
    gravity_from_rotation,
    rotation_from_pitch_roll,
)
from stairsense.geometry.pointcloud import (
    depth_to_points,
    normalized_coordinates,
    pixel_rays,
    project_points,
    voxel_downsample,
)

__all__ = [
    "camera_to_floor",
    "depth_to_points",
    "floor_from_camera_rotation",
    "gravity_from_rotation",
    "normalized_coordinates",
    "pixel_rays",
    "project_points",
    "rotation_from_pitch_roll",
    "voxel_downsample",
]
