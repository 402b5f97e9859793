"""Organized-grid helpers against hand-computed values."""

from __future__ import annotations

import numpy as np

from stairsense.geometry.organized import row_differences, smooth_along_rows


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
