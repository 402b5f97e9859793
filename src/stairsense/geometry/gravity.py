"""Gravity from the data, for cameras without an IMU: the dominant horizontal plane family,
refined by a plane fitted through its points."""

from __future__ import annotations

import numpy as np

from stairsense.geometry.organized import grid_normals, smooth_along_rows

# Up directions a body-worn or robot camera can have, in the camera frame (x right, y down,
# z forward): pitched -20 (up) to 85 deg (down), rolled at most 30 deg.
_MAX_PITCH_UP_DEG, _MAX_PITCH_DOWN_DEG, _MAX_ROLL_DEG = 20.0, 85.0, 30.0
# A largest family that would pitch the camera over 60 deg down yields to a perpendicular
# one that pitches it under 30 deg with at least a quarter of its votes (estimate_up).
_STEEP_PITCH_DOWN_DEG, _LEVEL_PITCH_DOWN_DEG, _FLOOR_SHARE_OF_STEEP = 60.0, 30.0, 0.25
# The plane refinement (plane_refined_up): heights binned this finely, and no plane from
# fewer points.
_HEIGHT_BIN_M, _MIN_PLANE_POINTS = 0.02, 50


def _finite_rows(v: np.ndarray) -> np.ndarray:
    """(N,) bool: the rows of the (N, 3) ``v`` with every coordinate finite (a NaN or inf
    makes the row's sum so; ``isfinite(v).all(axis=1)`` is several times slower)."""
    return np.isfinite(v[:, 0] + v[:, 1] + v[:, 2])


def _pitch_down_deg(up: np.ndarray) -> np.ndarray:
    """(N,) camera pitch below the horizon (deg) were the unit vectors (N, 3) "up"."""
    return np.degrees(np.arctan2(-up[:, 2], -up[:, 1]))


def plausible_up(normals: np.ndarray) -> np.ndarray:
    """(N,) bool: unit camera-frame vectors (N, 3) that could be "up" for an upright camera."""
    n = np.asarray(normals)
    pitch_down = _pitch_down_deg(n)
    roll = np.degrees(np.arcsin(np.clip(n[:, 0], -1.0, 1.0)))
    return ((pitch_down > -_MAX_PITCH_UP_DEG) & (pitch_down < _MAX_PITCH_DOWN_DEG)
            & (np.abs(roll) < _MAX_ROLL_DEG))


