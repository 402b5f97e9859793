"""Organized point grids: subsampled depth to points, edge-preserving smoothing, normals.

A *grid* is an (h, w, 3) float32 array of points (NaN where invalid) laid out like the
depth image it came from, possibly subsampled by ``(row_step, col_step)``, or like a
spinning LiDAR's rings and firings (:func:`ring_grid`).
"""

from __future__ import annotations

import cv2
import numpy as np

from stairsense.geometry.pointcloud import normalized_coordinates
from stairsense.types import CameraIntrinsics, Frame

RING_GAP_DEG = 0.05  # elevations this far apart are two LiDAR rings, not one
MIN_RINGS, MAX_RINGS = 16, 512
MAX_RING_SPREAD = 0.25  # a ring's median spread of elevations, over the rings' spacing
EXACT_RING_SPREAD = 0.002  # below this, beams from the sensor's origin (no circle searched)
MAX_BEAM_ORIGIN_M = 0.04  # the widest circle of beam origins searched (ring_grid)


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
    u, v = normalized_coordinates(intrinsics, row_step, col_step)
    out = np.empty(z.shape + (3,), dtype=np.float32)
    out[..., 0] = u[None, :] * z
    out[..., 1] = v[:, None] * z
    out[..., 2] = z
    return out


COPIED_MIN_SHARE = 0.01  # of the valid depth beyond 1 m, in vertical runs of one value
COPIED_MIN_NOISE_M = 0.004  # a measured depth's noise: exact (rendered) depth has ~1 mm
COPIED_MAX_RESOLUTION_M = 0.002  # finer than this (a D435's 1 mm), runs are no quantization


def copied_depth(z: np.ndarray) -> np.ndarray | None:
    """Where the (h, w) z-depth grid ``z`` (metres, NaN invalid) holds copies of depth, as a
    hole-filling filter makes them (librealsense's default copies the farthest depth
    around into each hole: the holes beyond the floor's end become surfaces metres away,
    their edges drop-offs): (h, w) bool of every valid point in a run of three equal values
    along a column or a row, or of two down a column beyond 2 m (where the noise, over
    1.5 cm, makes equal neighbours rare), and next to one; or None where the grid shows
    no copies.
    Measured depth repeats a value three times in a column only by chance, so that is
    copying only where the depth is measured (noisy: the 75th percentile of its second
    differences along rows beyond 1 m at least ``COPIED_MIN_NOISE_M``; exact rendered depth
    repeats on every fronto-parallel surface), finely resolved (distinct values 1.5-2.5 m
    away at most ``COPIED_MAX_RESOLUTION_M`` apart; depth quantized in disparity, as a
    Kinect's, repeats on every wall) and repeats in ``COPIED_MIN_SHARE`` of it."""
    def repeated_down_columns(a: np.ndarray) -> tuple[np.ndarray, bool]:
        """The middles of the runs of three equal values down the columns of ``a`` ((h, w)
        bool; NaN compares unequal), and whether they hold ``COPIED_MIN_SHARE`` of its
        valid values beyond 1 m."""
        middle = np.zeros(a.shape, bool)
        middle[1:-1] = (a[:-2] == a[1:-1]) & (a[1:-1] == a[2:])
        beyond = a > 1.0
        n = np.count_nonzero(beyond)
        return middle, n > 0 and np.count_nonzero(middle & beyond) >= COPIED_MIN_SHARE * n

    with np.errstate(invalid="ignore"):
        # First from every fourth column: this runs on every frame, copies are rare.
        if not repeated_down_columns(z[:, ::4])[1]:
            return None
        column, repeated = repeated_down_columns(z)
        if not repeated:
            return None
        beyond = z > 1.0
        second = np.abs(z[:, :-2] - 2.0 * z[:, 1:-1] + z[:, 2:])[beyond[:, 1:-1]]
        second = second[np.isfinite(second)]
        if len(second) < 100 or np.percentile(second, 75) < COPIED_MIN_NOISE_M:
            return None
        distinct = np.unique(z[beyond & (z > 1.5) & (z < 2.5)])
        if len(distinct) < 50 or np.median(np.diff(distinct)) > COPIED_MAX_RESOLUTION_M:
            return None
        row = np.zeros(z.shape, bool)
        row[:, 1:-1] = (z[:, :-2] == z[:, 1:-1]) & (z[:, 1:-1] == z[:, 2:])
        pair = np.zeros(z.shape, bool)
        pair[1:] = (z[1:] == z[:-1]) & (z[1:] > 2.0)
        pair[:-1] |= pair[1:]
    runs = (column | row | pair).view(np.uint8)
    return cv2.dilate(runs, np.ones((3, 3), np.uint8)).view(bool) & np.isfinite(z)


