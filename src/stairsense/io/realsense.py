"""Frames from Intel RealSense cameras and their recordings, through pyrealsense2 (the
``realsense`` extra; Debian's ``libusb-1.0-0``).

:class:`RealSenseSource` streams a live camera (``serial`` to choose one; depth, colour
aligned to depth and the accelerometer and gyroscope where the camera has them, by
default the D435i's recommended 848x480 at 30 fps) or plays a recording back
(``recording``: a ``.bag`` as the RealSense Viewer records, or a ``.db3`` as librealsense
2.59+ records) as fast as it is read, with the intrinsics, depth units and IMU the recording holds. The RealSense
post-processing filters a user expects run on the depth, in librealsense's recommended
order: ``decimation``, ``spatial``, ``temporal``, ``hole-filling``, the spatial and temporal
ones on disparity as the RealSense Viewer runs them (:func:`filter_chain`). Gravity is the
opposite of the accelerometer's samples (at rest it reads +g upwards, in the depth
optical frame on the D435i), steadied by the gyroscope's where the camera or the
recording has one (:class:`~stairsense.io.imu.GravityFilter`).

:func:`post_processed` runs the same filters on a depth image that did not come from a
camera (a rendered one, a file's), carried into librealsense by a software device.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from stairsense._extras import require
from stairsense.errors import InputError
from stairsense.geometry.stereo import D435_BASELINE_M
from stairsense.io.imu import GravityFilter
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
        _check_filters(filters, LIVE)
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
                config.enable_stream(rs.stream.gyro)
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

    def __iter__(self) -> Iterator[Frame]:
        rs = self.rs
        pipeline = self._start()
        align = rs.align(rs.stream.depth)
        filters = filter_chain(rs, self.filters)
        wait = WAIT_MS if self.recording is None else PLAYBACK_WAIT_MS
        try:
            yield from self._frames(pipeline, align, filters, wait)
        except RuntimeError as err:
            raise InputError(f"librealsense failed ({' '.join(str(err).split())})",
                             self._where) from None
        finally:
            pipeline.stop()

    def _frames(self, pipeline, align, filters, wait: int) -> Iterator[Frame]:
        rs, imu, index = self.rs, GravityFilter(), 0
        while True:
            ok, frames = pipeline.try_wait_for_frames(wait)
            if not ok:
                if self.recording is not None:
                    return  # the end of the recording
                raise InputError(f"no frame from the camera within {wait} ms", LIVE)
            for stream, update in ((rs.stream.gyro, imu.gyro), (rs.stream.accel, imu.accel)):
                sample = frames.first_or_default(stream)
                if sample:
                    v = sample.as_motion_frame().get_motion_data()
                    update(sample.get_timestamp() / 1000.0, [v.x, v.y, v.z])
            if frames.get_color_frame():
                frames = align.process(frames)
            depth = frames.get_depth_frame()
            if not depth:
                continue
            for f in filters:
                depth = f.process(depth)
            yield self._frame(depth.as_depth_frame(), frames.get_color_frame(), imu.gravity,
                              frames.get_timestamp() / 1000.0, index)
            index += 1

    def _frame(self, depth, color, gravity, timestamp_s: float, index: int) -> Frame:
        depth_m, intrinsics = _depth_image(depth)
        rgb = None
        if color:
            rgb = np.asanyarray(color.get_data())
            if color.profile.format() == self.rs.format.bgr8:
                rgb = rgb[..., ::-1]
            rgb = _color_at(rgb, depth_m.shape) if rgb.ndim == 3 and rgb.shape[2] == 3 else None
        return Frame(depth_m=depth_m, intrinsics=intrinsics,
                     color=rgb, gravity=gravity, timestamp_s=timestamp_s,
                     source=self.name, index=index)


def filter_chain(rs, names: Sequence[str]) -> list:
    """librealsense's post-processing filters ``names`` (of :data:`FILTERS`), each with the
    SDK's default settings, in its recommended order; the spatial and temporal filters
    work on disparity (a depth-to-disparity transform before them, its inverse after), as
    the RealSense Viewer runs them: their thresholds then mean the same at every range."""
    make = {"decimation": rs.decimation_filter, "spatial": rs.spatial_filter,
            "temporal": rs.temporal_filter, "hole-filling": rs.hole_filling_filter}
    on_disparity = ("spatial", "temporal")
    names = [name for name in FILTERS if name in names]
    chain = []
    for before, name in zip([None, *names], names):
        if (name in on_disparity) != (before in on_disparity):
            # Into disparity before the first of them, back to depth after the last.
            chain.append(rs.disparity_transform(name in on_disparity))
        chain.append(make[name]())
    if names and names[-1] in on_disparity:
        chain.append(rs.disparity_transform(False))
    return chain


def _check_filters(filters: Sequence[str], where) -> None:
    """A one-line error naming ``where`` for any of ``filters`` not in :data:`FILTERS`."""
    unknown = [f for f in filters if f not in FILTERS]
    if unknown:
        raise InputError(f"unknown RealSense filter(s) {', '.join(unknown)}; choose from "
                         f"{', '.join(FILTERS)}", where)


def _color_at(rgb: np.ndarray | None, shape: tuple[int, int]) -> np.ndarray | None:
    """The (H, W, 3) colour image at the depth image's ``shape`` (resized where a
    decimation filter made the depth smaller), as contiguous uint8; None stays None."""
    if rgb is None:
        return None
    if rgb.shape[:2] != shape:
        import cv2

        rgb = cv2.resize(rgb, (shape[1], shape[0]), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(rgb, np.uint8)


def _depth_image(depth) -> tuple[np.ndarray, CameraIntrinsics]:
    """A librealsense depth frame as an (H, W) float32 z-depth image in metres (0: invalid)
    and its stream's intrinsics."""
    k = depth.profile.as_video_stream_profile().get_intrinsics()
    scale = depth.get_units()
    depth_m = np.asanyarray(depth.get_data()).astype(np.float32) * np.float32(scale)
    return depth_m, CameraIntrinsics(k.width, k.height, k.fx, k.fy, k.ppx, k.ppy, scale)


