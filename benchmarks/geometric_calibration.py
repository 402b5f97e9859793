"""Fit the geometric detector's confidence calibration (Platt scaling) on a dataset.

    python benchmarks/geometric_calibration.py --data train6 train_noisy --limit 800

Runs the detector with the identity calibration, takes the evidence score (log-odds) of
every frame it reports stairs on and whether the label is right, and fits
``confidence = sigmoid(scale * evidence + offset)`` by maximum likelihood. Prints the two
constants (``GeometricDetector(confidence_scale=..., confidence_offset=...)``) and the
expected calibration error before and after. Fit on training data, never on the
benchmark set. Several folders (say, one rendered with a noisier sensor) pool their frames,
``--limit`` frames from each, so that the confidence holds over the conditions met.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit, logit

from stairsense.eval.dataset import find_samples, load_sample
from stairsense.eval.metrics import calibration
from stairsense.methods.geometric import GeometricDetector


def expected_calibration_error(pairs, confidences: np.ndarray) -> float:
    """The evaluation's calibration error of the (report, truth) ``pairs`` with their
    reports' confidences replaced by ``confidences``."""
    rescored = [(replace(report, confidence=float(c)), truth)
                for (report, truth), c in zip(pairs, confidences)]
    return calibration(rescored)["expected_calibration_error"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, nargs="+")
    parser.add_argument("--limit", type=int, default=None)
    args = parser.parse_args()
    detector = GeometricDetector(confidence_scale=1.0, confidence_offset=0.0)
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


if __name__ == "__main__":
    main()
