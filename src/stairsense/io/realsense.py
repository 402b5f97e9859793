"""Frames from Intel RealSense cameras and their recordings, through pyrealsense2 (the
``realsense`` extra; Debian's ``libusb-1.0-0``).

:class:`RealSenseSource` streams a live camera (``serial`` to choose one; depth, colour
aligned to depth and the accelerometer where the camera has one, by default the D435i's
recommended 848x480 at 30 fps) or plays a recording back (``recording``: a ``.bag`` as the
RealSense Viewer records, or a ``.db3`` as librealsense 2.59+ records) as fast as it is
read, with the intrinsics, depth units and IMU the recording holds. The RealSense
post-processing filters a user expects run on the depth, in librealsense's recommended
order: ``decimation``, ``spatial``, ``temporal``, ``hole-filling``. Gravity is the opposite
of the latest accelerometer sample (at rest it reads +g upwards, in the depth optical
frame on the D435i).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from stairsense._extras import require
from stairsense.errors import InputError
from stairsense.types import CameraIntrinsics, Frame

FILTERS = ("decimation", "spatial", "temporal", "hole-filling")
RECORDING_SUFFIXES = (".bag", ".db3")
LIVE = "realsense"
WAIT_MS = 5000  # a live camera's longest pause between frames
PLAYBACK_WAIT_MS = 1000


class RealSenseSource:
    """A live RealSense camera (``recording`` None) or a RealSense recording, as Frames."""

    def __init__(self, recording=None, serial: str | None = None, width: int = 848,
                 height: int = 480, fps: int = 30, color: bool = True,
                 filters: Sequence[str] = ()):
        self.rs = require("pyrealsense2", "RealSense input", "realsense")
        unknown = [f for f in filters if f not in FILTERS]
        if unknown:
            raise InputError(f"unknown RealSense filter(s) {', '.join(unknown)}; choose from "
                             f"{', '.join(FILTERS)}", LIVE)
        self.recording = None if recording is None else Path(recording)
        self.serial, self.width, self.height, self.fps = serial, width, height, fps
        self.color, self.filters = color, tuple(filters)
        self.frames_total = None  # live, or a recording played until it ends
        self._where = self.recording or LIVE
        if self.recording is None:
            devices = self.rs.context().query_devices()
            serials = [d.get_info(self.rs.camera_info.serial_number) for d in devices]
            if not serials:
                raise InputError("no RealSense device found (is it plugged in, and may this "
                                 "user open USB devices?)", LIVE)
            if serial is not None and serial not in serials:
                raise InputError(f"no RealSense device with serial {serial}; found "
                                 f"{', '.join(serials)}", LIVE)
            self.name = f"RealSense {serial or serials[0]} (live)"
        else:
            if not self.recording.is_file():
                raise InputError("no such file", self.recording)
            reason = _playback_problem(self.rs, self.recording)
            if reason is not None:
                raise InputError(f"librealsense cannot play it back ({reason})", self.recording)
            self.name = f"librealsense recording {self.recording}"

    def _start(self):
        rs = self.rs
        pipeline, config = rs.pipeline(), rs.config()
        if self.recording is not None:
            config.enable_device_from_file(str(self.recording), repeat_playback=False)
        else:
            if self.serial is not None:
                config.enable_device(self.serial)
            config.enable_stream(rs.stream.depth, self.width, self.height, rs.format.z16,
                                 self.fps)
            if self.color:
                config.enable_stream(rs.stream.color, self.width, self.height,
                                     rs.format.rgb8, self.fps)
            if self._has_accelerometer():  # a D435i; a D435 has none
                config.enable_stream(rs.stream.accel)
        try:
            if self.recording is None:
                pipeline.start(config)
            else:
                # Not in real time from the first frame on (a real-time playback skips the
                # frames a busy reader has not taken yet), and paused until every sensor
                # has started (else the first frame of one stream may go to a sensor not
                # yet started and be lost). The pipeline starts the device the config
                # resolved: the context holds one playback device per file.
                playback = config.resolve(rs.pipeline_wrapper(pipeline)).get_device().as_playback()
                playback.set_real_time(False)
                playback.pause()
                pipeline.start(config)
                playback.resume()
        except RuntimeError as err:
            raise InputError(f"librealsense cannot open it ({' '.join(str(err).split())})",
                             self._where) from None
        return pipeline

    def _has_accelerometer(self) -> bool:
        for device in self.rs.context().query_devices():
            if self.serial in (None, device.get_info(self.rs.camera_info.serial_number)):
                return any(s.is_motion_sensor() for s in device.query_sensors())
        return False

    def _filters(self):
        rs = self.rs
        make = {"decimation": rs.decimation_filter, "spatial": rs.spatial_filter,
                "temporal": rs.temporal_filter, "hole-filling": rs.hole_filling_filter}
        return [make[name]() for name in FILTERS if name in self.filters]

    def __iter__(self) -> Iterator[Frame]:
        rs = self.rs
        pipeline = self._start()
        align = rs.align(rs.stream.depth)
        filters = self._filters()
        wait = WAIT_MS if self.recording is None else PLAYBACK_WAIT_MS
        try:
            yield from self._frames(pipeline, align, filters, wait)
        except RuntimeError as err:
            raise InputError(f"librealsense failed ({' '.join(str(err).split())})",
                             self._where) from None
        finally:
            pipeline.stop()

    def _frames(self, pipeline, align, filters, wait: int) -> Iterator[Frame]:
        rs, gravity, index = self.rs, None, 0
        while True:
            ok, frames = pipeline.try_wait_for_frames(wait)
            if not ok:
                if self.recording is not None:
                    return  # the end of the recording
                raise InputError(f"no frame from the camera within {wait} ms", LIVE)
            accel = frames.first_or_default(rs.stream.accel)
            if accel:
                a = accel.as_motion_frame().get_motion_data()
                gravity = -np.array([a.x, a.y, a.z], dtype=float)
            if frames.get_color_frame():
                frames = align.process(frames)
            depth = frames.get_depth_frame()
            if not depth:
                continue
            for f in filters:
                depth = f.process(depth)
            yield self._frame(depth.as_depth_frame(), frames.get_color_frame(), gravity,
                              frames.get_timestamp() / 1000.0, index)
            index += 1

    def _frame(self, depth, color, gravity, timestamp_s: float, index: int) -> Frame:
        import cv2

        k = depth.profile.as_video_stream_profile().get_intrinsics()
        scale = depth.get_units()
        intrinsics = CameraIntrinsics(k.width, k.height, k.fx, k.fy, k.ppx, k.ppy, scale)
        depth_m = np.asanyarray(depth.get_data()).astype(np.float32) * np.float32(scale)
        rgb = None
        if color:
            rgb = np.asanyarray(color.get_data())
            if color.profile.format() == self.rs.format.bgr8:
                rgb = rgb[..., ::-1]
            if rgb.ndim != 3 or rgb.shape[2] != 3:
                rgb = None
            elif rgb.shape[:2] != depth_m.shape:  # after decimation
                rgb = cv2.resize(rgb, (k.width, k.height), interpolation=cv2.INTER_AREA)
        return Frame(depth_m=depth_m, intrinsics=intrinsics,
                     color=None if rgb is None else np.ascontiguousarray(rgb, np.uint8),
                     gravity=gravity, timestamp_s=timestamp_s,
                     source=self.name, index=index)


def _playback_problem(rs, path: Path) -> str | None:
    """Why librealsense cannot play ``path`` back, or None when it can."""
    context = rs.context()
    try:
        context.load_device(str(path))
    except RuntimeError as err:
        return " ".join(str(err).split())
    context.unload_device(str(path))
    return None