def clear_copied_depth(grid: np.ndarray) -> np.ndarray:
    """The (h, w, 3) camera-frame ``grid`` with the points of :func:`copied_depth` (a
    hole-filling filter's copies: no surfaces) made invalid (NaN), in place."""
    copies = copied_depth(grid[..., 2])
    if copies is not None:
        grid[copies] = np.nan
    return grid


def smooth_along_rows(grid: np.ndarray, width: int) -> np.ndarray:
    """Average each point of the (h, w, 3) ``grid`` with its valid neighbours in the same
    image row (a 1 x ``width`` window; invalid points, NaN in every coordinate as
    :func:`grid_points` makes them, do not count and stay NaN). Step edges run along rows,
    so this lowers noise without mixing treads and risers, which are stacked in columns."""
    valid = np.isfinite(grid[..., 0])
    filled = np.array(grid, dtype=np.float32)  # a copy, its NaNs (invalid points) zeroed
    cv2.patchNaNs(filled.reshape(len(filled), -1), 0.0)  # in place; far faster than NumPy's
    # A separable filter of ones along rows: the window sums of a box filter, several
    # times faster than cv2.boxFilter on three channels here; the counts from uint8.
    ones, one = np.ones(width, np.float32), np.ones(1, np.float32)
    total = cv2.sepFilter2D(filled, -1, ones, one, borderType=cv2.BORDER_CONSTANT)
    count = cv2.boxFilter(valid.view(np.uint8), cv2.CV_32F, (width, 1), normalize=False,
                          borderType=cv2.BORDER_CONSTANT)
    count[~valid] = np.nan  # invalid points stay invalid (cheaper on the count than after)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.divide(total, count[..., None], out=total)


def central_differences(a: np.ndarray, axis: int, gap: int = 1) -> np.ndarray:
    """Central differences of ``a`` along ``axis``, ``a[i + gap] - a[i - gap]``, same shape
    (NaN at the borders and wherever either value is NaN)."""
    out = np.full_like(a, np.nan)
    ahead = [slice(None)] * a.ndim
    behind, centre = list(ahead), list(ahead)
    ahead[axis], behind[axis], centre[axis] = (slice(2 * gap, None), slice(None, -2 * gap),
                                               slice(gap, -gap))
    out[tuple(centre)] = a[tuple(ahead)] - a[tuple(behind)]
    return out


def row_differences(grid: np.ndarray, gap: int = 1) -> np.ndarray:
    """(h, w, 3) central differences down the columns, ``grid[r + gap] - grid[r - gap]``
    (NaN at the borders and wherever either point is invalid)."""
    return central_differences(grid, 0, gap)


def grid_normals(grid: np.ndarray, gap: int = 1) -> np.ndarray:
    """(h, w, 3) unit normals from central differences along rows and columns, oriented
    towards the camera (negative dot product with the point); NaN where undefined."""
    # On contiguous component planes (cv2.split and cv2.merge): np.cross and norms along
    # the last axis of an (h, w, 3) grid are several times slower.
    gx, gy, gz = g = np.stack(cv2.split(grid))
    dx, dy, dz = central_differences(g, 1, gap)  # down the columns
    ax, ay, az = central_differences(g, 2, gap)  # across the rows
    nx, ny, nz = n = np.stack([ay * dz - az * dy, az * dx - ax * dz, ax * dy - ay * dx])
    with np.errstate(invalid="ignore", divide="ignore"):
        n /= np.sqrt(nx * nx + ny * ny + nz * nz)
        away = nx * gx + ny * gy + nz * gz  # > 0: the normal faces away from the camera
        sign = np.where(away > 0, -1, 1).astype(n.dtype)
        sign[np.isnan(away)] = np.nan  # an invalid point has no normal, valid neighbours or not
        n *= sign
    return cv2.merge(list(n))


