"""Depth sensor models: what an ideal z-depth image becomes on a real camera.

:class:`D435Sensor` models the Intel RealSense D435 / D435i active-stereo depth (left
imager is the depth reference, right imager at +x by the baseline). Its parameters and
where they come from:

- Depth noise. RMS depth error ``sigma_z = z^2 * s / (f * B)`` (Intel, "Tuning depth
  cameras for best performance", and Grunnet-Jepsen et al., "Intel RealSense D400 series
  depth accuracy"), with subpixel RMS ``s = 0.08 px`` for a well-lit textured scene and
  baseline ``B = 0.050 m`` (D435 datasheet). The noise is added in disparity
  (``d = f B / z``): white noise mixed with its own blur (spatial correlation from the
  stereo matcher's 7x7 window), normalised so that its per-pixel RMS is exactly ``s``.
- Depth warp: a smooth per-unit disparity bias field of RMS ``warp_rms_px`` (factory
  calibration residual; the datasheet allows about 2 % of z at 2 m), fixed by ``serial``.
- Stereo shadow: background points seen by the left imager but hidden from the right one
  (a band left of every foreground edge, ``f B (1/z_fg - 1/z_bg)`` px wide) are invalid.
- Edges: flying pixels (depth mixed between foreground and background) and foreground
  fattening by about one pixel at depth discontinuities.
- Range: ``MinZ = f B / 126 px`` (the D4 ASIC's disparity search range), depth beyond
  ``max_range_m`` invalid, fill rate falling off from ``falloff_start_m``.
- Dropouts in blobs: very dark surfaces, shiny surfaces seen near their mirror direction
  (projector glare), grazing incidence (over about 80 deg), and wet spills (no match).
- Quantisation to ``depth_scale`` (1 mm by default), as the 16-bit stream carries it.

:class:`IdealSensor` returns the exact z-depth: for analytic tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from scipy.special import ndtr

from stairsense.geometry.stereo import (
    D435_BASELINE_M,
    D435_SUBPIXEL_RMS_PX,
    stereo_depth_sigma_m,
)
from stairsense.sim._kernels import d435_pixels
from stairsense.types import CameraIntrinsics


@lru_cache(maxsize=8)
def _warp_field(serial: int, rms_px: float, shape: tuple[int, int]) -> np.ndarray:
    rng = np.random.default_rng([serial, 435])
    coarse = rng.standard_normal((4, 5)).astype(np.float32) * np.float32(rms_px)
    # Bicubic upsampling is separable: rows and columns of the identity, resized, are the
    # interpolation weights, so that the field is one small matrix product.
    along_y = cv2.resize(np.eye(4, dtype=np.float32), (shape[0], 4),
                         interpolation=cv2.INTER_CUBIC)
    along_x = cv2.resize(np.eye(5, dtype=np.float32), (shape[1], 5),
                         interpolation=cv2.INTER_CUBIC)
    field = np.ascontiguousarray(along_y.T @ coarse @ along_x)
    field.flags.writeable = False
    return field


@lru_cache(maxsize=8)
def _blur_moments(sigma_px: float) -> tuple[float, float]:
    """Variance of unit white noise after ``cv2.GaussianBlur`` and its covariance with the
    noise before: the squared kernel sum and the centre weight of the kernel itself."""
    delta = np.zeros((65, 65), np.float32)
    delta[32, 32] = 1.0
    kernel = cv2.GaussianBlur(delta, (0, 0), sigma_px).astype(np.float64)
    return float((kernel ** 2).sum()), float(kernel[32, 32])


@dataclass
class SurfaceInfo:
    """Per-pixel properties of what each ray hit, all (H, W) float32 or bool.

    ``cos_incidence``: |cos| of the angle between ray and surface normal; ``albedo``: mean
    reflectance in [0, 1]; ``shininess`` in [0, 1]; ``wet``: liquid surface.
    """

    cos_incidence: np.ndarray
    albedo: np.ndarray
    shininess: np.ndarray
    wet: np.ndarray


@dataclass(frozen=True)
class IdealSensor:
    """Exact z-depth, NaN where no surface was hit: for analytic tests."""

    name: str = "ideal"

    def apply(self, depth_m: np.ndarray, intrinsics: CameraIntrinsics, surface: SurfaceInfo,
              rng: np.random.Generator) -> np.ndarray:
        return depth_m.astype(np.float32, copy=True)


@dataclass(frozen=True)
class D435Sensor:
    """Intel RealSense D435-class active stereo; see the module docstring for the sources."""

    baseline_m: float = D435_BASELINE_M
    subpixel_rms_px: float = D435_SUBPIXEL_RMS_PX
    correlated_fraction: float = 0.7
    correlation_sigma_px: float = 1.5
    warp_rms_px: float = 0.04
    serial: int = 0
    max_disparity_px: float = 126.0
    max_range_m: float = 10.0
    falloff_start_m: float = 6.0
    flying_pixel_prob: float = 0.4
    fattening_prob: float = 0.5
    edge_rel_jump: float = 0.04
    shadow_tolerance_px: float = 0.3
    grazing_cos: float = 0.17
    dark_albedo: float = 0.06
    base_dropout: float = 0.003
    dropout_blob_px: float = 3.0
    depth_scale: float = 0.001
    name: str = "d435"

    def sigma_z(self, z_m, fx_px: float):
        """Model RMS depth noise (m) at depth ``z_m`` for focal length ``fx_px``."""
        return stereo_depth_sigma_m(z_m, fx_px, self.baseline_m, self.subpixel_rms_px)

    def min_z_m(self, fx_px: float) -> float:
        return fx_px * self.baseline_m / self.max_disparity_px

    def warp_field(self, shape: tuple[int, int]) -> np.ndarray:
        """(H, W) smooth disparity bias (px) of this unit: the same for every frame."""
        return _warp_field(self.serial, self.warp_rms_px, shape)

    def apply(self, depth_m: np.ndarray, intrinsics: CameraIntrinsics, surface: SurfaceInfo,
              rng: np.random.Generator) -> np.ndarray:
        """Turn an ideal (H, W) z-depth (NaN: no hit) into a D435-like measurement."""
        h, w = depth_m.shape
        z = np.ascontiguousarray(depth_m, dtype=np.float32)
        far = np.float32(1e4)
        filled = np.where(np.isfinite(z), z, far)
        near = cv2.erode(filled, np.ones((3, 3), np.uint8))
        back = cv2.dilate(filled, np.ones((3, 3), np.uint8))
        draw = rng.random((h, w), dtype=np.float32)
        white = rng.standard_normal((h, w), dtype=np.float32)
        smooth = cv2.GaussianBlur(white, (0, 0), self.correlation_sigma_px)
        white_gain, smooth_gain = self._noise_gains()
        step = max(1, round(self.dropout_blob_px))
        # Uniform deviates correlated over blobs: Gaussian at coarse resolution through its
        # CDF, then interpolated (interpolation narrows the spread little at this ratio).
        coarse = ndtr(rng.standard_normal((h // step + 1, w // step + 1), dtype=np.float32))
        field = cv2.resize(coarse.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR)
        params = np.array([self.edge_rel_jump, self.fattening_prob, self.flying_pixel_prob,
                           self.shadow_tolerance_px, self.min_z_m(intrinsics.fx),
                           self.max_range_m, self.base_dropout, self.dark_albedo,
                           self.grazing_cos, self.falloff_start_m, self.depth_scale, far],
                          dtype=np.float32)
        out = np.empty((h, w), np.float32)
        d435_pixels(z, near, back, draw, white, smooth, white_gain, smooth_gain, self.warp_field((h, w)),
                    field, surface.albedo, surface.cos_incidence, surface.shininess,
                    surface.wet, np.float32(intrinsics.fx * self.baseline_m), params, out)
        return out

    def _noise_gains(self) -> tuple[np.float32, np.float32]:
        """Gains on white noise and on its blur whose sum has RMS ``subpixel_rms_px`` and a
        ``correlated_fraction`` share of the blur; exact for the blur kernel in use."""
        a = self.correlated_fraction
        var_smooth, cov = _blur_moments(self.correlation_sigma_px)
        b = np.sqrt(1.0 - a * a)
        smooth_gain = a / np.sqrt(var_smooth)
        rms = np.sqrt(b * b + a * a + 2.0 * b * smooth_gain * cov)
        return (np.float32(self.subpixel_rms_px * b / rms),
                np.float32(self.subpixel_rms_px * smooth_gain / rms))
