"""Perturbations of depth frames for robustness checks: what another camera, mounting, driver
setting or sensor model does to the same scene. Each is a pure function of a :class:`Frame`
(organized: a depth image with intrinsics) to a new one; the true report stays valid unless
the function says how it changes (:func:`mirror_truth`).

- :func:`rolled`: the camera rolled about its optical axis (a chest or waist mount that
  leans), gravity turned with it; exact for any pinhole.
- :func:`mirrored`: the scene mirrored left to right (headings change sign).
- :func:`without_gravity`: no IMU.
- :func:`with_gravity_error`: the IMU's gravity off by an angle (a wearer's motion, a
  poor calibration).
- :func:`with_axial_noise`: extra white depth noise growing as z^2 (a noisier sensor).
- :func:`with_disparity_ripples`: extra disparity noise correlated over blobs (a stereo
  matcher's patchy error on weak texture or in dim light: ripples, not grain).
- :func:`with_disparity_quantum`: disparity rounded to a coarser subpixel step (a
  Kinect-class matcher: far depth falls into layers).
- :func:`with_dropout_blobs`: holes in blobs over a share of the image.
- :func:`range_limited`: depth beyond a range invalid (a shorter-range sensor).
- librealsense's own post-processing filters, run by the SDK
  (:func:`stairsense.io.realsense.post_processed`, the ``realsense`` extra): decimation,
  the edge-preserving spatial filter, hole filling, each with the SDK's defaults.

:data:`PERTURBATIONS` names each with its parameters, as ``benchmarks/robustness.py`` runs
them; :func:`perturbed` applies one to a frame and its true report.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from stairsense.errors import InputError
from stairsense.geometry import normalized_coordinates
from stairsense.geometry.stereo import D435_BASELINE_M
from stairsense.io.realsense import post_processed
from stairsense.types import CameraIntrinsics, Frame, StairReport


def _organized(frame: Frame) -> tuple[np.ndarray, CameraIntrinsics]:
    if frame.depth_m is None:
        raise InputError("perturbations need a depth image, not a point cloud", frame.source)
    return frame.depth_m, frame.intrinsics


def _with(frame: Frame, depth_m: np.ndarray, intrinsics: CameraIntrinsics | None = None,
          gravity=..., color=...) -> Frame:
    """``frame`` with a new depth image (NaN: none) and, where given, new intrinsics,
    gravity (a unit vector, down, or None) and colour (by default kept where the image
    size is, else dropped)."""
    intrinsics = intrinsics or frame.intrinsics
    g = frame.gravity if gravity is ... else gravity
    g = None if g is None else tuple(float(v) for v in g)
    if color is ...:
        color = frame.color if intrinsics.shape == frame.intrinsics.shape else None
    return replace(frame, depth_m=np.asarray(depth_m, dtype=np.float32), color=color,
                   intrinsics=intrinsics.with_gravity(g), gravity=g)


def rolled(frame: Frame, roll_deg: float) -> Frame:
    """The view of the camera rolled by ``roll_deg`` about its optical axis (a point's
    coordinates turn as x' = cos x + sin y, y' = -sin x + cos y). Each new pixel
    takes the depth along its turned ray (nearest pixel; z is unchanged by a turn about
    the axis); pixels whose ray leaves the old image are invalid."""
    depth, k = _organized(frame)
    a = np.radians(roll_deg)
    c, s = np.cos(a), np.sin(a)
    x, y = normalized_coordinates(k)
    x, y = x[None, :], y[:, None]
    x_old, y_old = c * x - s * y, s * x + c * y  # the turn undone: where each ray was
    map_u = (k.cx + k.fx * x_old).astype(np.float32)
    map_v = (k.cy + k.fy * y_old).astype(np.float32)
    out = cv2.remap(depth, map_u, map_v, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                    borderValue=float("nan"))
    gravity = None
    if frame.gravity is not None:
        gx, gy, gz = frame.gravity
        gravity = (c * gx + s * gy, -s * gx + c * gy, gz)
    return _with(frame, out, gravity=gravity)


def mirrored(frame: Frame) -> Frame:
    """The scene mirrored left to right: the image flipped, ``cx`` and gravity's x with it."""
    depth, k = _organized(frame)
    intrinsics = replace(k, cx=k.width - 1 - k.cx)
    gravity = None if frame.gravity is None else (-frame.gravity[0], *frame.gravity[1:])
    color = None if frame.color is None else frame.color[:, ::-1].copy()
    return _with(frame, depth[:, ::-1].copy(), intrinsics, gravity, color)


def mirror_truth(truth: StairReport) -> StairReport:
    """The true report of a :func:`mirrored` frame: headings change sign."""
    stairs = truth.stairs
    if stairs is None or stairs.first_step is None:
        return truth
    first = replace(stairs.first_step, heading_deg=-stairs.first_step.heading_deg)
    return replace(truth, stairs=replace(stairs, first_step=first))


def without_gravity(frame: Frame) -> Frame:
    """The frame with no IMU gravity."""
    return _with(frame, frame.depth_m, gravity=None)


def with_gravity_error(frame: Frame, error_deg: float, rng: np.random.Generator) -> Frame:
    """The frame with its IMU gravity turned by ``error_deg`` about an axis perpendicular
    to it, in a random direction; a frame without gravity stays so."""
    if frame.gravity is None:
        return frame
    g = np.asarray(frame.gravity, float)
    g /= np.linalg.norm(g)
    a, b = np.linalg.svd(g[None, :])[2][1:]  # an orthonormal basis perpendicular to g
    phi = rng.uniform(0.0, 2.0 * np.pi)
    axis = np.cos(phi) * a + np.sin(phi) * b
    turned = Rotation.from_rotvec(np.radians(error_deg) * axis).apply(g)
    return _with(frame, frame.depth_m, gravity=turned)


