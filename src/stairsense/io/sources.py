"""Sources: where a sequence of frames comes from. Every source yields :class:`Frame`s in
order, numbered from 0, and says how many it holds when it knows.

- :class:`FileSource`: depth images (``.png`` / ``.npy`` with their camera JSON), point
  clouds (``.pcd`` / ``.ply``) and PCL ``*_depth.pclzf`` frames, from a folder, an input
  list file or single paths (read by :func:`stairsense.io.load_frame`).
- :class:`SimSource` (``sim:PRESET``): frames rendered by the simulator as they are needed
  (needs the ``sim`` extra).
- :class:`stairsense.io.ros2bag.Ros2BagSource`: depth images of a ROS 2 bag (``ros``
  extra).
- :class:`stairsense.io.realsense.RealSenseSource`: a live RealSense camera, or its
  ``.bag`` / ``.db3`` recordings (``realsense`` extra).

:func:`open_source` turns a SOURCE argument of ``stairsense run`` into one of them.
"""

from __future__ import annotations

import shlex
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

from stairsense.errors import InputError
from stairsense.io._files import read_text
from stairsense.io.frames import (
    CAMERA_SUFFIX,
    CLOUD_SUFFIXES,
    DEPTH_SUFFIXES,
    PCLZF_DEPTH_SUFFIX,
    frame_stem,
    load_frame,
)
from stairsense.types import Frame

SIM_PREFIX = "sim:"
LIST_SUFFIXES = (".txt", ".list")


@runtime_checkable
class Source(Protocol):
    """An ordered sequence of frames. ``name`` says what it is (for messages);
    ``frames_total`` is the number of frames, or None where unknown (a live camera).
    Iterating yields the frames; a file that cannot be read raises :class:`InputError`
    naming it, after the frames before it."""

    name: str
    frames_total: int | None

    def __iter__(self) -> Iterator[Frame]: ...


def parse_input_list(text: str, folder: Path, path=None) -> list[tuple[Path, Path | None]]:
    """The (depth, camera or None) pairs of an input list's ``text``: one
    ``depth_path [camera_path]`` a line (shell-style quoting; blank lines and ``#``
    comments ignored), paths relative to ``folder``; InputError naming ``path`` and the
    line of a malformed line."""
    inputs = []
    for number, line in enumerate(text.splitlines(), start=1):
        try:
            fields = shlex.split(line, comments=True)
        except ValueError as err:
            raise InputError(f"line {number}: {err}", path) from None
        if len(fields) > 2:
            raise InputError(f"line {number}: expected 'depth_path [camera_path]', got "
                             f"{len(fields)} fields", path)
        if fields:
            depth, *camera = (folder / f for f in fields)
            inputs.append((depth, camera[0] if camera else None))
    return inputs


def read_input_list(path: Path) -> list[tuple[Path, Path | None]]:
    """The (depth, camera or None) pairs of the input list file ``path``."""
    return parse_input_list(read_text(path), path.parent, path)


def is_frame_file(path: Path, camera: Path | None = None) -> bool:
    """A file a folder source takes as a frame: a point cloud, a PCL ``*_depth.pclzf``
    frame, or a depth image (``.png`` / ``.npy``) with its ``<stem>.camera.json`` beside
    it; given a ``camera`` JSON for all, any depth image but the colour and label images
    (``<stem>.color.png``, ``<stem>.labels.png``) that share the depth images' suffixes."""
    name = path.name.lower()
    if name.endswith(PCLZF_DEPTH_SUFFIX) or path.suffix.lower() in CLOUD_SUFFIXES:
        return True
    if path.suffix.lower() not in DEPTH_SUFFIXES:
        return False
    if camera is not None:
        return not path.stem.lower().endswith((".color", ".labels"))
    stem = frame_stem(path)
    return stem.with_name(stem.name + CAMERA_SUFFIX).is_file()


