"""Spinning multi-beam LiDAR scans of simulator scenes (Ouster OS0 / OS1-like scanners).

A scan is what such a sensor's driver publishes, one return per beam and firing, organized
as (rings, columns): row 0 is the highest beam, column 0 looks straight back and the
columns turn counter-clockwise seen from above (the forward firing is the middle column).
Points are in the **camera frame** of SPEC (x right, y down, z forward, the optical axis
being the LiDAR's x axis), so that every method reads them as it reads any cloud; a file
in the LiDAR's own frame (x forward, y left, z up) is read with ``--cloud-frame lidar``.
The truth of a scan is that of a virtual pinhole camera at the LiDAR's pose, its optical
axis the LiDAR's x axis, 120 deg across, whose ideal depth is kept only between the
lowest and the highest beam's elevation: what the LiDAR's beams sweep, 60 deg to either
side of straight ahead (the forward sector the detectors look at, see
:func:`stairsense.geometry.organized.ring_grid`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stairsense.geometry import normalized_coordinates
from stairsense.geometry.frames import camera_from_lidar
from stairsense.sim.render import CameraPose, Lighting, Renderer
from stairsense.sim.truth import frame_truth
from stairsense.types import CameraIntrinsics, Frame

TRUTH_HALF_FOV_DEG = 60.0  # azimuth either side, of the virtual camera that judges what a scan sees
MIN_RETURN_COS = 0.05      # no return from surfaces hit at more than ~87 deg incidence


@dataclass(frozen=True)
class LidarModel:
    """A spinning LiDAR: ``rings`` beams spread evenly over ``elevation_deg`` (lowest,
    highest), leaving from a circle of radius ``beam_origin_m`` about the spin axis, each
    at its firing's azimuth (as Ouster's beams do: the driver's points are measured from
    the sensor's origin), ``columns`` firings per revolution, Gaussian range noise
    ``range_sigma_m`` (one sigma), returns from ``min_range_m`` to ``max_range_m``, a share
    ``dropout`` of them lost at random."""

    name: str
    rings: int
    elevation_deg: tuple[float, float]
    columns: int
    range_sigma_m: float
    beam_origin_m: float = 0.0
    min_range_m: float = 0.3
    max_range_m: float = 50.0
    dropout: float = 0.01

    def azimuths(self) -> np.ndarray:
        """(columns,) firing azimuths (rad, counter-clockwise from forward), from straight
        back turning counter-clockwise."""
        return np.pi - 2.0 * np.pi * np.arange(self.columns) / self.columns

    def ray_directions(self) -> np.ndarray:
        """(rings, columns, 3) unit beam directions in the LiDAR frame (x forward, y left,
        z up), rows from the highest beam down, columns as :meth:`azimuths`."""
        elevation = np.radians(np.linspace(self.elevation_deg[1], self.elevation_deg[0],
                                           self.rings))
        azimuth = self.azimuths()
        ce, se = np.cos(elevation)[:, None], np.sin(elevation)[:, None]
        return np.stack(np.broadcast_arrays(ce * np.cos(azimuth), ce * np.sin(azimuth), se),
                        axis=-1)

    def beam_origins(self) -> np.ndarray:
        """(rings, columns, 3) LiDAR-frame points the beams leave from (see the class)."""
        azimuth = self.azimuths()
        origin = self.beam_origin_m * np.stack([np.cos(azimuth), np.sin(azimuth),
                                                np.zeros(self.columns)], axis=-1)
        return np.broadcast_to(origin, (self.rings, self.columns, 3))

    def truth_intrinsics(self) -> CameraIntrinsics:
        """The virtual pinhole camera whose view decides what a scan's truth counts as
        visible (about 0.25 deg per pixel): 120 deg across, and tall enough that its
        corners reach the beams' elevations (a pinhole's rows span less elevation aside
        than ahead); :func:`scan_frame` keeps its depth only within the beams' spread."""
        f = 230.0
        half_w = f * np.tan(np.radians(TRUTH_HALF_FOV_DEG))
        aside = 1.0 / np.cos(np.radians(TRUTH_HALF_FOV_DEG))
        up = f * aside * np.tan(np.radians(max(self.elevation_deg[1], 0.0)))
        down = f * aside * np.tan(np.radians(max(-self.elevation_deg[0], 0.0)))
        width, height = int(2 * np.ceil(half_w)), int(np.ceil(up) + np.ceil(down))
        return CameraIntrinsics(width, height, f, f, (width - 1) / 2, float(np.ceil(up)))

    def swept(self, intrinsics: CameraIntrinsics) -> np.ndarray:
        """(H, W) bool: the pixels of a camera at the LiDAR's pose (optical axis along its
        x axis) whose rays lie between the lowest and the highest beam's elevation."""
        x, y = normalized_coordinates(intrinsics)
        elevation = np.degrees(np.arctan2(-y[:, None], np.hypot(x[None, :], 1.0)))
        return (elevation >= self.elevation_deg[0]) & (elevation <= self.elevation_deg[1])


