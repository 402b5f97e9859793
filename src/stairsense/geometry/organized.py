"""Organized point grids: subsampled depth to points, edge-preserving smoothing, normals.

A *grid* is an (h, w, 3) float32 array of points (NaN where invalid) laid out like the
depth image it came from, possibly subsampled by ``(row_step, col_step)``.
"""

from __future__ import annotations

import cv2
import numpy as np

from stairsense.types import CameraIntrinsics


def grid_steps(shape: tuple[int, int], rows: int = 240, cols: int = 212) -> tuple[int, int]:
    """Row and column subsampling steps that bring an (H, W) image near ``rows`` x ``cols``
    (never below one). Step edges run along image rows, so columns are thinned more."""
    h, w = shape
    return max(1, round(h / rows)), max(1, round(w / cols))


def grid_points(depth_m: np.ndarray, intrinsics: CameraIntrinsics, row_step: int,
                col_step: int) -> np.ndarray:
    """(h, w, 3) float32 camera-frame points of every ``row_step``-th row and
    ``col_step``-th column of the (H, W) z-depth (NaN or 0: invalid)."""
    z = np.asarray(depth_m, dtype=np.float32)[::row_step, ::col_step]
    z = np.where(z > 0, z, np.float32(np.nan))
    u = (np.arange(0, intrinsics.width, col_step, dtype=np.float32) - np.float32(intrinsics.cx)
         ) / np.float32(intrinsics.fx)
    v = (np.arange(0, intrinsics.height, row_step, dtype=np.float32) - np.float32(intrinsics.cy)
         ) / np.float32(intrinsics.fy)
    out = np.empty(z.shape + (3,), dtype=np.float32)
    out[..., 0] = u[None, :] * z
    out[..., 1] = v[:, None] * z
    out[..., 2] = z
    return out


def smooth_along_rows(grid: np.ndarray, width: int) -> np.ndarray:
    """Average each point with its valid neighbours in the same image row (a 1 x ``width``
    window; invalid points do not count). Step edges run along rows, so this lowers noise
    without mixing treads and risers, which are stacked in columns."""
    valid = np.isfinite(grid[..., 0])
    filled = np.where(valid[..., None], grid, np.float32(0.0))
    kernel = (width, 1)
    total = cv2.boxFilter(filled, -1, kernel, normalize=False, borderType=cv2.BORDER_CONSTANT)
    count = cv2.boxFilter(valid.astype(np.float32), -1, kernel, normalize=False,
                          borderType=cv2.BORDER_CONSTANT)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = total / count[..., None]
    out[~valid] = np.nan
    return out


def row_differences(grid: np.ndarray, gap: int = 1) -> np.ndarray:
    """(h, w, 3) central differences down the columns, ``grid[r + gap] - grid[r - gap]``
    (NaN at the borders and wherever either point is invalid)."""
    out = np.full_like(grid, np.nan)
    out[gap:-gap] = grid[2 * gap:] - grid[:-2 * gap]
    return out


def grid_normals(grid: np.ndarray, gap: int = 1) -> np.ndarray:
    """(h, w, 3) unit normals from central differences along rows and columns, oriented
    towards the camera (negative dot product with the point); NaN where undefined."""
    down = row_differences(grid, gap)
    across = np.full_like(grid, np.nan)
    across[:, gap:-gap] = grid[:, 2 * gap:] - grid[:, :-2 * gap]
    n = np.cross(across, down)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = n / norm
        flip = np.sum(n * grid, axis=-1, keepdims=True) > 0
    return np.where(flip, -n, n)
