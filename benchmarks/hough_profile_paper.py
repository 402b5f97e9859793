"""The hough-profile paper's evaluation reproduced on simulator data, with ablations.

    python benchmarks/hough_profile_paper.py --data TRAIN_DIR [--bench BENCH_DIR] [--json OUT]

1. The paper's Table 1 (70/30 split and 10-fold cross validation; overall, upstairs and
   downstairs accuracy per classifier) on a balanced up/down set of 170 frames (the
   paper's size) and of every up/down frame the data set balances to, then the same with
   the third class ``none``; with the paper's feature line and with the shipped default.
2. Ablations (MLP, 5-fold cross validation over the full balanced sets): which feature
   line, normalisation, profile length, the band averaged across the feature line.
3. With ``--bench``: the classifiers of both feature lines fitted on every frame of the
   training set, scored on the benchmark set's frames (a frame without a feature line
   counts as ``none``: wrong for stairs), up/down and 3-class.

Prints Markdown tables. Seeded: the same data and ``--seed`` give the same tables.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from stairsense.eval.dataset import find_samples
from stairsense.eval.protocol import (
    balanced_subset,
    class_accuracies,
    holdout_and_cross_validation,
)
from stairsense.eval.tables import markdown_table, percent, protocol_table
from stairsense.io._files import write_json
from stairsense.methods.hough_profile import CLASSIFIERS, ProfileParams, make_classifier
from stairsense.train.hough_profile import (
    LabelledFeatures,
    fit_model,
    labelled_features,
    paper_protocol,
    training_rows,
)

TWO, THREE = ("up", "down"), ("up", "down", "none")
PAPER_SIZE = 170
DEFAULT = ProfileParams()
PAPER_LINE = dataclasses.replace(DEFAULT, feature_line="longest")
TABLE_1 = {"the paper's feature line (perpendicular to the longest step-edge line, through "
           "its centre)": PAPER_LINE,
           "the shipped default feature line (the image's centre column)": DEFAULT}
ABLATIONS = {
    "default: centre column, disparity, 64 bins, 9 px band": DEFAULT,
    "feature line: the paper's (longest line, through its centre)": PAPER_LINE,
    "feature line: perpendicular to the longest line, through the image centre":
        dataclasses.replace(DEFAULT, feature_line="centred"),
    "normalisation: depth min-max": dataclasses.replace(DEFAULT, normalization="minmax"),
    "normalisation: depth z-score": dataclasses.replace(DEFAULT, normalization="zscore"),
    "normalisation: raw metres": dataclasses.replace(DEFAULT, normalization="raw"),
    "profile length 32": dataclasses.replace(DEFAULT, profile_length=32),
    "profile length 128": dataclasses.replace(DEFAULT, profile_length=128),
    "band 1 px (a single pixel line)": dataclasses.replace(DEFAULT, band_px=1),
}


def balanced_rows(features: LabelledFeatures, classes, n: int | None, seed: int) -> np.ndarray:
    """Rows of a balanced subset of ``n`` frames (None: as many as the rarest class allows)."""
    rows = training_rows(features, classes)
    labels = features.labels[rows]
    if n is None:
        n = len(classes) * min(int(np.sum(labels == c)) for c in classes)
    return rows[balanced_subset(labels, n, classes, seed)]


def ablation_accuracy(features: LabelledFeatures, classes, seed: int) -> float:
    rows = balanced_rows(features, classes, None, seed)
    result = holdout_and_cross_validation(features.vectors[rows], features.labels[rows],
                                          lambda: make_classifier("mlp", seed), classes,
                                          folds=5, seed=seed)
    return result["cross_validation"]["overall"]


def bench_scores(train: LabelledFeatures, bench: LabelledFeatures, seed: int) -> dict:
    """Per label set and classifier: accuracies on the bench frames of those labels."""
    out = {}
    for classes in (TWO, THREE):
        model = fit_model(train, classes, CLASSIFIERS, seed)
        mask = np.isin(bench.labels, classes)
        for name, estimator in model.classifiers.items():
            predicted = np.full(mask.sum(), "none", dtype=object)
            found = bench.found[mask]
            predicted[found] = estimator.predict(bench.vectors[mask][found])
            out[f"{len(classes)}-class {name}"] = {
                **class_accuracies(bench.labels[mask], predicted.astype(str), classes),
                "frames": int(mask.sum()), "without_feature": int((~found).sum())}
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, type=Path, help="training data set folder")
    parser.add_argument("--bench", type=Path, help="benchmark data set folder")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--limit", type=int, help="only the first N frames of each set")
    parser.add_argument("--json", type=Path, help="write every figure here")
    args = parser.parse_args()
    t0 = time.perf_counter()
    variants = list(ABLATIONS.values())
    features = labelled_features(find_samples(args.data, args.limit), variants,
                                 progress=sys.stderr.isatty())
    by_params = dict(zip(variants, features))
    results: dict = {"data": str(args.data), "seed": args.seed, "tables": {}}

    print(f"training set {args.data}: {len(features[0].labels)} frames\n")
    for line_name, params in TABLE_1.items():
        feats = by_params[params]
        found = ", ".join(f"{c} {np.mean(feats.found[feats.labels == c]):.1%}" for c in THREE)
        print(f"## {line_name}\n\nframes with a feature line: {found}\n")
        for classes in (TWO, THREE):
            for size in (PAPER_SIZE, None):
                rows = balanced_rows(feats, classes, size, args.seed)
                table = paper_protocol(feats, classes, CLASSIFIERS, rows, args.seed)
                key = f"{params.feature_line}: {len(classes)}-class, {len(rows)} frames"
                results["tables"][key] = table
                print(f"### {len(classes)}-class, {len(rows)} frames (balanced; 70/30 split, "
                      "10-fold CV)\n")
                print(protocol_table(table, classes) + "\n")

    rows = []
    results["ablations"] = {}
    for name, feats in zip(ABLATIONS, features):
        two, three = (ablation_accuracy(feats, c, args.seed) for c in (TWO, THREE))
        results["ablations"][name] = {"2-class": two, "3-class": three}
        rows.append([name, percent(two), percent(three)])
    print("### ablations (MLP, 5-fold CV over the full balanced sets)\n")
    print(markdown_table(["features", "up/down", "up/down/none"], rows) + "\n")

    if args.bench is not None:
        lines = list(TABLE_1.values())
        bench_features = labelled_features(find_samples(args.bench, args.limit), lines,
                                           progress=sys.stderr.isatty())
        results["bench"] = {"data": str(args.bench)}
        rows = []
        for params, bench in zip(lines, bench_features):
            scores = bench_scores(by_params[params], bench, args.seed)
            results["bench"][params.feature_line] = scores
            rows += [[f"{params.feature_line} line, {name}", str(s["frames"]),
                      str(s["without_feature"]), percent(s["overall"]), percent(s["up"]),
                      percent(s["down"]), percent(s.get("none"))]
                     for name, s in scores.items()]
        print(f"### benchmark set {args.bench} (trained on every frame of {args.data})\n")
        print(markdown_table(["model", "frames", "no feature line", "overall",
                              "upstairs", "downstairs", "no stairs"], rows) + "\n")
    print(f"({time.perf_counter() - t0:.0f} s)")
    if args.json is not None:
        write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
