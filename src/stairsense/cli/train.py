"""Train a learned detection method on a labelled data set (a ``stairsense sim`` folder or
any folder of ``<stem>.truth.json`` files with their depth, colour and camera files).

``train hough-profile`` computes the depth profile of every frame along the chosen
feature line (the image's centre column, or the Hough-line variants), fits the SVM,
Gaussian and Multinomial Naive Bayes and MLP classifiers on the frames of the chosen
classes that gave a profile, and writes them with their feature parameters to one
skops model file. ``--protocol`` also prints the paper's evaluation over those frames
(stratified 70/30 split and 10-fold cross validation, overall and per-class accuracy).

``train pointnet`` (the ``learn`` extra: torch) voxel-down-samples the cloud in front of
the camera of every frame, trains PointNet on them (augmented anew each epoch, early
stopping on a stratified validation split, a temperature fitted on it) and exports the
network with its pre-processing parameters to one ONNX model file, which detection runs
with onnxruntime.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import asdict
from pathlib import Path

from stairsense import __version__
from stairsense.cli.sim import int_at_least
from stairsense.errors import InputError
from stairsense.eval.dataset import find_samples
from stairsense.eval.tables import frames, markdown_table, percent, protocol_table
from stairsense.io._files import read_json
from stairsense.io.dataset_files import MANIFEST

NAME = "train"
HELP = "train a learned method (hough-profile, pointnet) on a labelled data set"
LABEL_SETS = {"up,down,none": ("up", "down", "none"), "up,down": ("up", "down")}


def _classifier_names(text: str) -> tuple[str, ...]:
    from stairsense.methods.hough_profile import CLASSIFIERS

    names = tuple(n.strip() for n in text.split(","))
    unknown = [n for n in names if n not in CLASSIFIERS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown classifier(s) {', '.join(unknown)}; "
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
    _data_arguments(hp, ".skops")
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
    hp.add_argument("--protocol", action="store_true",
                    help="also print the paper's 70/30 split and 10-fold cross validation")
    _add_pointnet(methods)


def _data_arguments(parser: argparse.ArgumentParser, suffix: str) -> None:
    """The arguments every method's training takes."""
    parser.add_argument("--data", required=True, type=Path, metavar="DIR",
                        help="labelled data set folder")
    parser.add_argument("--out", required=True, type=Path, metavar="MODEL",
                        help=f"model file to write ({suffix})")
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--limit", type=int_at_least(1), metavar="N",
                        help="use only the first N frames")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: shown when stderr is a terminal)")


