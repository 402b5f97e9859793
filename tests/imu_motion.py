"""A walking wearer's camera IMU, analytic: the truth to test gravity filters against.

The camera (x right, y down, z forward, its IMU in the same axes as on a D435i) is pitched
30 deg down and sways 5 deg in pitch at 1 Hz and 3 deg in roll at 0.5 Hz while the wearer
turns at 20 deg/s; the body accelerates 1.5 m/s^2 fore and aft at 1 Hz and 3 m/s^2 up and
down at 2 Hz (a walking gait's order of magnitude). World axes: z up.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

G_M_S2 = 9.81
# The camera's axes (columns) in the world when it looks along world x, level.
_LEVEL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def camera_rotation(t_s: float) -> np.ndarray:
    """(3, 3) world-from-camera rotation at ``t_s``."""
    yaw, pitch = np.radians(20.0 * t_s), np.radians(30.0 + 5.0 * np.sin(2 * np.pi * t_s))
    roll = np.radians(3.0 * np.sin(np.pi * t_s))
    return Rotation.from_euler("zyx", [yaw, pitch, roll]).as_matrix() @ _LEVEL


def true_gravity(t_s: float) -> np.ndarray:
    """Gravity's direction (unit, down) in the camera's axes."""
    return camera_rotation(t_s).T @ np.array([0.0, 0.0, -1.0])


def accelerometer(t_s: float) -> np.ndarray:
    """The specific force the IMU reads (m/s^2, camera axes): the body's acceleration
    less gravity's (+g upwards at rest)."""
    body = np.array([1.5 * np.sin(2 * np.pi * t_s), 0.0, 3.0 * np.sin(4 * np.pi * t_s)])
    return camera_rotation(t_s).T @ (body + np.array([0.0, 0.0, G_M_S2]))


def gyroscope(t_s: float, h_s: float = 1e-6) -> np.ndarray:
    """The angular rate the IMU reads (rad/s, camera axes): R^T dR/dt, by a central
    difference."""
    r = camera_rotation(t_s)
    w = r.T @ (camera_rotation(t_s + h_s) - camera_rotation(t_s - h_s)) / (2 * h_s)
    return np.array([w[2, 1], w[0, 2], w[1, 0]])


def angle_deg(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