# Ouster's models (datasheet precision about 1-3 cm; beam origins 15.8 mm out on the OS1,
# 27.7 mm on the OS0, its calibration's lidar_origin_to_beam_origin_mm): the OS1 for robots
# that look ahead, the OS0's 90 deg for ones that look down.
LIDARS = {m.name: m for m in [
    LidarModel("os1-128", 128, (-22.5, 22.5), 1024, 0.015, 0.0158),
    LidarModel("os1-64", 64, (-22.5, 22.5), 1024, 0.015, 0.0158),
    LidarModel("os0-128", 128, (-45.0, 45.0), 1024, 0.02, 0.0277),
]}


def lidar_pose(rng: np.random.Generator, pose: CameraPose) -> CameraPose:
    """A LiDAR mounted where ``pose`` puts a camera, but level as a LiDAR is mounted (a
    degree or two of error) instead of pitched towards the stairs."""
    return CameraPose(position_m=pose.position_m, yaw_deg=pose.yaw_deg,
                      pitch_down_deg=float(np.clip(rng.normal(0.0, 1.5), -5.0, 5.0)),
                      roll_deg=float(np.clip(rng.normal(0.0, 1.0), -3.0, 3.0)))


def scan(renderer: Renderer, pose: CameraPose, model: LidarModel,
         rng: np.random.Generator) -> np.ndarray:
    """One revolution of ``model`` at ``pose`` (the LiDAR's x axis along the pose's optical
    axis): (rings, columns, 3) float32 camera-frame points, NaN where no return came."""
    camera_dirs = camera_from_lidar(model.ray_directions().reshape(-1, 3))
    camera_origins = camera_from_lidar(model.beam_origins().reshape(-1, 3))
    world_from_camera = pose.world_from_camera()
    world_dirs = camera_dirs @ world_from_camera.T
    t_hit, normals = renderer.cast_rays(
        np.asarray(pose.position_m, float) + camera_origins @ world_from_camera.T, world_dirs)
    cos_incidence = np.abs(np.einsum("ij,ij->i", normals, world_dirs))
    ok = (np.isfinite(t_hit) & (t_hit >= model.min_range_m) & (t_hit <= model.max_range_m)
          & (cos_incidence >= MIN_RETURN_COS) & (rng.random(len(t_hit)) >= model.dropout))
    measured = np.where(ok, t_hit + rng.normal(0.0, model.range_sigma_m, len(t_hit)), np.nan)
    points = camera_origins + camera_dirs * measured[:, None]
    return points.astype(np.float32).reshape(model.rings, model.columns, 3)


def scan_frame(scene, renderer: Renderer, pose: CameraPose, model: LidarModel,
               rng: np.random.Generator, source: str, index: int):
    """A scan of ``scene`` as an unorganized Frame (its returns), with the truth of the
    virtual camera (:meth:`LidarModel.truth_intrinsics`) at ``pose``: (frame, truth report,
    labels of the virtual camera's view)."""
    points = scan(renderer, pose, model, rng).reshape(-1, 3)
    intrinsics = model.truth_intrinsics()
    render = renderer.render(pose, intrinsics, Lighting.sample(rng), rng)
    render.depth_ideal_m[~model.swept(intrinsics)] = np.nan
    labels, report, extra = frame_truth(scene, renderer, pose, intrinsics, render)
    extra.update(sensor=model.name, lidar_rings=model.rings, lidar_columns=model.columns)
    report.source, report.frame, report.extra = source, index, {"truth": extra}
    frame = Frame(points_m=points[np.isfinite(points).all(axis=1)], source=source, index=index)
    return frame, report, labels