def range_image(points_m: np.ndarray, max_pixels: int = 640 * 480
                ) -> tuple[np.ndarray, CameraIntrinsics] | None:
    """A z-depth image of an unorganized camera-frame cloud (N, 3) seen by a virtual
    pinhole camera at the origin, square pixels, 4:3, its field of view fitted to the
    points (99.5th percentile of their angles) and its size to their number (about one
    point per pixel, at most ``max_pixels``). The nearest point wins a pixel (z-buffer).
    Returns (depth (H, W) float32 with NaN holes, intrinsics), or None when fewer than
    100 points lie in front of the camera."""
    p = np.asarray(points_m, dtype=np.float64)
    p = p[np.isfinite(p).all(axis=1) & (p[:, 2] > 0.05)]
    if len(p) < 100:
        return None
    tan_x = np.percentile(np.abs(p[:, 0] / p[:, 2]), 99.5)
    tan_y = np.percentile(np.abs(p[:, 1] / p[:, 2]), 99.5)
    pixels = int(min(max_pixels, max(64 * 48, len(p))))
    width = int(np.sqrt(pixels * 4 / 3))
    height = width * 3 // 4
    f = min((width / 2) / max(tan_x, 1e-3), (height / 2) / max(tan_y, 1e-3))
    intrinsics = CameraIntrinsics(width, height, f, f, (width - 1) / 2, (height - 1) / 2)
    u = np.rint(f * p[:, 0] / p[:, 2] + intrinsics.cx).astype(np.intp)
    v = np.rint(f * p[:, 1] / p[:, 2] + intrinsics.cy).astype(np.intp)
    inside = (u >= 0) & (u < width) & (v >= 0) & (v < height)
    flat = np.full(width * height, np.inf)
    np.minimum.at(flat, v[inside] * width + u[inside], p[inside, 2])
    depth = np.where(np.isfinite(flat), flat, np.nan).astype(np.float32).reshape(height, width)
    return depth, intrinsics


def _rings(elevation_deg: np.ndarray) -> tuple[np.ndarray, int, float] | None:
    """Ring index of each of the (N,) elevations (0: the highest ring), the number of rings
    and their median spread over their median spacing; None without 16-512 rings, each a
    run of elevations with no gap of ``RING_GAP_DEG`` inside."""
    order = np.argsort(elevation_deg)
    e = elevation_deg[order]
    starts = np.flatnonzero(np.diff(e) > RING_GAP_DEG) + 1
    n_rings = len(starts) + 1
    if not MIN_RINGS <= n_rings <= MAX_RINGS:
        return None
    bounds = np.concatenate([[0], starts, [len(e)]])
    spread = np.maximum.reduceat(e, bounds[:-1]) - np.minimum.reduceat(e, bounds[:-1])
    centres = np.add.reduceat(e, bounds[:-1]) / np.diff(bounds)
    ring_sorted = np.zeros(len(e), dtype=np.intp)
    ring_sorted[starts] = 1
    ring = np.empty(len(e), dtype=np.intp)
    ring[order] = n_rings - 1 - np.cumsum(ring_sorted)
    return ring, n_rings, float(np.median(spread) / np.median(np.diff(centres)))


