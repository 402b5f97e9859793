"""Train a learned detection method on a labelled data set (a ``stairsense sim`` folder or
any folder of ``<stem>.truth.json`` files with their depth, colour and camera files).

``train hough-profile`` computes the depth profile of every frame along the chosen
feature line (the image's centre column, or the Hough-line variants), fits the SVM,
Gaussian and Multinomial Naive Bayes and MLP classifiers on the frames of the chosen
classes that gave a profile, and writes them with their feature parameters to one
skops model file. ``--protocol`` also prints the paper's evaluation over those frames
(stratified 70/30 split and 10-fold cross validation, overall and per-class accuracy).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stairsense.cli.sim import int_at_least
from stairsense.errors import InputError
from stairsense.eval.dataset import find_samples
from stairsense.eval.tables import frames, markdown_table, percent
from stairsense.io._files import read_json
from stairsense.io.dataset_files import MANIFEST

NAME = "train"
HELP = "train a learned method (hough-profile) on a labelled data set"
LABEL_SETS = {"up,down,none": ("up", "down", "none"), "up,down": ("up", "down")}


def _classifier_names(text: str) -> tuple[str, ...]:
    from stairsense.methods.hough_profile import CLASSIFIERS

    names = tuple(n.strip() for n in text.split(","))
    unknown = [n for n in names if n not in CLASSIFIERS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"unknown classifier(s) {', '.join(unknown)!s}; "
                                         f"choose from {', '.join(CLASSIFIERS)}")
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from stairsense.methods.hough_profile import (
        CLASSIFIERS,
        FEATURE_LINES,
        NORMALIZATIONS,
        ProfileParams,
    )

    methods = parser.add_subparsers(dest="method", metavar="METHOD", required=True,
                                    parser_class=type(parser))
    hp = methods.add_parser("hough-profile", help="Hough-line depth profile + SVM / NB / MLP")
    defaults = ProfileParams()
    hp.add_argument("--data", required=True, type=Path, metavar="DIR",
                    help="labelled data set folder")
    hp.add_argument("--out", required=True, type=Path, metavar="MODEL",
                    help="model file to write (.skops)")
    hp.add_argument("--classes", choices=sorted(LABEL_SETS), default="up,down,none",
                    help="the labels to learn (default up,down,none; up,down is the paper's)")
    hp.add_argument("--classifiers", type=_classifier_names, default=CLASSIFIERS,
                    metavar="NAME[,NAME...]", help=f"default {','.join(CLASSIFIERS)}")
    hp.add_argument("--profile-length", type=int_at_least(4), default=defaults.profile_length,
                    metavar="L", help=f"feature vector length (default {defaults.profile_length})")
    hp.add_argument("--normalization", choices=NORMALIZATIONS, default=defaults.normalization,
                    help=f"profile normalisation (default {defaults.normalization})")
    hp.add_argument("--feature-line", choices=FEATURE_LINES, default=defaults.feature_line,
                    help=f"where the profile is taken (default {defaults.feature_line})")
    hp.add_argument("--seed", type=int, default=0, help="classifier seed (default 0)")
    hp.add_argument("--limit", type=int_at_least(1), metavar="N",
                    help="use only the first N frames")
    hp.add_argument("--protocol", action="store_true",
                    help="also print the paper's 70/30 split and 10-fold cross validation")
    hp.add_argument("--no-progress", action="store_true",
                    help="no progress bar (default: shown when stderr is a terminal)")


def protocol_table(results: dict[str, dict], classes: tuple[str, ...]) -> str:
    """The paper's Table 1 layout: per classifier, overall and per-class accuracy of the
    70/30 split and of 10-fold cross validation."""
    names = {"up": "upstairs", "down": "downstairs", "none": "no stairs"}
    header = ["classifier"]
    for part in ("70/30", "10-fold CV"):
        header += [f"{part} overall"] + [f"{part} {names[c]}" for c in classes]
    header.append("CV fold mean ± sd")
    rows = []
    for name, r in results.items():
        row = [name]
        for part in ("holdout", "cross_validation"):
            row += [percent(r[part]["overall"])] + [percent(r[part][c]) for c in classes]
        cv = r["cross_validation"]
        row.append(f"{100 * cv['fold_mean']:.1f} ± {100 * cv['fold_std']:.1f} %")
        rows.append(row)
    return markdown_table(header, rows)


def _source(data: Path) -> dict:
    """Where a data set came from, for the model's training record (its manifest's seed
    and preset when it has one)."""
    folder = data.parent if data.name == MANIFEST else data
    manifest = folder / MANIFEST
    info = {"folder": folder.name}
    if manifest.is_file():
        m = read_json(manifest)
        if isinstance(m, dict):
            info.update({k: m[k] for k in ("generator", "preset", "seed", "frames", "sensor")
                         if k in m})
    return info


def run(args: argparse.Namespace) -> int:
    from stairsense.methods.hough_profile import ProfileParams
    from stairsense.train.hough_profile import (
        fit_model,
        labelled_features,
        paper_protocol,
        training_rows,
    )

    samples = find_samples(args.data, args.limit)
    if not args.out.parent.is_dir():  # before minutes of training, not after
        raise InputError("the model's folder does not exist", args.out.parent)
    params = ProfileParams(feature_line=args.feature_line, profile_length=args.profile_length,
                           normalization=args.normalization)
    classes = LABEL_SETS[args.classes]
    progress = not args.no_progress and sys.stderr.isatty()
    (features,) = labelled_features(samples, [params], progress)
    model = fit_model(features, classes, args.classifiers, args.seed, _source(args.data))
    rows = training_rows(features, classes)
    counts = [[c, str(int((features.labels == c).sum())),
               str(int((features.labels[rows] == c).sum()))] for c in classes]
    print(f"hough-profile: {frames(len(samples))} from {args.data}; "
          f"{frames(len(rows))} with a feature line trained {', '.join(args.classifiers)}")
    print(markdown_table(["label", "frames", "with a feature line"], counts))
    if args.protocol:
        results = paper_protocol(features, classes, args.classifiers, rows, args.seed)
        print(f"\nthe paper's protocol over those {frames(len(rows))}:")
        print(protocol_table(results, classes))
    model.save(args.out)
    print(f"\nwrote {args.out}")
    return 0
