"""The IMU's gravity filter (stairsense.io.imu) against analytic motion."""

from __future__ import annotations

import numpy as np
import pytest
from imu_motion import accelerometer, angle_deg, gyroscope, true_gravity

from stairsense.io.imu import GravityFilter

RATE_HZ = 200.0


def test_walking_accelerations_average_out_with_the_gyroscope():
    """10 s of a walking wearer's IMU at 200 Hz: one accelerometer sample's direction is
    up to 10 deg off gravity (6 in the median); the filter, after its first 3 s, at most
    2 deg (about 1 in the median: what is left of the sway's 1 Hz accelerations)."""
    imu = GravityFilter()
    filtered, raw = [], []
    for k in range(int(10 * RATE_HZ)):
        t = k / RATE_HZ
        imu.gyro(t, gyroscope(t))
        imu.accel(t, accelerometer(t))
        if t >= 3.0:
            filtered.append(angle_deg(imu.gravity, true_gravity(t)))
            raw.append(angle_deg(-accelerometer(t), true_gravity(t)))
    assert max(raw) > 8.0 and np.median(raw) > 4.0
    assert max(filtered) < 2.0 and np.median(filtered) < 1.5
    assert np.linalg.norm(imu.gravity) == pytest.approx(1.0)


def test_gyroscope_turns_the_estimate_and_the_accelerometer_alone_is_taken_as_it_is():
    """Turning 90 deg about the optical axis in 1 s with no accelerometer sample meanwhile,
    the camera's x axis turns to where its y axis (down, at first) was: gravity, fixed in
    the world, is then seen along +x. An accelerometer without a gyroscope gives each sample's own
    direction; a gap longer than max_gap_s restarts from the next sample."""
    imu = GravityFilter()
    imu.accel(0.0, [0.0, -9.81, 0.0])
    np.testing.assert_allclose(imu.gravity, [0.0, 1.0, 0.0])
    for k in range(101):
        imu.gyro(k / 100.0, [0.0, 0.0, np.pi / 2])
    assert angle_deg(imu.gravity, [1.0, 0.0, 0.0]) < 0.01
    alone = GravityFilter()
    for k, a in enumerate(([0.0, -9.81, 0.0], [3.0, -9.0, 1.0], [0.0, -5.0, -5.0])):
        alone.accel(k * 0.01, a)
        np.testing.assert_allclose(alone.gravity, -np.array(a) / np.linalg.norm(a))
    imu.accel(10.0, [0.0, 0.0, -9.81])  # 9 s after the last gyroscope sample
    np.testing.assert_allclose(imu.gravity, [0.0, 0.0, 1.0])
