"""The data model every source, method and sink shares (``../shared/spec/SPEC.md``).

Frames: camera frame is RealSense / OpenCV optical (x right, y down, z forward, metres);
the floor frame is z up, x forward (optical axis projected on the floor), y left, origin on
the floor below the optical centre. Reports give distances and headings in the floor frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from stairsense.errors import InputError

LABELS = ("up", "down", "none")


def _finite_number(d: Mapping[str, Any], key: str, path) -> float:
    value = d[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"camera field '{key}' must be a number, got {value!r}", path)
    if not math.isfinite(value):
        raise InputError(f"camera field '{key}' is not finite ({value})", path)
    return float(value)


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a depth image (SPEC camera JSON).

    ``fx, fy, cx, cy`` in pixels, with pixel centres at integer coordinates (OpenCV and
    RealSense convention): pixel (u, v) looks along ``((u - cx) / fx, (v - cy) / fy, 1)``;
    ``depth_scale`` in metres per raw unit of a 16-bit depth PNG; ``gravity`` an optional
    unit vector in the camera frame pointing down.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    depth_scale: float = 0.001
    gravity: tuple[float, float, float] | None = None

    def __post_init__(self):
        self.validate()

    def validate(self, path=None) -> None:
        """Raise :class:`InputError` unless the intrinsics describe a real camera."""
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise InputError(f"camera field '{name}' must be a positive integer, got {value!r}",
                                 path)
        for name in ("fx", "fy", "cx", "cy", "depth_scale"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise InputError(f"camera field '{name}' is not finite ({value})", path)
        if self.fx <= 0 or self.fy <= 0:
            raise InputError(f"focal lengths must be positive (fx={self.fx}, fy={self.fy})", path)
        if not (0 <= self.cx <= self.width and 0 <= self.cy <= self.height):
            raise InputError(f"principal point ({self.cx}, {self.cy}) lies outside the "
                             f"{self.width}x{self.height} image", path)
        if self.depth_scale <= 0:
            raise InputError(f"depth_scale must be positive, got {self.depth_scale}", path)
        if self.gravity is not None:
            g = np.asarray(self.gravity, dtype=float)
            if g.shape != (3,) or not np.all(np.isfinite(g)):
                raise InputError(f"gravity must be three finite numbers, got {self.gravity!r}",
                                 path)
            norm = float(np.linalg.norm(g))
            if not 0.5 < norm < 1.5:
                raise InputError(f"gravity must be a unit vector, its length is {norm:.3f}", path)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], path=None) -> CameraIntrinsics:
        """Parse a SPEC camera object; ``path`` only names the file in error messages."""
        if not isinstance(d, Mapping):
            raise InputError("camera JSON must be an object", path)
        missing = [k for k in ("width", "height", "fx", "fy", "cx", "cy") if k not in d]
        if missing:
            raise InputError(f"camera JSON lacks field(s) {', '.join(missing)}", path)
        for name in ("width", "height"):
            value = d[name]
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"camera field '{name}' must be a positive integer, got {value!r}",
                                 path)
        gravity = d.get("gravity")
        if gravity is not None:
            if not isinstance(gravity, (list, tuple)) or len(gravity) != 3:
                raise InputError(f"gravity must be a list of three numbers, got {gravity!r}", path)
            gravity = tuple(_finite_number({"gravity": g}, "gravity", path) for g in gravity)
            norm = math.sqrt(sum(g * g for g in gravity))
            if not 0.5 < norm < 1.5:
                raise InputError(f"gravity must be a unit vector, its length is {norm:.3f}", path)
            gravity = tuple(g / norm for g in gravity)
        values = {k: _finite_number(d, k, path) for k in ("fx", "fy", "cx", "cy")}
        depth_scale = _finite_number(d, "depth_scale", path) if "depth_scale" in d else 0.001
        try:
            return cls(int(d["width"]), int(d["height"]), depth_scale=depth_scale,
                       gravity=gravity, **values)
        except InputError as err:
            raise InputError(err.problem, path) from None

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"width": self.width, "height": self.height, "fx": self.fx,
                             "fy": self.fy, "cx": self.cx, "cy": self.cy,
                             "depth_scale": self.depth_scale}
        if self.gravity is not None:
            d["gravity"] = [float(g) for g in self.gravity]
        return d

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float64 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) of the images these intrinsics describe."""
        return (self.height, self.width)

    def with_gravity(self, gravity) -> CameraIntrinsics:
        g = None if gravity is None else tuple(float(x) for x in gravity)
        return CameraIntrinsics(self.width, self.height, self.fx, self.fy, self.cx, self.cy,
                                self.depth_scale, g)


