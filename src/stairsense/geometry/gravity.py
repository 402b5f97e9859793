"""Gravity from the data, for cameras without an IMU: the dominant horizontal plane family."""

from __future__ import annotations

import numpy as np

from stairsense.geometry.organized import grid_normals, smooth_along_rows

# Up directions a body-worn or robot camera can have, in the camera frame (x right, y down,
# z forward): pitched -20 (up) to 85 deg (down), rolled at most 30 deg.
_MAX_PITCH_UP_DEG, _MAX_PITCH_DOWN_DEG, _MAX_ROLL_DEG = 20.0, 85.0, 30.0
# A largest family that would pitch the camera over 60 deg down yields to a perpendicular
# one that pitches it under 30 deg with at least a quarter of its votes (estimate_up).
_STEEP_PITCH_DOWN_DEG, _LEVEL_PITCH_DOWN_DEG, _FLOOR_SHARE_OF_STEEP = 60.0, 30.0, 0.25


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
    n = n[np.isfinite(n).all(axis=1)]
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


def grid_up(grid: np.ndarray, smooth_px: int = 5) -> np.ndarray | None:
    """The up direction (unit, camera frame) of an organized (h, w, 3) point grid by
    :func:`estimate_up` over its normals (rows smoothed over ``smooth_px`` points first,
    1 for a grid already smoothed; every other normal voting); None when no plausible
    floor is seen."""
    normals = grid_normals(smooth_along_rows(grid, smooth_px) if smooth_px > 1 else grid, 2)
    return estimate_up(normals[::2, ::2].reshape(-1, 3))[0]


def frame_up(gravity, grid: np.ndarray | None, smooth_px: int = 5
             ) -> tuple[np.ndarray | None, str]:
    """The up direction (camera frame) of a frame and where it came from: ``"imu"``, minus
    the frame's unit ``gravity`` when it has one, else ``"estimated"`` by :func:`grid_up`
    over its organized (h, w, 3) ``grid`` (None without a grid or a plausible floor)."""
    if gravity is not None:
        return -np.asarray(gravity, dtype=float), "imu"
    return (None if grid is None else grid_up(grid, smooth_px)), "estimated"
