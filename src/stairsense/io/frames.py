"""One :class:`~stairsense.types.Frame` from the files of one observation (SPEC input)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stairsense.errors import InputError
from stairsense.geometry.frames import camera_from_lidar
from stairsense.io.camera import read_camera
from stairsense.io.color import COLOR_SUFFIXES, read_color
from stairsense.io.depth import read_depth
from stairsense.io.pclzf import read_pclzf_color, read_pclzf_depth
from stairsense.io.pointcloud import intrinsics_from_organized, read_point_cloud
from stairsense.types import Frame

DEPTH_SUFFIXES = (".png", ".npy")
CLOUD_SUFFIXES = (".pcd", ".ply")
PCLZF_DEPTH_SUFFIX = "_depth.pclzf"
CAMERA_SUFFIX = ".camera.json"
# The frames a point cloud file's points may be in: SPEC's camera frame (x right, y down,
# z forward), or a LiDAR's own (x forward, y left, z up; ROS REP 103), turned to it.
CLOUD_FRAMES = ("camera", "lidar")
# An organized cloud becomes a depth image when a pinhole camera reprojects it this well.
MAX_FIT_RMS_PX = 0.5


def frame_stem(path) -> Path:
    """The path shared by a frame's files: ``d/scene_0007`` for ``d/scene_0007.depth.png``,
    ``d/scene`` for ``d/scene.png``; companions are ``<stem>.camera.json``,
    ``<stem>.color.png`` (or ``.color.jpg``)."""
    path = Path(path)
    return path.with_name(path.stem.removesuffix(".depth"))


def _companion(stem: Path, suffixes) -> Path | None:
    """The first existing file ``<stem><suffix>``, or None."""
    candidates = (stem.with_name(stem.name + suffix) for suffix in suffixes)
    return next((c for c in candidates if c.is_file()), None)


def _read_any_color(path, shape: tuple[int, int]) -> np.ndarray:
    if Path(path).suffix.lower() == ".pclzf":
        return read_pclzf_color(path, shape)
    return read_color(path, shape)


def _image_frame(path, camera_path, color_path, index: int) -> Frame:
    stem = frame_stem(path)
    if camera_path is None:
        camera_path = _companion(stem, (CAMERA_SUFFIX,))
        if camera_path is None:
            raise InputError(f"no camera file: expected {stem.name}{CAMERA_SUFFIX} beside it",
                             path)
    intrinsics = read_camera(camera_path)
    depth = read_depth(path, intrinsics)
    if color_path is None:
        color_path = _companion(stem, tuple(".color" + s for s in COLOR_SUFFIXES))
    color = None if color_path is None else _read_any_color(color_path, depth.shape)
    return Frame(depth_m=depth, intrinsics=intrinsics, color=color, source=str(path),
                 index=index)


def _cloud_frame(path, camera_path, color_path, index: int, cloud_frame: str) -> Frame:
    if color_path is not None:
        raise InputError("a point cloud carries its own colours; colour files go with depth "
                         "images", color_path)
    cloud = read_point_cloud(path)
    if camera_path is None:
        camera_path = _companion(frame_stem(path), (CAMERA_SUFFIX,))
    gravity = None if camera_path is None else read_camera(camera_path).gravity
    if cloud_frame == "lidar":
        cloud.points_m = camera_from_lidar(cloud.points_m)
        gravity = None if gravity is None else tuple(camera_from_lidar(gravity))
    if cloud.organized_shape is not None:
        grid = cloud.points_m.reshape(*cloud.organized_shape, 3)
        intrinsics, rms_px = intrinsics_from_organized(grid)
        if intrinsics is not None and rms_px < MAX_FIT_RMS_PX:
            depth = np.where(np.isfinite(grid).all(axis=2), grid[..., 2], np.float32(np.nan))
            color = None if cloud.colors is None else cloud.colors.reshape(grid.shape)
            return Frame(depth_m=depth, intrinsics=intrinsics.with_gravity(gravity),
                         color=color, source=str(path), index=index)
    points = cloud.points_m
    # NaN and, for some writers (e.g. libfreenect2 registration), the origin mean no point.
    valid = np.isfinite(points).all(axis=1) & (points != 0).any(axis=1)
    if not valid.any():
        raise InputError("point cloud has no valid points", path)
    return Frame(points_m=points[valid], gravity=gravity, source=str(path), index=index)


def _pclzf_frame(path, camera_path, color_path, index: int) -> Frame:
    name = Path(path).name
    if not name.endswith(PCLZF_DEPTH_SUFFIX):
        raise InputError(f"a PCLZF frame is read from its *{PCLZF_DEPTH_SUFFIX} file", path)
    prefix = Path(path).with_name(name.removesuffix(PCLZF_DEPTH_SUFFIX))
    xml_path = camera_path or prefix.with_name(prefix.name + ".xml")
    depth, intrinsics = read_pclzf_depth(path, xml_path)
    if color_path is None:
        color_path = _companion(prefix, ("_rgb.pclzf",))
    color = None if color_path is None else _read_any_color(color_path, depth.shape)
    return Frame(depth_m=depth, intrinsics=intrinsics, color=color, source=str(path),
                 index=index)


def load_frame(depth_path, camera_path=None, color_path=None, index: int = 0,
               cloud_frame: str = "camera") -> Frame:
    """Load one frame; the kind of input is chosen by the suffix of ``depth_path``.

    - ``.png`` / ``.npy`` depth image: the camera JSON is ``camera_path`` or
      ``<stem>.camera.json`` beside it (required); colour is ``color_path`` or
      ``<stem>.color.png`` / ``.color.jpg`` when present (see :func:`frame_stem`).
    - ``.pcd`` / ``.ply`` point cloud: an organized cloud that a pinhole camera reprojects
      within :data:`MAX_FIT_RMS_PX` becomes a depth frame with the fitted intrinsics and
      the cloud's colours; any other cloud an unorganized frame of its valid points
      (finite, not the origin). A camera JSON (``camera_path`` or beside the cloud), when
      present, gives only gravity. ``cloud_frame`` (:data:`CLOUD_FRAMES`) is the frame of
      the cloud's points and of that gravity: ``"lidar"`` turns both from a LiDAR's own
      axes (x forward, y left, z up) to the camera frame, the LiDAR's x axis the optical
      axis.
    - ``*_depth.pclzf`` (PCL ImageGrabber): intrinsics from the ImageGrabber XML
      ``camera_path`` or ``<prefix>.xml`` beside it; colour from ``color_path`` or
      ``<prefix>_rgb.pclzf``.

    ``index`` is stored as the frame number. Every problem with the files raises
    :class:`InputError` naming the file.
    """
    if cloud_frame not in CLOUD_FRAMES:
        raise ValueError(f"unknown cloud frame {cloud_frame!r}; choose from "
                         f"{', '.join(CLOUD_FRAMES)}")
    if not Path(depth_path).exists():  # before looking for its companions
        raise InputError("cannot read file (no such file)", depth_path)
    suffix = Path(depth_path).suffix.lower()
    if suffix in DEPTH_SUFFIXES:
        return _image_frame(depth_path, camera_path, color_path, index)
    if suffix in CLOUD_SUFFIXES:
        return _cloud_frame(depth_path, camera_path, color_path, index, cloud_frame)
    if suffix == ".pclzf":
        return _pclzf_frame(depth_path, camera_path, color_path, index)
    raise InputError(f"unsupported input '{suffix}' (expected .png, .npy, .pcd, .ply or "
                     f"{PCLZF_DEPTH_SUFFIX})", depth_path)
