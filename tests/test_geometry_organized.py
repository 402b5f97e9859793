"""Organized-grid helpers against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from stairsense.geometry.organized import (
    copied_depth,
    frame_depth_image,
    grid_normals,
    grid_points,
    grid_steps,
    row_differences,
    smooth_along_rows,
)


def test_smoothing_averages_valid_neighbours_within_each_row_only():
    rng = np.random.default_rng(0)
    grid = rng.normal(size=(6, 9, 3)).astype(np.float32)
    grid[2, 4] = np.nan
    grid[3, :] = np.nan
    grid[5, 0] = np.nan
    out = smooth_along_rows(grid, 5)
    assert out.dtype == np.float32 and out.shape == grid.shape
    for r in range(6):
        for c in range(9):
            if not np.isfinite(grid[r, c, 0]):
                assert np.isnan(out[r, c]).all()  # holes stay holes
                continue
            window = grid[r, max(0, c - 2):c + 3]
            expected = window[np.isfinite(window[:, 0])].mean(axis=0)
            np.testing.assert_allclose(out[r, c], expected, rtol=1e-5, atol=1e-6)


def test_row_differences_span_two_rows_and_are_nan_at_the_borders():
    grid = np.arange(5 * 2 * 3, dtype=np.float32).reshape(5, 2, 3)
    diff = row_differences(grid, 1)
    assert np.isnan(diff[0]).all() and np.isnan(diff[-1]).all()
    np.testing.assert_array_equal(diff[1:-1], grid[2:] - grid[:-2])


def test_normals_of_a_plane_face_the_camera_and_are_nan_where_undefined():
    """A camera-frame grid of the plane 0.3 x + y + 0.2 z = 1 (a floor ahead, tilted): every
    normal with both neighbour pairs valid is the plane's unit normal turned to the camera;
    at the borders (gap 2) and next to a hole, NaN. The normals of every other point from
    neighbours two away are those of the half-resolution grid (what gravity uses)."""
    u, v = np.meshgrid(np.linspace(-0.6, 0.6, 21), np.linspace(0.1, 0.7, 14))
    z = 1.0 / (0.3 * u + v + 0.2)  # rays (u, v, 1) meeting the plane
    grid = (np.stack([u, v, np.ones_like(u)], axis=-1) * z[..., None]).astype(np.float32)
    grid[7, 10] = np.nan
    normals = grid_normals(grid, 2)
    assert normals.shape == grid.shape and normals.dtype == np.float32
    expected = -np.array([0.3, 1.0, 0.2]) / np.linalg.norm([0.3, 1.0, 0.2])
    defined = np.isfinite(normals[..., 0])
    hole = np.zeros(defined.shape, dtype=bool)
    hole[[5, 7, 9], 10] = hole[7, [8, 10, 12]] = True
    border = np.ones(defined.shape, dtype=bool)
    border[2:-2, 2:-2] = False
    np.testing.assert_array_equal(defined, ~hole & ~border)
    np.testing.assert_allclose(normals[defined], np.broadcast_to(expected, (defined.sum(), 3)),
                               atol=1e-5)
    np.testing.assert_array_equal(grid_normals(grid[::2, ::2], 1), normals[::2, ::2])


def _floor_depth(noise_m: float, step_m: float = 0.001, seed: int = 0) -> np.ndarray:
    """(120, 160) z-depth of a floor 1.2 m below a camera pitched 20 deg down (fx 120 px),
    with white noise of ``noise_m`` x z^2 and quantized to ``step_m``; NaN beyond 6 m."""
    rows = np.mgrid[0:120, 0:160][0].astype(float)
    y = (rows - 59.5) / 120.0
    a = np.radians(20.0)
    down = y * np.cos(a) + np.sin(a)  # the ray's downward component per unit z
    z = np.where(down > 1e-3, 1.2 / np.maximum(down, 1e-3), np.nan)
    z = z + np.random.default_rng(seed).normal(0.0, 1.0, z.shape) * noise_m * z * z
    z = np.round(z / step_m) * step_m
    return np.where(z < 6.0, z, np.nan).astype(np.float32)


def test_copied_depth_marks_a_hole_fillers_copies_and_nothing_measured():
    """A noisy floor (a D435's noise at 1 mm resolution) that lost its depth 2.5-3.9 m away
    and was hole-filled as librealsense does (each hole the farthest depth around, copied
    down and along): the copies are marked (over 90 % of them); of the measured floor,
    beyond the points next to them, under 1 % within 2 m and under 15 % beyond (there two
    equal neighbours down a column count as copies: by chance, they are some of the
    measured points too). Nothing is marked on the floor as measured,
    nor on a wall whose depth repeats down its columns because it is exact (rendered) or
    quantized in disparity (a Kinect's)."""
    pytest.importorskip("pyrealsense2")
    from stairsense.io.realsense import post_processed
    from stairsense.types import CameraIntrinsics, Frame

    measured = _floor_depth(0.004)
    assert copied_depth(measured) is None
    # A wall 2-2.25 m away, slanted across the view: rendered exactly, or through a Kinect's
    # disparity (1/8 px steps), its depth repeats down every column, as copies would.
    cols = np.arange(160, dtype=float)[None, :].repeat(120, axis=0)
    wall = 2.0 + cols / 640.0
    fx_b = 580.0 * 0.075  # a Kinect's focal length (px) times its baseline (m)
    noisy_wall = wall + np.random.default_rng(1).normal(0.0, 0.005, wall.shape) * wall ** 2
    kinect = fx_b / (np.round(fx_b / noisy_wall * 8.0) / 8.0)
    for z in (np.round(wall * 1000.0) / 1000.0, kinect):
        z = z.astype(np.float32)
        assert ((z[:-2] == z[1:-1]) & (z[1:-1] == z[2:])).mean() > 0.02
        assert copied_depth(z) is None
    holes = measured.copy()
    lost = np.zeros(holes.shape, bool)
    lost[55:80, 30:130] = True  # 2.5-3.9 m away
    holes[lost] = np.nan
    k = CameraIntrinsics(160, 120, 120.0, 120.0, 79.5, 59.5)
    filled = post_processed(Frame(depth_m=holes, intrinsics=k), ("hole-filling",)).depth_m
    assert np.isfinite(filled[lost]).all()
    copies = copied_depth(filled)
    assert copies is not None
    assert copies[lost].mean() > 0.9
    ring = np.zeros(lost.shape, bool)
    ring[54:81, 29:131] = True  # the measured points next to the copies are marked too
    kept = np.isfinite(measured) & ~ring
    assert copies[kept & (measured < 2.0)].mean() < 0.01
    assert copies[kept & (measured > 2.0)].mean() < 0.15


@pytest.mark.parametrize("name", ["five_people.pcd", "office1.pcd",
                                  "table_scene_mug_stereo_textured.pcd"])
def test_copied_depth_finds_no_copies_in_real_kinect_class_depth(shared_dir, name):
    """PCL's organized Kinect-class scenes: their depth, quantized in disparity, repeats
    over walls and floors (a sixth to a quarter of the grid in five_people and office1
    lies in patches of one value), but is no hole filler's copy: nothing is marked."""
    from stairsense.io import load_frame

    frame = load_frame(shared_dir / "realdata/PointCloudLibrary__pcl/test" / name)
    depth, intrinsics = frame_depth_image(frame)
    grid = grid_points(depth, intrinsics, *grid_steps(depth.shape))
    assert copied_depth(grid[..., 2]) is None
