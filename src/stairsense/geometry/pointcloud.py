"""Point clouds: organized ones from depth images, projection back into the image, and
voxel down-sampling."""

from __future__ import annotations

import numpy as np

from stairsense.types import CameraIntrinsics


def normalized_coordinates(intrinsics: CameraIntrinsics, row_step: int = 1,
                           col_step: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Float32 ``x = (u - cx) / fx`` of every ``col_step``-th column and ``y = (v - cy) / fy``
    of every ``row_step``-th row (pixel centres at integer u, v): (W',) and (H',)."""
    u = np.arange(0, intrinsics.width, col_step, dtype=np.float32)
    v = np.arange(0, intrinsics.height, row_step, dtype=np.float32)
    return ((u - np.float32(intrinsics.cx)) / np.float32(intrinsics.fx),
            (v - np.float32(intrinsics.cy)) / np.float32(intrinsics.fy))


def pixel_rays(intrinsics: CameraIntrinsics) -> np.ndarray:
    """(H, W, 3) float32 rays ``((u - cx) / fx, (v - cy) / fy, 1)`` through pixel centres.

    Multiplying by a z-depth image gives camera-frame points (x right, y down, z forward).
    """
    u, v = normalized_coordinates(intrinsics)
    rays = np.empty((intrinsics.height, intrinsics.width, 3), dtype=np.float32)
    rays[..., 0] = u[None, :]
    rays[..., 1] = v[:, None]
    rays[..., 2] = 1.0
    return rays


def depth_to_points(depth_m: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Organized (H, W, 3) float32 camera-frame points in metres; NaN where depth is invalid.

    ``depth_m`` is (H, W) z-depth in metres with 0 or NaN for no measurement.
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.shape != intrinsics.shape:
        raise ValueError(f"depth shape {depth.shape} does not match camera {intrinsics.shape}")
    z = np.where(depth > 0, depth, np.float32(np.nan))
    return pixel_rays(intrinsics) * z[..., None]


def project_points(points_m: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Project (..., 3) camera-frame points to (..., 2) pixel coordinates (u, v).

    Points at or behind the camera (z <= 0) give NaN.
    """
    p = np.asarray(points_m, dtype=np.float64)
    z = np.where(p[..., 2] > 0, p[..., 2], np.nan)
    u = intrinsics.fx * p[..., 0] / z + intrinsics.cx
    v = intrinsics.fy * p[..., 1] / z + intrinsics.cy
    return np.stack([u, v], axis=-1)


def voxel_downsample(points_m: np.ndarray, voxel_size_m: float) -> np.ndarray:
    """(M, 3) float32: one point per occupied cube of side ``voxel_size_m`` (a grid aligned
    with the axes, a corner at the origin), the centroid of the (N, 3) ``points_m`` in it;
    sorted by voxel (x index, then y, then z), so the result is deterministic."""
    p = np.asarray(points_m, dtype=np.float64)
    if len(p) == 0:
        return np.empty((0, 3), np.float32)
    # Per coordinate: NumPy's reductions along the short axis of an (N, 3) are slow.
    x, y, z = (c - c.min() for c in np.floor(p / voxel_size_m).astype(np.int64).T)
    key = (x * (y.max() + 1) + y) * (z.max() + 1) + z
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    sums = np.stack([np.bincount(inverse, weights=p[:, k], minlength=len(counts))
                     for k in range(3)], axis=1)
    return (sums / counts[:, None]).astype(np.float32)