def _float_where(holds, requirement: str):
    """An argparse type: a float for which ``holds(value)``, else an error saying it must
    be ``requirement``."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not holds(value):
            raise argparse.ArgumentTypeError(f"must be {requirement}, got {text}")
        return value
    return parse


_positive_float = _float_where(lambda v: v > 0, "positive")
_unit_fraction = _float_where(lambda v: 0 <= v < 1, "in [0, 1)")


def _add_pointnet(methods) -> None:
    from stairsense.methods.pointnet import CloudParams
    from stairsense.train.pointnet import (  # numpy only: --help needs no torch
        LR_SCHEDULES,
        TrainingParams,
    )

    pn = methods.add_parser("pointnet", help="PointNet on voxel-down-sampled point clouds")
    _data_arguments(pn, ".onnx")
    cloud, fit = CloudParams(), TrainingParams()
    pn.add_argument("--points", type=int_at_least(8), default=cloud.points, metavar="N",
                    help=f"points per cloud (default {cloud.points})")
    pn.add_argument("--voxel-size", type=_positive_float, default=cloud.voxel_size_m,
                    metavar="M", help=f"voxel edge, metres (default {cloud.voxel_size_m})")
    pn.add_argument("--level", action="store_true",
                    help="level the clouds by gravity first (default: camera frame, the paper's)")
    pn.add_argument("--epochs", type=int_at_least(1), default=fit.epochs,
                    help=f"most epochs (default {fit.epochs})")
    pn.add_argument("--batch", type=int_at_least(2), default=fit.batch_size,
                    metavar="B", help=f"batch size (default {fit.batch_size})")
    pn.add_argument("--lr", type=_positive_float, default=fit.learning_rate,
                    help=f"Adam's learning rate (default {fit.learning_rate})")
    pn.add_argument("--schedule", choices=LR_SCHEDULES, default=fit.lr_schedule,
                    help=f"learning-rate schedule: step (x{fit.lr_decay} every "
                         f"{fit.lr_step_epochs} epochs, PointNet's) or cosine (down to 0 "
                         f"over the epochs); default {fit.lr_schedule}")
    pn.add_argument("--ema", type=_unit_fraction, default=fit.ema_decay, metavar="DECAY",
                    help="validate and keep a moving average of the weights with this decay "
                         f"per batch, e.g. 0.999 (default {fit.ema_decay}: the weights as "
                         "trained)")
    pn.add_argument("--patience", type=int_at_least(1), default=fit.patience,
                    metavar="E", help="stop after E epochs without a better validation "
                                      f"accuracy (default {fit.patience})")
    pn.add_argument("--width", type=_positive_float, default=fit.width,
                    help="scale of every hidden layer (default 1: the paper's network)")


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
    if not args.out.parent.is_dir():  # before minutes of training, not after
        raise InputError("the model's folder does not exist", args.out.parent)
    samples = find_samples(args.data, args.limit)
    progress = not args.no_progress and sys.stderr.isatty()
    if args.method == "pointnet":
        return _run_pointnet(args, samples, progress)
    return _run_hough_profile(args, samples, progress)


def _run_hough_profile(args: argparse.Namespace, samples, progress: bool) -> int:
    from stairsense.methods.hough_profile import ProfileParams
    from stairsense.train.hough_profile import (
        fit_model,
        labelled_features,
        paper_protocol,
        training_rows,
    )

    params = ProfileParams(feature_line=args.feature_line, profile_length=args.profile_length,
                           normalization=args.normalization)
    classes = LABEL_SETS[args.classes]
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


def _run_pointnet(args: argparse.Namespace, samples, progress: bool) -> int:
    from stairsense.methods.pointnet import CLASSES, CloudParams
    from stairsense.train.pointnet import TrainingParams, voxel_clouds
    from stairsense.train.pointnet_torch import export_onnx, train_pointnet

    params = CloudParams(points=args.points, voxel_size_m=args.voxel_size, level=args.level)
    training = TrainingParams(epochs=args.epochs, batch_size=args.batch, learning_rate=args.lr,
                              patience=args.patience, width=args.width,
                              lr_schedule=args.schedule, ema_decay=args.ema)
    started = time.perf_counter()
    data = voxel_clouds(samples, params, progress)
    prepared_s = time.perf_counter() - started
    counts = [[c, str(int((data.labels == c).sum()))] for c in CLASSES]
    print(f"pointnet: {frames(len(samples))} from {args.data}; {len(data.clouds)} clouds "
          f"({data.skipped} frames gave none) in {prepared_s:.0f} s")
    print(markdown_table(["label", "clouds"], counts))
    if len(set(data.labels.tolist())) < 2:
        raise InputError("the data set's usable frames hold fewer than two of the labels "
                         f"{', '.join(CLASSES)}", args.data)
    def log(record: dict) -> None:  # one line an epoch where no progress bar shows
        if not progress:
            print(f"epoch {record['epoch']}/{training.epochs}: loss {record['loss']:.4f}, "
                  f"validation accuracy {percent(record.get('val_accuracy'))}"
                  + (f" ({record['kept']})" if "kept" in record else ""),
                  file=sys.stderr, flush=True)

    result = train_pointnet(data, training, args.seed, progress, log)
    last = result.history[-1]
    print(f"\ntrained {len(result.history)} epochs in {result.seconds:.0f} s "
          f"({result.seconds / len(result.history):.1f} s per epoch); best epoch "
          f"{result.best_epoch}, validation accuracy "
          f"{percent(result.validation.get('accuracy', float('nan')))} on "
          f"{result.validation['clouds']} clouds, temperature {result.temperature:.3f}; "
          f"last loss {last['loss']:.3f}")
    record = {"source": _source(args.data), "seed": args.seed, "frames": len(samples),
              "clouds_per_label": {c: int(n) for c, n in counts},
              "training": {**asdict(training), "epochs_run": len(result.history),
                           "best_epoch": result.best_epoch, "seconds": round(result.seconds, 1),
                           "threads": result.threads},
              "validation": result.validation, "history": result.history,
              "stairsense_version": __version__}
    export_onnx(result.net, params, args.out, result.temperature, record)
    print(f"\nwrote {args.out}")
    return 0
