"""Fit the geometric detector's confidence calibration (Platt scaling) and its
uncertainty model on a dataset.

    python benchmarks/geometric_calibration.py --data train6 train_noisy --limit 800

Runs the detector with the identity calibration. Confidence: takes the evidence score
(log-odds) of every frame it reports stairs on and whether the label is right, and fits
``confidence = sigmoid(scale * evidence + offset)`` by maximum likelihood. Uncertainty:
the fits' standard errors leave out what all of a flight's levels and edges share (a
residual tilt, the range's warp, where an edge is taken to lie), so that on the stairs
found in the right direction they cover too few errors; fits
``riser_height_std = hypot(rise_std_scale * se, rise_std_per_m * first-step distance)`` and
``tread_depth_std = hypot(run_std_scale * se, run_std_floor_m)`` so that the errors within
half a std and within one are the Gaussian shares (38 and 68 %; the tails hold gross
errors no std should cover). Prints the constants (``GeometricDetector(...)``) and the
calibration before and after. Fit on training data, never on the benchmark set. Several
folders (say, one rendered with a noisier sensor) pool their frames, ``--limit`` frames
from each, so that both hold over the conditions met.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit, logit
from scipy.stats import norm

from stairsense.eval.dataset import find_samples, load_sample
from stairsense.eval.metrics import calibration
from stairsense.methods.geometric import GeometricDetector, widened_std


def expected_calibration_error(pairs, confidences: np.ndarray) -> float:
    """The evaluation's calibration error of the (report, truth) ``pairs`` with their
    reports' confidences replaced by ``confidences``."""
    rescored = [(replace(report, confidence=float(c)), truth)
                for (report, truth), c in zip(pairs, confidences)]
    return calibration(rescored)["expected_calibration_error"]


# Gaussian shares of errors within these many stds, matched by the uncertainty fit.
STD_LEVELS = np.array([0.5, 1.0])


def fit_std_model(errors: np.ndarray, se: np.ndarray, floor_basis: np.ndarray
                  ) -> tuple[float, float]:
    """(scale, floor) with ``std = widened_std(se, scale, floor * floor_basis)`` (arrays (N,),
    metres; ``floor_basis`` 1 for a constant floor, the distance for one growing with it)
    whose shares of |errors| within :data:`STD_LEVELS` stds are nearest the Gaussian ones
    (least squares over a grid: scale 1-6 by 0.05, floor 0-2 cm by 0.1 mm)."""
    target = 2.0 * norm.cdf(STD_LEVELS) - 1.0
    scales = np.arange(1.0, 6.0 + 1e-9, 0.05)
    floors = np.arange(0.0, 0.02 + 1e-9, 0.0001)
    std = widened_std(se, scales[:, None, None], floors[None, :, None] * floor_basis)
    z = np.abs(errors) / np.maximum(std, 1e-9)
    shares = (z[..., None] <= STD_LEVELS).mean(axis=2)
    i, j = np.unravel_index(np.argmin(((shares - target) ** 2).sum(axis=-1)), shares.shape[:2])
    return float(scales[i]), float(floors[j])


def coverage(errors: np.ndarray, std: np.ndarray) -> str:
    z = np.abs(errors) / std
    return " / ".join(f"{np.mean(z <= level):.0%}" for level in (*STD_LEVELS, 2.0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, nargs="+")
    parser.add_argument("--limit", type=int, default=None)
    args = parser.parse_args()
    detector = GeometricDetector(confidence_scale=1.0, confidence_offset=0.0,
                                 rise_std_scale=1.0, rise_std_per_m=0.0, run_std_scale=1.0,
                                 run_std_floor_m=0.0)
    pairs = []
    samples = [s for folder in args.data for s in find_samples(folder)[: args.limit]]
    for i, sample in enumerate(samples):
        frame, truth = load_sample(sample, i)
        report = detector.detect(frame)
        if report.label != "none":
            pairs.append((report, truth))
    x = logit(np.clip([report.confidence for report, _ in pairs], 1e-9, 1 - 1e-9))
    y = np.array([report.label == truth.label for report, truth in pairs], dtype=float)

    def nll(params: np.ndarray) -> float:
        p = np.clip(expit(params[0] * x + params[1]), 1e-9, 1 - 1e-9)
        return float(-np.sum(y * np.log(p) + (1 - y) * np.log(1 - p)))

    scale, offset = minimize(nll, np.array([1.0, 0.0]), method="Nelder-Mead").x
    print(f"{len(x)} stair reports, {int(y.sum())} right")
    print(f"confidence_scale={scale:.3f}, confidence_offset={offset:.3f}")
    print(f"expected calibration error: identity {expected_calibration_error(pairs, expit(x)):.3f}"
          f", fitted {expected_calibration_error(pairs, expit(scale * x + offset)):.3f}")

    found = [(report.stairs, truth.stairs) for report, truth in pairs
             if report.label == truth.label and report.stairs.riser_height_std_m]
    rise = np.array([(p.riser_height_m - t.riser_height_m, p.riser_height_std_m,
                      p.first_step.distance_m) for p, t in found])
    run = np.array([(p.tread_depth_m - t.tread_depth_m, p.tread_depth_std_m)
                    for p, t in found if p.tread_depth_std_m and t.tread_depth_m is not None])
    rise_scale, rise_per_m = fit_std_model(rise[:, 0], rise[:, 1], rise[:, 2])
    run_scale, run_floor = fit_std_model(run[:, 0], run[:, 1], np.ones(len(run)))
    print(f"{len(rise)} risers, {len(run)} treads measured on stairs found")
    print(f"rise_std_scale={rise_scale:.2f}, rise_std_per_m={rise_per_m:.4f}, "
          f"run_std_scale={run_scale:.2f}, run_std_floor_m={run_floor:.4f}")
    levels = "/".join(f"{level:g}" for level in (*STD_LEVELS, 2.0))
    print(f"errors within {levels} std (Gaussian 38 / 68 / 95 %): riser identity "
          f"{coverage(rise[:, 0], rise[:, 1])}, fitted "
          f"{coverage(rise[:, 0], widened_std(rise[:, 1], rise_scale, rise_per_m * rise[:, 2]))};"
          f" tread identity {coverage(run[:, 0], run[:, 1])}, fitted "
          f"{coverage(run[:, 0], widened_std(run[:, 1], run_scale, run_floor))}")


if __name__ == "__main__":
    main()
