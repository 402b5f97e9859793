"""Organized-grid helpers against hand-computed values."""

from __future__ import annotations

import numpy as np

from stairsense.geometry.organized import grid_normals, row_differences, smooth_along_rows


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
