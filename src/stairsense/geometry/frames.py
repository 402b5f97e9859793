"""The floor frame of SPEC.md and rigid transforms between it and the camera frame.

Camera frame: x right, y down, z forward. Floor frame: z up (against gravity), x forward
(the optical axis projected onto the floor plane), y left, origin on the floor directly
below the optical centre. ``p_floor = R @ p_camera + (0, 0, camera_height_m)``.
"""

from __future__ import annotations

import numpy as np

# Camera axes to a sensor's own body axes (ROS REP 103: x forward, y left, z up; as a
# LiDAR's driver publishes its points): camera z -> x, x -> -y, y -> -z,
# ``p_lidar = LIDAR_FROM_CAMERA @ p_camera``. For a level camera it is also the
# floor-from-camera rotation.
LIDAR_FROM_CAMERA = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def camera_from_lidar(vectors) -> np.ndarray:
    """Vectors or points (..., 3) in a LiDAR's own axes (x forward, y left, z up) in camera
    axes (x right, y down, z forward), the LiDAR's x axis the optical axis; float32 stays
    float32."""
    v = np.asarray(vectors)
    return v @ LIDAR_FROM_CAMERA.astype(v.dtype if v.dtype == np.float32 else float)


def floor_from_camera_rotation(gravity_cam) -> np.ndarray:
    """(3, 3) rotation taking camera-frame vectors to the floor frame.

    ``gravity_cam``: gravity direction in the camera frame (pointing down; any length).
    The floor x axis is the optical axis projected onto the floor plane, so the result is
    undefined for a camera looking straight up or down (raises ``ValueError``).
    """
    g = np.asarray(gravity_cam, dtype=float)
    z_up = -g / np.linalg.norm(g)
    forward = np.array([0.0, 0.0, 1.0]) - z_up[2] * z_up
    norm = np.linalg.norm(forward)
    if norm < 1e-6:
        raise ValueError("the optical axis is parallel to gravity: no floor x axis")
    x = forward / norm
    y = np.cross(z_up, x)
    return np.stack([x, y, z_up])


def rotation_from_pitch_roll(pitch_down_deg: float, roll_deg: float = 0.0) -> np.ndarray:
    """Floor-from-camera rotation of a camera pitched down by ``pitch_down_deg`` and rolled
    by ``roll_deg`` about its optical axis (positive: image content turns clockwise)."""
    p, r = np.radians(pitch_down_deg), np.radians(roll_deg)
    pitch = np.array([[np.cos(p), 0.0, np.sin(p)], [0.0, 1.0, 0.0], [-np.sin(p), 0.0, np.cos(p)]])
    roll = np.array([[np.cos(r), -np.sin(r), 0.0], [np.sin(r), np.cos(r), 0.0], [0.0, 0.0, 1.0]])
    return pitch @ LIDAR_FROM_CAMERA @ roll


def gravity_from_rotation(floor_from_camera: np.ndarray) -> np.ndarray:
    """Unit gravity vector (pointing down) in the camera frame."""
    return np.asarray(floor_from_camera).T @ np.array([0.0, 0.0, -1.0])


def camera_to_floor(points_m: np.ndarray, floor_from_camera: np.ndarray,
                    camera_height_m: float) -> np.ndarray:
    """Transform (..., 3) camera-frame points to the floor frame (same shape, float32)."""
    p = np.asarray(points_m, dtype=np.float32)
    r = np.asarray(floor_from_camera, dtype=np.float32)
    out = p @ r.T
    out[..., 2] += np.float32(camera_height_m)
    return out


def floor_to_camera(points_m: np.ndarray, floor_from_camera: np.ndarray,
                    camera_height_m: float) -> np.ndarray:
    """Transform (..., 3) floor-frame points to the camera frame (the inverse of
    :func:`camera_to_floor`; same shape, float64)."""
    p = np.asarray(points_m, dtype=np.float64).copy()
    p[..., 2] -= camera_height_m
    return p @ np.asarray(floor_from_camera, dtype=np.float64)
