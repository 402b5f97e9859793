"""An MCAP sink for Foxglove (foxglove-sdk, the ``viz`` extra): per frame, on these topics,

- ``/camera/depth`` (``foxglove.RawImage``, 32FC1 metres, 0 = no measurement) and
  ``/camera/color`` (rgb8, where the frame has colour), frame ``camera``;
- ``/camera/calibration`` (``foxglove.CameraCalibration``: K and P of the depth camera);
- ``/camera/points`` (``foxglove.PointCloud``: float32 x, y, z of every ``point_step``-th
  pixel, or of a point cloud's points, camera frame);
- ``/tf`` (``foxglove.FrameTransform`` ``floor`` -> ``camera``: the SPEC floor frame, where
  the report gives the gravity used and the camera height);
- ``/stairs`` (``foxglove.SceneUpdate``, frame ``floor``: entity ``stairs`` with the step
  edges as lines, the first step thicker, and the label as text);
- ``/report`` (``foxglove.Log``: the SPEC report as JSON).

Log times are the frames' timestamps (or ``index / 30`` s where a source has none).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stairsense._extras import require
from stairsense.io.sinks import (
    frame_points,
    frame_time_s,
    label_rgb,
    report_caption,
    report_floor_pose,
    report_line,
    stair_edges_floor_m,
)
from stairsense.types import Frame, StairReport


class McapSink:
    """Frames and reports into the MCAP file ``path`` (overwritten), for Foxglove."""

    def __init__(self, path, point_step: int = 4):
        foxglove = require("foxglove", "MCAP output", "foxglove")
        channels = require("foxglove.channels", "MCAP output", "foxglove")
        self._m = require("foxglove.messages", "MCAP output", "foxglove")
        self.path = Path(path)
        self.point_step = point_step
        self._context = foxglove.Context()
        self._writer = foxglove.open_mcap(str(self.path), allow_overwrite=True,
                                          context=self._context)
        c = self._context
        self._depth = channels.RawImageChannel("/camera/depth", context=c)
        self._color = channels.RawImageChannel("/camera/color", context=c)
        self._calibration = channels.CameraCalibrationChannel("/camera/calibration", context=c)
        self._points = channels.PointCloudChannel("/camera/points", context=c)
        self._tf = channels.FrameTransformChannel("/tf", context=c)
        self._stairs = channels.SceneUpdateChannel("/stairs", context=c)
        self._report = channels.LogChannel("/report", context=c)

    def write(self, frame: Frame, report: StairReport) -> None:
        m = self._m
        t_ns = round(frame_time_s(frame) * 1e9)
        stamp = m.Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)
        if frame.is_organized:
            self._write_images(frame, stamp, t_ns)
        points = frame_points(frame, self.point_step).astype("<f4")
        f32 = m.PackedElementFieldNumericType.Float32
        self._points.log(m.PointCloud(
            timestamp=stamp, frame_id="camera", pose=_pose(m, np.zeros(3), np.eye(3)),
            point_stride=12, fields=[m.PackedElementField(name=n, offset=4 * i, type=f32)
                                     for i, n in enumerate("xyz")],
            data=points.tobytes()), log_time=t_ns)
        self._write_stairs(report, stamp, t_ns)
        self._report.log(m.Log(timestamp=stamp, level=m.LogLevel.Info, name="stairsense",
                               message=report_line(report)), log_time=t_ns)

    def _write_images(self, frame: Frame, stamp, t_ns: int) -> None:
        m, k = self._m, frame.intrinsics
        h, w = frame.depth_m.shape
        depth = np.nan_to_num(frame.depth_m, nan=0.0).astype("<f4")
        self._depth.log(m.RawImage(timestamp=stamp, frame_id="camera", width=w, height=h,
                                   encoding="32FC1", step=4 * w, data=depth.tobytes()),
                        log_time=t_ns)
        if frame.color is not None:
            self._color.log(m.RawImage(timestamp=stamp, frame_id="camera", width=w, height=h,
                                       encoding="rgb8", step=3 * w,
                                       data=np.ascontiguousarray(frame.color).tobytes()),
                            log_time=t_ns)
        K = [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0]
        self._calibration.log(m.CameraCalibration(
            timestamp=stamp, frame_id="camera", width=w, height=h, distortion_model="plumb_bob",
            D=[0.0] * 5, K=K, R=[1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
            P=[k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0]), log_time=t_ns)

    def _write_stairs(self, report: StairReport, stamp, t_ns: int) -> None:
        m = self._m
        pose = report_floor_pose(report)
        if pose is not None:
            translation, rotation = _vector_quaternion(m, [0.0, 0.0, pose[1]], pose[0])
            self._tf.log(m.FrameTransform(timestamp=stamp, parent_frame_id="floor",
                                          child_frame_id="camera", translation=translation,
                                          rotation=rotation), log_time=t_ns)
        edges = stair_edges_floor_m(report)
        r, g, b = (c / 255 for c in label_rgb(report.label))
        colour = m.Color(r=r, g=g, b=b, a=1.0)
        lines = [m.LinePrimitive(type=m.LinePrimitiveLineType.LineList,
                                 thickness=0.04 if first else 0.02,
                                 points=[m.Point3(x=p[0], y=p[1], z=p[2])
                                         for p in part.reshape(-1, 3)],
                                 color=colour)
                 for first, part in ((True, edges[:1]), (False, edges[1:])) if len(part)]
        text = report_caption(report)
        anchor = edges[0].mean(axis=0) + [0.0, 0.0, 0.3] if len(edges) else [1.0, 0.0, 0.5]
        texts = [m.TextPrimitive(pose=_pose(m, anchor, np.eye(3)), billboard=True,
                                 font_size=14.0, scale_invariant=True, color=colour, text=text)]
        self._stairs.log(m.SceneUpdate(entities=[m.SceneEntity(
            timestamp=stamp, frame_id="floor", id="stairs", lines=lines, texts=texts)]),
            log_time=t_ns)

    def close(self) -> None:
        self._writer.close()


def _vector_quaternion(m, position, rotation: np.ndarray):
    """``foxglove`` Vector3 and Quaternion of a position and a (3, 3) rotation matrix."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(rotation, float)).as_quat()
    return (m.Vector3(x=float(position[0]), y=float(position[1]), z=float(position[2])),
            m.Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)))


def _pose(m, position, rotation: np.ndarray):
    """A ``foxglove.Pose`` from a position and a (3, 3) rotation matrix."""
    vector, quaternion = _vector_quaternion(m, position, rotation)
    return m.Pose(position=vector, orientation=quaternion)