class FileSource:
    """Frames read from files: ``inputs`` (depth path, camera path or None) in order;
    ``camera`` is the camera JSON of the inputs that name none (default: the one beside
    each file); ``cloud_frame`` the frame of point cloud files' points
    (:data:`~stairsense.io.frames.CLOUD_FRAMES`)."""

    def __init__(self, inputs: Sequence[tuple[Path, Path | None]], camera: Path | None = None,
                 name: str = "files", cloud_frame: str = "camera"):
        self.inputs = list(inputs)
        self.camera = camera
        self.name = name
        self.cloud_frame = cloud_frame
        self.frames_total = len(self.inputs)

    @classmethod
    def from_folder(cls, folder: Path, camera: Path | None = None,
                    cloud_frame: str = "camera") -> FileSource:
        """Every frame file of ``folder`` (:func:`is_frame_file`), in sorted name order."""
        paths = sorted(p for p in Path(folder).iterdir()
                       if p.is_file() and is_frame_file(p, camera))
        if not paths:
            raise InputError("folder holds no depth images with a camera JSON, point clouds "
                             "or *_depth.pclzf frames", folder)
        return cls([(p, None) for p in paths], camera, name=f"folder {folder}",
                   cloud_frame=cloud_frame)

    def __iter__(self) -> Iterator[Frame]:
        for index, (depth, camera) in enumerate(self.inputs):
            yield load_frame(depth, camera or self.camera, index=index,
                             cloud_frame=self.cloud_frame)


class SimSource:
    """``n`` frames of simulator preset ``preset`` (seed ``seed``), rendered one by one;
    a walk preset (``walk-up``, ``walk-down``) is one 30 fps sequence."""

    def __init__(self, preset: str, n: int, seed: int = 0, camera: str | None = None):
        from stairsense.sim.generate import CAMERA_PRESETS, PRESETS

        if preset not in PRESETS:
            raise InputError(f"unknown simulator preset {preset!r}; choose from "
                             f"{', '.join(PRESETS)}", SIM_PREFIX + preset)
        if camera is not None and camera not in CAMERA_PRESETS:
            raise InputError(f"unknown camera {camera!r}; choose from "
                             f"{', '.join(CAMERA_PRESETS)}", SIM_PREFIX + preset)
        self.preset, self.n, self.seed, self.camera = preset, n, seed, camera
        self.name = f"{SIM_PREFIX}{preset} (seed {seed})"
        self.frames_total = n

    def __iter__(self) -> Iterator[Frame]:
        from stairsense.sim.generate import iter_frames

        for sim in iter_frames(self.seed, self.n, self.preset, camera=self.camera):
            yield sim.frame


def open_source(spec: str, camera: Path | None = None, n: int = 90, seed: int = 0,
                sim_camera: str | None = None, topics: dict | None = None,
                realsense: dict | None = None, cloud_frame: str = "camera") -> Source:
    """The source a ``stairsense run`` SOURCE names: ``sim:PRESET`` (``n`` frames of seed
    ``seed``, camera preset ``sim_camera``), ``realsense[:SERIAL]`` (a live camera) or a
    RealSense recording (``.bag``, ``.db3``; ``realsense``: RealSenseSource options), a ROS
    2 bag (a rosbag2 folder, an ``.mcap`` or ``.db3`` file; ``topics``: its topic keywords,
    ``depth_topic``, ``imu_topic``, ``gyro_topic`` and the like, where given), a folder, an
    input list file (``.txt`` / ``.list``) or one frame file.
    ``camera``: the camera JSON of file inputs that have none beside them;
    ``cloud_frame``: the frame of point cloud files (:class:`FileSource`). InputError
    naming the source when it is none of these."""
    from stairsense.io.realsense import LIVE, RECORDING_SUFFIXES, RealSenseSource
    from stairsense.io.ros2bag import Ros2BagSource, is_ros2_bag

    if spec.startswith(SIM_PREFIX):
        return SimSource(spec[len(SIM_PREFIX):], n, seed, sim_camera)
    if spec == LIVE or spec.startswith(LIVE + ":"):
        return RealSenseSource(serial=spec[len(LIVE) + 1:] or None, **(realsense or {}))
    path = Path(spec)
    if path.is_file() and path.suffix.lower() in RECORDING_SUFFIXES:
        # A .db3 is a librealsense recording or a ROS 2 bag (realsense-ros): try the one,
        # then the other; the source's name says which it was.
        try:
            return RealSenseSource(recording=path, **(realsense or {}))
        except (InputError, ImportError):
            if path.suffix.lower() == ".bag":
                raise
    if is_ros2_bag(path):
        return Ros2BagSource(path, **(topics or {}))
    if path.is_dir():
        return FileSource.from_folder(path, camera, cloud_frame)
    if not path.exists():
        raise InputError("no such file or folder (a SOURCE is realsense[:SERIAL], a "
                         "recording or ROS 2 bag, a folder, an input list, a frame file or "
                         "sim:PRESET)", path)
    if path.suffix.lower() in LIST_SUFFIXES:
        return FileSource(read_input_list(path), camera, name=f"list {path}",
                          cloud_frame=cloud_frame)
    return FileSource([(path, None)], camera, name=str(path), cloud_frame=cloud_frame)