@dataclass
class Frame:
    """One observation: an organized depth image, or an unorganized point cloud.

    - ``depth_m``: (H, W) float32 z-depth in metres, NaN where there is no measurement.
    - ``intrinsics``: the depth image's camera; required with ``depth_m``.
    - ``color``: optional (H, W, 3) uint8 **RGB** image registered to depth.
    - ``points_m``: optional (N, 3) float32 unorganized points in the camera frame, metres
      (for PCD/PLY inputs that carry no image grid).
    - ``gravity``: optional unit vector in the camera frame pointing down (IMU).
    - ``timestamp_s``, ``source`` (file or stream name), ``index`` (frame number in source).
    """

    depth_m: np.ndarray | None = None
    intrinsics: CameraIntrinsics | None = None
    color: np.ndarray | None = None
    points_m: np.ndarray | None = None
    gravity: np.ndarray | None = None
    timestamp_s: float = 0.0
    source: str = ""
    index: int = 0

    def __post_init__(self):
        where = self.source or None
        if self.depth_m is None and self.points_m is None:
            raise InputError("a frame needs a depth image or a point cloud", where)
        if self.depth_m is not None:
            if self.intrinsics is None:
                raise InputError("a depth frame needs camera intrinsics", where)
            depth = np.asarray(self.depth_m)
            if depth.ndim != 2 or depth.size == 0:
                raise InputError(f"depth must be a non-empty 2-D image, got shape {depth.shape}",
                                 where)
            if depth.shape != self.intrinsics.shape:
                raise InputError(f"depth image is {depth.shape[1]}x{depth.shape[0]} but the camera "
                                 f"is {self.intrinsics.width}x{self.intrinsics.height}", where)
            depth = depth.astype(np.float32, copy=False)
            if np.any(depth <= 0):
                depth = np.where(depth > 0, depth, np.float32(np.nan))
            self.depth_m = depth
        if self.color is not None:
            color = np.asarray(self.color)
            expected = self.depth_m.shape if self.depth_m is not None else None
            if color.dtype != np.uint8 or color.ndim != 3 or color.shape[2] != 3:
                raise InputError(f"colour must be an HxWx3 uint8 image, got {color.dtype} "
                                 f"{color.shape}", where)
            if expected is not None and color.shape[:2] != expected:
                raise InputError(f"colour image is {color.shape[1]}x{color.shape[0]} but depth is "
                                 f"{expected[1]}x{expected[0]}", where)
        if self.points_m is not None:
            pts = np.asarray(self.points_m, dtype=np.float32)
            if pts.ndim != 2 or pts.shape[1] != 3:
                raise InputError(f"points must be an (N, 3) array, got shape {pts.shape}", where)
            self.points_m = pts
        if self.gravity is None and self.intrinsics is not None and self.intrinsics.gravity:
            self.gravity = np.asarray(self.intrinsics.gravity, dtype=float)
        if self.gravity is not None:
            g = np.asarray(self.gravity, dtype=float)
            norm = np.linalg.norm(g)
            # an IMU that reads nothing (zero or NaN) gives no gravity, not a NaN direction
            self.gravity = g / norm if np.isfinite(norm) and norm > 0 else None

    @property
    def is_organized(self) -> bool:
        return self.depth_m is not None


@dataclass
class Step:
    """One step edge: ``rise_m`` signed (+ up, - down), ``run_m`` the tread after it."""

    index: int
    rise_m: float
    run_m: float | None = None
    edge_distance_m: float | None = None


@dataclass
class FirstStep:
    """The first step edge in the floor frame (SPEC definitions)."""

    distance_m: float
    heading_deg: float
    rise_m: float | None = None


