"""Active-stereo depth noise (Intel RealSense D400 series), shared by the simulator's sensor
model and the detectors that weigh their evidence by it.

RMS depth error ``sigma_z = z^2 * s / (f * B)`` (Intel, "Tuning depth cameras for best
performance"; Grunnet-Jepsen et al., "Intel RealSense D400 series depth accuracy"), with
subpixel RMS ``s`` (0.08 px for a well-lit textured scene) and baseline ``B`` (0.050 m on
the D435, datasheet).
"""

from __future__ import annotations

import numpy as np

D435_BASELINE_M = 0.050
D435_SUBPIXEL_RMS_PX = 0.08


def stereo_depth_sigma_m(z_m, fx_px: float, baseline_m: float = D435_BASELINE_M,
                         subpixel_rms_px: float = D435_SUBPIXEL_RMS_PX):
    """RMS z-depth noise (m, same shape as ``z_m``) at z-depth ``z_m`` (m) for a focal
    length of ``fx_px`` pixels."""
    return np.asarray(z_m) ** 2 * (subpixel_rms_px / (fx_px * baseline_m))
