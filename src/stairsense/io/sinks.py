"""Sinks: where the reports of a run go. Each takes ``write(frame, report)`` per frame, in
frame order, and ``close()`` once at the end (also after an error or Ctrl-C, so that
what was written stays intact).

- :class:`JsonlSink`: one SPEC report a line, flushed per frame.
- :class:`SummarySink`: counts and timings, printed as a table at the end.
- :class:`OverlaySink`: the colour (or depth) image with the step edges, label, steps,
  distance and riser drawn on it, as an MP4 video or PNG files (OpenCV).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import IO, Protocol

import numpy as np

from stairsense.types import LABELS, Frame, StairReport


class Sink(Protocol):
    def write(self, frame: Frame, report: StairReport) -> None: ...

    def close(self) -> None: ...


FPS_WITHOUT_TIMESTAMPS = 30.0


def frame_time_s(frame: Frame) -> float:
    """The time a viewer shows a frame at: its timestamp, or ``index / 30`` s for sources
    without timestamps (files)."""
    return float(frame.timestamp_s if frame.timestamp_s > 0
                 else frame.index / FPS_WITHOUT_TIMESTAMPS)


def report_line(report: StairReport) -> str:
    """A report as one compact JSON line (no newline)."""
    return json.dumps(report.to_dict(), separators=(",", ":"))


#: The colour of a report's drawings (RGB 0-255) in every viewer: up green, down red.
LABEL_RGB = {"up": (50, 200, 50), "down": (230, 40, 40), "none": (200, 200, 200)}


def label_rgb(label: str) -> tuple[int, int, int]:
    """The RGB (0-255) colour a report of ``label`` is drawn in."""
    return LABEL_RGB.get(label, LABEL_RGB["none"])


def report_caption(report: StairReport) -> str:
    """A report as a short caption: label, steps, first-step distance, riser, confidence,
    e.g. ``stairs up, 6 steps, 2.10 m, riser 17.0 cm (0.93)``."""
    s = report.stairs
    text = "no stairs" if s is None else f"stairs {s.direction}"
    if s is not None and s.num_steps is not None:
        text += f", {s.num_steps} step{'' if s.num_steps == 1 else 's'}"
    if s is not None and s.first_step is not None:
        text += f", {s.first_step.distance_m:.2f} m"
    if s is not None and s.riser_height_m is not None:
        text += f", riser {100 * s.riser_height_m:.1f} cm"
    if report.confidence is not None:
        text += f" ({report.confidence:.2f})"
    return text


class JsonlSink:
    """SPEC reports as JSON Lines on ``stream``, each line flushed as it is written."""

    def __init__(self, stream: IO[str]):
        self.stream = stream

    def write(self, frame: Frame, report: StairReport) -> None:
        self.stream.write(report_line(report) + "\n")
        self.stream.flush()

    def close(self) -> None:
        self.stream.flush()


class SummarySink:
    """Frames per label, the stairs reported (median steps and riser, nearest first step)
    and the detector's time per frame; :meth:`summary` as a dict, :meth:`table` as text."""

    def __init__(self):
        self.labels: Counter = Counter()
        self.detect_ms: list[float] = []
        self.steps: list[int] = []
        self.risers_m: list[float] = []
        self.first_steps_m: list[float] = []

    def write(self, frame: Frame, report: StairReport) -> None:
        self.labels[report.label] += 1
        if "total" in report.timing_ms:
            self.detect_ms.append(float(report.timing_ms["total"]))
        s = report.stairs
        if s is not None:
            if s.num_steps is not None:
                self.steps.append(s.num_steps)
            if s.riser_height_m is not None:
                self.risers_m.append(s.riser_height_m)
            if s.first_step is not None:
                self.first_steps_m.append(s.first_step.distance_m)

    def close(self) -> None:
        pass

    def summary(self) -> dict:
        def median(values):
            return float(np.median(values)) if values else None

        return {"frames": sum(self.labels.values()),
                "labels": {label: self.labels[label] for label in LABELS},
                "median_num_steps": median(self.steps),
                "median_riser_height_m": median(self.risers_m),
                "nearest_first_step_m": min(self.first_steps_m) if self.first_steps_m else None,
                "detect_ms_median": median(self.detect_ms),
                "detect_ms_p95": (float(np.percentile(self.detect_ms, 95))
                                  if self.detect_ms else None)}

    def table(self) -> str:
        from stairsense.eval.tables import markdown_table, number

        s = self.summary()
        n = max(s["frames"], 1)
        rows = [[f"frames {label}", f"{count} ({100 * count / n:.0f} %)"]
                for label, count in s["labels"].items()]
        rows += [["median steps seen", number(s["median_num_steps"], 1)],
                 ["median riser, m", number(s["median_riser_height_m"], 3)],
                 ["nearest first step, m", number(s["nearest_first_step_m"], 2)],
                 ["detect ms per frame, median / p95",
                  f"{number(s['detect_ms_median'], 1)} / {number(s['detect_ms_p95'], 1)}"]]
        return markdown_table(["run summary", "value"], rows)