@dataclass
class StairModel:
    """The ``stairs`` object of a report; classifiers fill ``direction`` alone."""

    direction: str
    num_steps: int | None = None
    riser_height_m: float | None = None
    riser_height_std_m: float | None = None
    tread_depth_m: float | None = None
    tread_depth_std_m: float | None = None
    width_m: float | None = None
    first_step: FirstStep | None = None
    steps: list[Step] = field(default_factory=list)


_STAIR_OPTIONAL = ("num_steps", "riser_height_m", "riser_height_std_m", "tread_depth_m",
                   "tread_depth_std_m", "width_m")


def _plain(value):
    """Floats for JSON: numpy scalars become Python numbers, rounded to 0.1 mm / 1e-6."""
    if isinstance(value, (np.floating, float)):
        return round(float(value), 6)
    if isinstance(value, np.integer):
        return int(value)
    return value


@dataclass
class StairReport:
    """One report per frame, exactly the SPEC shape; ``extra`` holds added optional fields."""

    label: str
    method: str
    stairs: StairModel | None = None
    confidence: float | None = None
    source: str | None = None
    frame: int | None = None
    camera_height_m: float | None = None
    timing_ms: dict[str, float] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if self.label not in LABELS:
            raise ValueError(f"label must be one of {LABELS}, got {self.label!r}")
        if (self.label == "none") != (self.stairs is None):
            raise ValueError("stairs must be None exactly when label is 'none'")
        if self.stairs is not None and self.stairs.direction != self.label:
            raise ValueError(f"stairs.direction {self.stairs.direction!r} != label {self.label!r}")
        if self.confidence is not None and not 0.0 <= self.confidence <= 1.0:
            raise ValueError(f"confidence must lie in [0, 1], got {self.confidence}")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {}
        if self.source is not None:
            d["source"] = self.source
        if self.frame is not None:
            d["frame"] = int(self.frame)
        d["method"] = self.method
        d["label"] = self.label
        if self.confidence is not None:
            d["confidence"] = _plain(self.confidence)
        d["stairs"] = None if self.stairs is None else _stairs_to_dict(self.stairs)
        d["camera_height_m"] = _plain(self.camera_height_m)
        if self.timing_ms:
            d["timing_ms"] = {k: round(float(v), 3) for k, v in self.timing_ms.items()}
        for key, value in self.extra.items():
            if key in d:
                raise ValueError(f"extra field {key!r} clashes with a SPEC field")
            d[key] = value
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], path=None) -> StairReport:
        if not isinstance(d, Mapping):
            raise InputError("a report must be a JSON object", path)
        for key in ("label", "stairs", "method"):
            if key not in d:
                raise InputError(f"report lacks field '{key}'", path)
        known = {"source", "frame", "method", "label", "confidence", "stairs",
                 "camera_height_m", "timing_ms"}
        try:
            stairs = None if d["stairs"] is None else _stairs_from_dict(d["stairs"])
            return cls(label=d["label"], method=d["method"], stairs=stairs,
                       confidence=d.get("confidence"), source=d.get("source"),
                       frame=d.get("frame"), camera_height_m=d.get("camera_height_m"),
                       timing_ms=dict(d.get("timing_ms") or {}),
                       extra={k: v for k, v in d.items() if k not in known})
        except (TypeError, ValueError, KeyError) as err:
            raise InputError(f"malformed report: {err}", path) from None


def _stairs_to_dict(s: StairModel) -> dict[str, Any]:
    d: dict[str, Any] = {"direction": s.direction}
    for name in _STAIR_OPTIONAL:
        value = getattr(s, name)
        if value is not None:
            d[name] = _plain(value)
    if s.first_step is not None:
        fs = {"distance_m": _plain(s.first_step.distance_m),
              "heading_deg": _plain(s.first_step.heading_deg)}
        if s.first_step.rise_m is not None:
            fs["rise_m"] = _plain(s.first_step.rise_m)
        d["first_step"] = fs
    if s.steps:
        d["steps"] = [{f.name: _plain(getattr(st, f.name)) for f in fields(Step)}
                      for st in s.steps]
    return d


def _stairs_from_dict(d: Mapping[str, Any]) -> StairModel:
    first = d.get("first_step")
    return StairModel(
        direction=d["direction"],
        first_step=None if first is None else FirstStep(**first),
        steps=[Step(**st) for st in d.get("steps", [])],
        **{k: d.get(k) for k in _STAIR_OPTIONAL},
    )
