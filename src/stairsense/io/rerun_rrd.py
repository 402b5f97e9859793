"""A Rerun recording sink (rerun-sdk, the ``rerun`` extra): the same content as the MCAP
sink, as a ``.rrd`` file for the Rerun viewer. Per frame (timelines ``frame``, the frame
number, and ``time``, its timestamp or ``index / 30`` s):

- ``world`` is the SPEC floor frame (z up); ``world/camera`` the camera, placed by the
  report's gravity and camera height where it gives them;
- ``world/camera/image``: the pinhole camera, with ``depth`` (metres) and ``color``;
- ``world/camera/points``: every ``point_step``-th pixel (or point of a point cloud) as
  3-D points, camera frame;
- ``world/stairs``: the step edges as line strips in the floor frame (first step first);
- ``report``: the SPEC report as JSON text.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from stairsense._extras import require
from stairsense.errors import InputError
from stairsense.io.sinks import (
    frame_points,
    frame_time_s,
    label_rgb,
    report_floor_pose,
    report_line,
    stair_edges_floor_m,
)
from stairsense.types import Frame, StairReport


class RerunSink:
    """Frames and reports into the Rerun recording file ``path`` (overwritten, when given)
    and, with ``viewer``, live into a Rerun viewer spawned for it (needs a display)."""

    def __init__(self, path=None, point_step: int = 4, viewer: bool = False):
        rr = self._rr = require("rerun", "Rerun output", "rerun")
        self.path = None if path is None else Path(path)
        self.point_step = point_step
        if viewer and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise InputError("no display to show the Rerun viewer on (DISPLAY is unset); "
                             "write a recording with --rrd FILE instead", "--viewer")
        self._rec = rr.RecordingStream("stairsense")
        if viewer:
            self._rec.spawn()  # the viewer, listening for gRPC; also the file below
        sinks = ([rr.FileSink(str(self.path))] if self.path is not None else []) + \
            ([rr.GrpcSink()] if viewer else [])
        self._rec.set_sinks(*sinks)
        self._rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def write(self, frame: Frame, report: StairReport) -> None:
        rr, rec = self._rr, self._rec
        rec.set_time("frame", sequence=frame.index)
        rec.set_time("time", duration=frame_time_s(frame))
        pose = report_floor_pose(report)
        if pose is not None:
            rec.log("world/camera", rr.Transform3D(translation=[0.0, 0.0, pose[1]],
                                                   mat3x3=pose[0]))
        if frame.is_organized:
            k = frame.intrinsics
            rec.log("world/camera/image", rr.Pinhole(
                image_from_camera=k.matrix, resolution=[k.width, k.height],
                camera_xyz=rr.ViewCoordinates.RDF))
            rec.log("world/camera/image/depth",
                    rr.DepthImage(np.nan_to_num(frame.depth_m, nan=0.0), meter=1.0))
            if frame.color is not None:
                rec.log("world/camera/image/color", rr.Image(frame.color))
        rec.log("world/camera/points", rr.Points3D(frame_points(frame, self.point_step)))
        edges = stair_edges_floor_m(report)
        colour = label_rgb(report.label)
        rec.log("world/stairs", rr.LineStrips3D(edges, colors=[colour] * len(edges),
                                                radii=[0.02 if i == 0 else 0.01
                                                       for i in range(len(edges))]))
        rec.log("report", rr.TextDocument(report_line(report), media_type="text/plain"))

    def close(self) -> None:
        self._rec.flush()
        self._rec.disconnect()