def with_axial_noise(frame: Frame, sigma_at_1m_m: float, rng: np.random.Generator) -> Frame:
    """Extra white depth noise of standard deviation ``sigma_at_1m_m * z^2`` (z in m)."""
    depth, _ = _organized(frame)
    noise = rng.standard_normal(depth.shape).astype(np.float32)
    return _with(frame, depth + noise * np.float32(sigma_at_1m_m) * depth * depth)


def with_disparity_ripples(frame: Frame, rms_px: float, correlation_px: float,
                           rng: np.random.Generator,
                           baseline_m: float = D435_BASELINE_M) -> Frame:
    """Extra disparity noise of per-pixel RMS ``rms_px`` (px), white noise blurred by a
    Gaussian of ``correlation_px`` (px) and rescaled, added to the disparity
    ``fx * baseline_m / z``; depth whose disparity turns non-positive is invalid."""
    depth, k = _organized(frame)
    white = rng.standard_normal(depth.shape).astype(np.float32)
    ripples = cv2.GaussianBlur(white, (0, 0), correlation_px)
    ripples *= np.float32(rms_px / max(float(ripples.std()), 1e-12))
    focal_baseline = np.float32(k.fx * baseline_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        disparity = focal_baseline / depth + ripples
        out = np.where(disparity > 0, focal_baseline / disparity, np.float32(np.nan))
    return _with(frame, out)


def with_disparity_quantum(frame: Frame, step_px: float,
                           baseline_m: float = D435_BASELINE_M) -> Frame:
    """Disparity ``fx * baseline_m / z`` rounded to multiples of ``step_px`` (px): a
    matcher of coarser subpixel resolution (1/8 px on Kinect-class cameras); far off the
    depth falls into layers, ``z^2 step_px / (fx baseline_m)`` apart."""
    depth, k = _organized(frame)
    focal_baseline = np.float32(k.fx * baseline_m)
    step = np.float32(step_px)
    with np.errstate(divide="ignore", invalid="ignore"):
        disparity = np.round(focal_baseline / depth / step) * step
        out = np.where(disparity > 0, focal_baseline / disparity, np.float32(np.nan))
    return _with(frame, out)


def with_dropout_blobs(frame: Frame, share: float, blob_px: int,
                       rng: np.random.Generator) -> Frame:
    """Holes in blobs about ``blob_px`` across over ``share`` of the image (a smooth random
    field thresholded at that share)."""
    depth, k = _organized(frame)
    coarse = rng.random((k.height // blob_px + 1, k.width // blob_px + 1)).astype(np.float32)
    field = cv2.resize(coarse, (k.width, k.height), interpolation=cv2.INTER_LINEAR)
    threshold = np.quantile(field, share)
    return _with(frame, np.where(field < threshold, np.float32(np.nan), depth))


def range_limited(frame: Frame, max_range_m: float) -> Frame:
    """Depth beyond ``max_range_m`` (z) invalid."""
    depth, _ = _organized(frame)
    return _with(frame, np.where(depth <= max_range_m, depth, np.float32(np.nan)))


#: Name -> f(frame, rng) of each perturbation ``benchmarks/robustness.py`` runs (with the
#: truth as :func:`perturbed` changes it).
PERTURBATIONS: dict[str, Callable[[Frame, np.random.Generator], Frame]] = {
    "none": lambda f, rng: f,
    "roll 10 deg": lambda f, rng: rolled(f, 10.0 if rng.random() < 0.5 else -10.0),
    "roll 20 deg": lambda f, rng: rolled(f, 20.0 if rng.random() < 0.5 else -20.0),
    "mirror": lambda f, rng: mirrored(f),
    "no IMU": lambda f, rng: without_gravity(f),
    "roll 10 deg + no IMU": lambda f, rng: without_gravity(
        rolled(f, 10.0 if rng.random() < 0.5 else -10.0)),
    "IMU 3 deg off": lambda f, rng: with_gravity_error(f, 3.0, rng),
    "IMU 6 deg off": lambda f, rng: with_gravity_error(f, 6.0, rng),
    "decimation 2": lambda f, rng: post_processed(f, ("decimation",)),
    "spatial filter": lambda f, rng: post_processed(f, ("spatial",)),
    "noise + 0.25 % z^2": lambda f, rng: with_axial_noise(f, 0.0025, rng),
    "ripples 0.1 px": lambda f, rng: with_disparity_ripples(f, 0.1, 4.0, rng),
    "disparity 1/8 px": lambda f, rng: with_disparity_quantum(f, 0.125),
    "holes 12 %": lambda f, rng: with_dropout_blobs(f, 0.12, 8, rng),
    "range 4 m": lambda f, rng: range_limited(f, 4.0),
    "hole filling": lambda f, rng: post_processed(f, ("hole-filling",)),
}


def perturbed(name: str, frame: Frame, truth: StairReport, rng: np.random.Generator
              ) -> tuple[Frame, StairReport]:
    """The frame under perturbation ``name`` of :data:`PERTURBATIONS` and its true report
    (mirrored headings for ``"mirror"``, else unchanged)."""
    return PERTURBATIONS[name](frame, rng), mirror_truth(truth) if name == "mirror" else truth
