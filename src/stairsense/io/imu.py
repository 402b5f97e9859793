"""Gravity from an IMU's samples: the accelerometer, steadied by the gyroscope.

One accelerometer sample is gravity plus whatever the wearer's body does: walking shakes a
chest- or waist-worn camera by a few m/s^2, so a sample's direction can be several degrees
off (the geometric detector's tilt fits correct at most 4 deg). :class:`GravityFilter` is a
complementary filter: between samples the estimate turns with the gyroscope's rate (exact
over short spans), and each accelerometer sample pulls it toward its own direction with a
weight of dt / (``time_constant_s`` + dt), so that accelerations lasting much less than the
time constant average out while the gyroscope's slow drift is corrected. Without gyroscope
samples (an accelerometer alone) nothing tells turning from shaking: the estimate is the
latest accelerometer sample, as it is after a gap in the samples.

Frames: the IMU's own axes (on a D435i those of the depth camera, x right, y down, z
forward); an accelerometer at rest reads +g upwards, so gravity (down) is minus its sample.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def _unit(v) -> np.ndarray | None:
    v = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(v))
    return v / n if np.isfinite(n) and n > 0.0 else None


class GravityFilter:
    """Gravity (a unit vector, down, in the IMU's axes) from timed samples.

    ``time_constant_s``: how long the accelerometer takes to pull the estimate most of the
    way (1 s: a walking gait's accelerations, at 1-2 Hz, average out); ``max_gap_s``: a
    longer silence between samples restarts the estimate from the next accelerometer
    sample. Feed samples in time order with :meth:`accel` (m/s^2) and :meth:`gyro`
    (rad/s); a sample no later than the one before of its kind is skipped (seen already).
    :attr:`gravity` is the estimate (None before the first accelerometer sample), a new
    array at each change (never changed in place: a frame may keep it).
    """

    def __init__(self, time_constant_s: float = 1.0, max_gap_s: float = 0.5):
        self.time_constant_s = time_constant_s
        self.max_gap_s = max_gap_s
        self.gravity: np.ndarray | None = None
        self._accel_t: float | None = None
        self._gyro_t: float | None = None

    def gyro(self, t_s: float, rate_rad_s) -> None:
        """Turn the estimate by the rotation since the last gyroscope sample (the rate
        taken as held over that span): a vector fixed in the world, seen from a sensor
        turning at rate w, turns at -w."""
        if self._gyro_t is not None and t_s <= self._gyro_t:
            return  # a sample seen already (a frameset repeating the latest) or out of order
        last, self._gyro_t = self._gyro_t, t_s
        w = np.asarray(rate_rad_s, dtype=float)
        if (self.gravity is None or last is None or t_s - last > self.max_gap_s
                or not np.all(np.isfinite(w))):
            return
        self.gravity = _unit(Rotation.from_rotvec(-w * (t_s - last)).apply(self.gravity))

    def accel(self, t_s: float, specific_force_m_s2) -> None:
        """Pull the estimate toward minus the sample's direction, by dt / (tau + dt)
        (all the way with no gyroscope samples yet, at the first sample or after a gap)."""
        down = _unit(-np.asarray(specific_force_m_s2, dtype=float))
        if down is None or (self._accel_t is not None and t_s <= self._accel_t):
            return
        last, self._accel_t = self._accel_t, t_s
        dt = None if last is None else t_s - last  # positive: repeats are skipped above
        steadied = (self.gravity is not None and self._gyro_t is not None and dt is not None
                    and dt <= self.max_gap_s and t_s - self._gyro_t <= self.max_gap_s)
        if not steadied:
            self.gravity = down
            return
        weight = dt / (self.time_constant_s + dt)
        self.gravity = _unit((1.0 - weight) * self.gravity + weight * down)
