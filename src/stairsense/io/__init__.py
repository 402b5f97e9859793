"""File formats: camera JSON, depth PNG/NPY, colour PNG/JPEG, PCD/PLY clouds, PCL PCLZF."""

from stairsense.io.camera import read_camera, write_camera
from stairsense.io.color import read_color, write_color
from stairsense.io.depth import read_depth, write_depth_npy, write_depth_png
from stairsense.io.frames import frame_stem, load_frame
from stairsense.io.pclzf import read_pclzf_color, read_pclzf_depth
from stairsense.io.pointcloud import (
    PointCloud,
    intrinsics_from_organized,
    read_point_cloud,
    write_point_cloud,
)

__all__ = [
    "PointCloud",
    "frame_stem",
    "intrinsics_from_organized",
    "load_frame",
    "read_camera",
    "read_color",
    "read_depth",
    "read_pclzf_color",
    "read_pclzf_depth",
    "read_point_cloud",
    "write_camera",
    "write_color",
    "write_depth_npy",
    "write_depth_png",
    "write_point_cloud",
]