def software_depth_sensor(rs, device, k: CameraIntrinsics):
    """A z16 depth sensor of camera ``k`` (its depth units, no distortion, 30 fps) and
    its stream profile, added to the librealsense ``software_device``; with a D435's
    stereo baseline, which the disparity transform needs."""
    sensor = device.add_sensor("Stereo Module")
    intrinsics = rs.intrinsics()
    intrinsics.width, intrinsics.height = k.width, k.height
    intrinsics.fx, intrinsics.fy, intrinsics.ppx, intrinsics.ppy = k.fx, k.fy, k.cx, k.cy
    intrinsics.model, intrinsics.coeffs = rs.distortion.none, [0.0] * 5
    stream = rs.video_stream()
    stream.type, stream.index, stream.uid, stream.fps = rs.stream.depth, 0, 0, 30
    stream.width, stream.height, stream.bpp, stream.fmt = k.width, k.height, 2, rs.format.z16
    stream.intrinsics = intrinsics
    profile = sensor.add_video_stream(stream)
    sensor.add_read_only_option(rs.option.depth_units, k.depth_scale)
    sensor.add_read_only_option(rs.option.stereo_baseline, 1000.0 * D435_BASELINE_M)  # mm
    return sensor, profile


def post_processed(frame: Frame, filters: Sequence[str]) -> Frame:
    """The organized ``frame`` with its depth through librealsense's post-processing
    ``filters`` (:func:`filter_chain`), as a camera's depth stream would have them: a
    software device streams the depth image (in ``frame.intrinsics.depth_scale`` units,
    NaN or 0 invalid) into the SDK. The intrinsics become the filtered stream's
    (decimation scales them); invalid depth is NaN; gravity, colour (at the new size)
    and the rest are kept."""
    rs = require("pyrealsense2", "RealSense post-processing", "realsense")
    _check_filters(filters, frame.source or "frame")
    if frame.depth_m is None:
        raise InputError("RealSense post-processing needs a depth image (an organized "
                         "frame)", frame.source or "frame")
    k = frame.intrinsics
    sensor, profile = software_depth_sensor(rs, rs.software_device(), k)
    queue = rs.frame_queue(1)
    sensor.open(profile)
    sensor.start(queue)
    try:
        units = np.nan_to_num(np.round(frame.depth_m / k.depth_scale), nan=0.0)
        video = rs.software_video_frame()
        video.pixels = np.clip(units, 0, 65535).astype(np.uint16)
        video.bpp, video.stride = 2, 2 * k.width
        video.timestamp, video.frame_number = 0.0, 0
        video.domain, video.profile = (rs.timestamp_domain.hardware_clock,
                                       profile.as_video_stream_profile())
        sensor.on_video_frame(video)
        depth = queue.wait_for_frame(5000)
        for f in filter_chain(rs, filters):
            depth = f.process(depth)
        depth_m, out = _depth_image(depth.as_depth_frame())
    finally:
        sensor.stop()
        sensor.close()
    return replace(frame, depth_m=depth_m, color=_color_at(frame.color, depth_m.shape),
                   intrinsics=out)


def _playback_problem(rs, path: Path) -> str | None:
    """Why librealsense cannot play ``path`` back, or None when it can."""
    context = rs.context()
    try:
        context.load_device(str(path))
    except RuntimeError as err:
        return " ".join(str(err).split())
    context.unload_device(str(path))
    return None