def ring_grid(points_m: np.ndarray, max_azimuth_deg: float = 60.0) -> np.ndarray | None:
    """The image grid of a spinning LiDAR's cloud: (rings, columns, 3) float32 camera-frame
    points, row 0 the highest ring, columns by azimuth from the left, NaN where a firing
    returned nothing; only the points within ``max_azimuth_deg`` of the optical axis (z).

    ``points_m`` (N, 3): camera-frame points, unorganized (a driver's dense cloud) or not.
    A LiDAR's beams fire at fixed elevations: its points fall into a few dozen to a few
    hundred rings of one elevation each, well apart (at least 0.1 deg); the columns are
    the firings' common azimuth step. Where the beams leave from a circle around the
    sensor's axis (Ouster's beam origins, 16-28 mm out), a ring's elevations seen from the
    origin spread with range; that radius (up to ``MAX_BEAM_ORIGIN_M``, 4 mm apart and
    then 2 mm either side of the best) is found as the one that makes the rings thinnest.
    None where the points show no such rings (a depth camera's cloud, whose elevations run
    continuously; a LiDAR cloud turned out of its own frame, whose rings tilt). The
    nearest point takes a shared cell."""
    p = np.asarray(points_m, dtype=np.float64)
    p = p[np.isfinite(p[:, 0] + p[:, 1] + p[:, 2])]  # (faster than all(axis=1) on N x 3)
    horizontal = np.hypot(p[:, 0], p[:, 2])
    azimuth = np.degrees(np.arctan2(p[:, 0], p[:, 2]))
    keep = (np.abs(azimuth) <= max_azimuth_deg) & (horizontal > MAX_BEAM_ORIGIN_M + 0.05)
    p, horizontal, azimuth = p[keep], horizontal[keep], azimuth[keep]
    if len(p) < 1000:
        return None

    def elevation(radius_m: float, points=slice(None)) -> np.ndarray:
        return np.degrees(np.arctan2(-p[points, 1], horizontal[points] - radius_m))

    found = _rings(elevation(0.0))
    if found is None or found[2] > EXACT_RING_SPREAD:
        # Beams from a circle: its radius 4 mm apart, then 2 mm either side of the best,
        # on 5000 points (one sort each).
        sub = slice(None, None, max(1, len(p) // 5000))

        def spread(radius: float) -> float:
            rings = _rings(elevation(radius, sub))
            return np.inf if rings is None else rings[2]

        coarse = min(np.arange(0.0, MAX_BEAM_ORIGIN_M + 1e-9, 0.004), key=spread)
        radius = min((coarse - 0.002, coarse, coarse + 0.002), key=lambda r: (
            spread(r) if 0.0 <= r <= MAX_BEAM_ORIGIN_M else np.inf))
        if radius > 0.0:
            found = _rings(elevation(float(radius)))
    if found is None or found[2] > MAX_RING_SPREAD:
        return None
    ring, n_rings, _ = found
    # The azimuth step: the median gap between neighbours along the fullest ring.
    gaps = np.diff(np.sort(azimuth[ring == np.bincount(ring).argmax()]))
    gaps = gaps[gaps > 1e-6]
    if not len(gaps):
        return None
    step = float(np.median(gaps))
    column = np.rint((azimuth - azimuth.min()) / step).astype(np.intp)
    n_columns = int(column.max()) + 1
    if n_columns > 8 * len(p) / n_rings:  # scattered, not firings at a common step
        return None
    cell = ring * n_columns + column
    distance = np.linalg.norm(p, axis=1)
    nearest = np.full(n_rings * n_columns, np.inf)
    np.minimum.at(nearest, cell, distance)
    first = distance == nearest[cell]  # (points at one cell and one range: the same point)
    grid = np.full((n_rings * n_columns, 3), np.nan, dtype=np.float32)
    grid[cell[first]] = p[first]
    return grid.reshape(n_rings, n_columns, 3)


def frame_depth_image(frame: Frame) -> tuple[np.ndarray, CameraIntrinsics] | None:
    """The (H, W) z-depth and camera of a frame: its own depth image, or for an unorganized
    frame the range image of its points seen by a virtual pinhole camera
    (:func:`range_image`); None when such a frame has fewer than 100 points in front of
    the camera."""
    if frame.is_organized:
        return frame.depth_m, frame.intrinsics
    return range_image(frame.points_m)