def estimate_up(normals: np.ndarray, inlier_deg: float = 8.0, candidates: int = 200,
                sample: int = 4000) -> tuple[np.ndarray | None, float]:
    """The up direction (unit, camera frame) as the largest family of parallel normals among
    the plausible ones, and the share of those normals that support it. A largest family
    that would pitch the camera more than 60 deg down yields to one about perpendicular to
    it that pitches it less than 30 deg down with at least a quarter of its votes (risers
    or walls faced by a camera pitched up pass for a floor seen from above; a camera that
    does look steeply down sees mostly floor).

    ``normals``: (N, 3) unit normals (any NaN rows are ignored). Candidates and voters are
    evenly strided subsets, so the result is deterministic. Returns ``(None, 0.0)`` when
    fewer than 50 normals are plausible.
    """
    n = np.asarray(normals, dtype=np.float32)
    n = n[_finite_rows(n)]
    n = n[plausible_up(n)]
    if len(n) < 50:
        return None, 0.0
    voters = n[:: max(1, len(n) // sample)]
    cands = n[:: max(1, len(n) // candidates)]
    cos_in = np.float32(np.cos(np.radians(inlier_deg)))
    votes = (cands @ voters.T > cos_in).sum(axis=1)
    i = int(np.argmax(votes))
    pitch = _pitch_down_deg(cands)
    if pitch[i] > _STEEP_PITCH_DOWN_DEG:
        # A camera pitched steeply down sees mostly floor. Where a family at least
        # perpendicular-ish to the largest one, that a near-level camera would call up,
        # has a good share of its votes, the largest is walls or risers faced by a camera
        # pitched up (they pass for a floor seen from above) and the other is the floor.
        other = ((np.abs(cands @ cands[i]) < np.cos(np.radians(60.0)))
                 & (pitch < _LEVEL_PITCH_DOWN_DEG)
                 & (votes >= _FLOOR_SHARE_OF_STEEP * votes[i]))
        if other.any():
            i = int(np.flatnonzero(other)[np.argmax(votes[other])])
    best = cands[i]
    for _ in range(2):  # refine: mean of the inliers, twice
        inliers = voters[voters @ best > cos_in]
        best = inliers.mean(axis=0)
        best /= np.linalg.norm(best)
    support = float((voters @ best > cos_in).mean())
    return best.astype(float), support


def _half_grid_normals(grid: np.ndarray, smooth_px: int) -> tuple[np.ndarray, np.ndarray]:
    """The half-resolution grid of an organized (h, w, 3) point grid (rows smoothed over
    ``smooth_px`` points first, 1 for a grid already smoothed) and its normals: every other
    point's normal, from its neighbours two points away along the rows and columns."""
    smoothed = smooth_along_rows(grid, smooth_px) if smooth_px > 1 else grid
    half = smoothed[::2, ::2]
    return half, grid_normals(half, 1)


def _grid_plane_refined_up(half: np.ndarray, normals: np.ndarray, up: np.ndarray
                           ) -> np.ndarray:
    """:func:`plane_refined_up` over every other point of the half-resolution grid and its
    normals (:func:`_half_grid_normals`): plenty for one plane, and cheap."""
    return plane_refined_up(half[::2, ::2].reshape(-1, 3), normals[::2, ::2].reshape(-1, 3),
                            up)


def imu_refined_up(gravity, grid: np.ndarray, smooth_px: int = 5) -> np.ndarray:
    """Minus the unit IMU ``gravity`` (camera frame), refined by the plane of the most
    common height of the organized (h, w, 3) ``grid`` (:func:`plane_refined_up`: turned
    where the plane lies 1.5-12 deg off it): an accelerometer read in motion can be
    several degrees off."""
    up = -np.asarray(gravity, dtype=float)
    up /= np.linalg.norm(up)
    return _grid_plane_refined_up(*_half_grid_normals(grid, smooth_px), up)


def grid_up(grid: np.ndarray, smooth_px: int = 5) -> np.ndarray | None:
    """The up direction (unit, camera frame) of an organized (h, w, 3) point grid by
    :func:`estimate_up` over its normals (rows smoothed over ``smooth_px`` points first,
    1 for a grid already smoothed; every other normal voting); None when no plausible
    floor is seen."""
    half, normals = _half_grid_normals(grid, smooth_px)
    up = estimate_up(normals.reshape(-1, 3))[0]
    if up is None:
        return None
    return _grid_plane_refined_up(half, normals, up)


def plane_refined_up(points: np.ndarray, normals: np.ndarray, up: np.ndarray,
                     inlier_deg: float = 8.0, band_m: float = 0.04, trim_m: float = 0.04,
                     rounds: int = 3, min_turn_deg: float = 1.5,
                     max_turn_deg: float = 12.0) -> np.ndarray:
    """``up`` (unit, camera frame) refined by the plane of the most common height: the
    mean of a family's normals is pulled by the range noise (in twice a D435's noise, by
    2 deg in the median and up to 10; see ``benchmarks/gravity_error.py``), a plane
    through their points much less.

    ``points``, ``normals``: (N, 3) camera-frame points (m) and their unit normals (NaN
    rows ignored). The points whose normals lie within ``inlier_deg`` of ``up``, within
    ``band_m`` of their most common height along it (2 cm bins; less than a step, so
    that one level is fitted, not a floor and a tread), get a plane fitted with weights
    1 / z^4 (the stereo noise grows as z^2); then the points within ``trim_m`` of that
    plane get it refitted, ``rounds`` times in all (a plane far off true selects a strip
    of the level at first, the whole level once nearer). ``up`` is returned unchanged
    where fewer than 50 points remain, or where the plane would turn it by less than
    ``min_turn_deg`` (within the normals' own error in a D435's noise, 1.2 deg at p90,
    which the detector's tilt fit over its levels takes out) or more than
    ``max_turn_deg``. Three such fits start from the three most common heights (5 bins
    apart at least); the plane holding most points within ``trim_m`` wins."""
    up = np.asarray(up, dtype=float)
    ok = _finite_rows(points) & _finite_rows(normals)
    p = points[ok].astype(float)
    p = p[normals[ok] @ up > np.cos(np.radians(inlier_deg))]
    if len(p) < _MIN_PLANE_POINTS:
        return up
    height = p @ up
    counts = np.bincount(((height - height.min()) / _HEIGHT_BIN_M).astype(np.intp))
    weight = 1.0 / np.maximum(p[:, 2], 0.1) ** 4
    best, best_count = up, 0
    # Three seeds, the most common heights apart: seen through a tilted "up", a compact
    # tread can outnumber any one height of a wide floor, whose plane holds most points.
    for _ in range(3):
        if not counts.any():
            break
        seed = int(np.argmax(counts))
        counts[max(0, seed - 2):seed + 3] = 0
        on = np.abs(height - (height.min() + _HEIGHT_BIN_M * (seed + 0.5))) < band_m
        refined = None
        for _ in range(rounds):
            if on.sum() < _MIN_PLANE_POINTS:
                break
            q, w = p[on], weight[on]
            centre = w @ q / w.sum()
            # The plane's normal: the least eigenvector of the weighted scatter.
            normal = np.linalg.eigh(((q - centre) * w[:, None]).T @ (q - centre))[1][:, 0]
            refined = normal if normal @ up > 0 else -normal
            on = np.abs((p - centre) @ refined) < trim_m
        if refined is not None and on.sum() > best_count:
            best, best_count = refined, int(on.sum())
    turn = np.degrees(np.arccos(np.clip(best @ up, -1.0, 1.0)))
    return up if turn < min_turn_deg or turn > max_turn_deg else best


def frame_up(gravity, grid: np.ndarray | None, smooth_px: int = 5
             ) -> tuple[np.ndarray | None, str]:
    """The up direction (camera frame) of a frame and where it came from: ``"imu"``, minus
    the frame's unit ``gravity`` when it has one, else ``"estimated"`` by :func:`grid_up`
    over its organized (h, w, 3) ``grid`` (None without a grid or a plausible floor)."""
    if gravity is not None:
        return -np.asarray(gravity, dtype=float), "imu"
    return (None if grid is None else grid_up(grid, smooth_px)), "estimated"