def frame_points(frame: Frame, step: int) -> np.ndarray:
    """(N, 3) float32 finite camera-frame points of ``frame`` to draw: those of every
    ``step``-th pixel of its depth image, or for a point cloud every ``step``-th of its
    points."""
    from stairsense.geometry.organized import grid_points

    if frame.is_organized:
        points = grid_points(frame.depth_m, frame.intrinsics, step, step).reshape(-1, 3)
    else:
        points = frame.points_m[::step]
    return np.ascontiguousarray(points[np.isfinite(points[:, 2])], dtype=np.float32)


def stair_edges_floor_m(report: StairReport) -> np.ndarray:
    """(N, 2, 3) end points (floor frame, m) of the report's step edges, first step first
    (its ``extra.edges_floor_m``; none for the classifier methods)."""
    edges = report.extra.get("edges_floor_m")
    return np.asarray(edges, float).reshape(-1, 2, 3) if edges else np.zeros((0, 2, 3))


def report_floor_pose(report: StairReport) -> tuple[np.ndarray, float] | None:
    """Where the report puts the camera: the (3, 3) floor-from-camera rotation (from its
    ``extra.gravity_camera``) and the camera height (m); None where the report lacks
    either (classifier methods)."""
    from stairsense.geometry.frames import floor_from_camera_rotation

    gravity, height = report.extra.get("gravity_camera"), report.camera_height_m
    if gravity is None or height is None:
        return None
    return floor_from_camera_rotation(gravity), height


def stair_edges_px(frame: Frame, report: StairReport) -> list[np.ndarray]:
    """The report's step edges as (2, 2) pixel end points in ``frame``'s image (first step
    first), from its ``extra`` ``edges_floor_m`` (floor-frame end points), ``gravity_camera``
    and ``camera_height_m``; empty where the report lacks them (classifier methods)."""
    from stairsense.geometry.frames import floor_to_camera
    from stairsense.geometry.pointcloud import project_points

    edges, pose = stair_edges_floor_m(report), report_floor_pose(report)
    if not len(edges) or pose is None or not frame.is_organized:
        return []
    cam = floor_to_camera(edges, *pose)
    return [uv for uv in project_points(cam, frame.intrinsics) if np.all(np.isfinite(uv))]


def overlay_image(frame: Frame, report: StairReport) -> np.ndarray:
    """(H, W, 3) uint8 BGR picture of a frame and its report: the colour image (else the
    depth in a colour map, near warm), the step edges drawn (first step thickest), and
    the label, steps, distance and riser written at the top."""
    import cv2

    if not frame.is_organized:
        canvas = np.zeros((480, 640, 3), np.uint8)
    elif frame.color is not None:
        canvas = cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR)
    else:
        inverse = np.nan_to_num(1.0 / frame.depth_m, nan=0.0)
        scaled = np.clip(inverse / max(float(np.percentile(inverse, 99)), 1e-6), 0, 1)
        canvas = cv2.applyColorMap((255 * scaled).astype(np.uint8), cv2.COLORMAP_TURBO)
        canvas[~np.isfinite(frame.depth_m)] = 0
    colour = label_rgb(report.label)[::-1]  # OpenCV draws BGR
    for i, (p, q) in enumerate(stair_edges_px(frame, report)):
        p, q = (tuple(np.clip(np.rint(x), -1e5, 1e5).astype(int).tolist()) for x in (p, q))
        cv2.line(canvas, p, q, colour, 4 if i == 0 else 2, cv2.LINE_AA)
    text = report_caption(report)
    scale = canvas.shape[1] / 900
    cv2.rectangle(canvas, (0, 0), (canvas.shape[1], int(40 * scale) + 8), (0, 0, 0), -1)
    cv2.putText(canvas, text, (8, int(30 * scale) + 4), cv2.FONT_HERSHEY_SIMPLEX, scale,
                colour, max(1, int(2 * scale)), cv2.LINE_AA)
    return canvas


class OverlaySink:
    """Overlay pictures (:func:`overlay_image`) as an MP4 video (``path`` ending in
    ``.mp4``, ``fps`` frames a second, every picture at the first one's size) or as PNG
    files ``<index>.png`` in the folder ``path``."""

    def __init__(self, path, fps: float = 30.0):
        self.path = Path(path)
        self.fps = fps
        self.is_video = self.path.suffix.lower() == ".mp4"
        self._video = None
        self._size = None
        if not self.is_video:
            self.path.mkdir(parents=True, exist_ok=True)

    def write(self, frame: Frame, report: StairReport) -> None:
        import cv2

        picture = overlay_image(frame, report)
        if not self.is_video:
            cv2.imwrite(str(self.path / f"{frame.index:06d}.png"), picture)
            return
        if self._video is None:
            self._size = (picture.shape[1], picture.shape[0])
            self._video = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"),
                                          self.fps, self._size)
            if not self._video.isOpened():
                raise OSError(f"{self.path}: OpenCV cannot write an MP4 video here")
        if (picture.shape[1], picture.shape[0]) != self._size:
            picture = cv2.resize(picture, self._size)
        self._video.write(picture)

    def close(self) -> None:
        if self._video is not None:
            self._video.release()
