"""Score detection methods against the ground truth of a data set.

The data set is a folder of ``<stem>.truth.json`` files, each with its ``<stem>.depth.png``
(or ``.depth.npy``) and ``<stem>.camera.json`` beside it, as ``stairsense sim`` writes
them; frames are taken in sorted order. Every method runs on every frame (each frame is
read once). Prints the metrics of the methods side by side (one row per metric, one column
per method), then per method its confusion matrix and confidence reliability bins, as
Markdown pipe tables. ``--json OUT`` writes every metric and every frame's report:
``{"data", "frames", "truth_files": [NAME, ...], "methods": {NAME: metrics}, "reports":
{NAME: [SPEC report, ...]}}``, the reports in the order of ``truth_files``, so that
methods can be compared frame by frame.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm

from stairsense.cli._common import DEFAULT_METHOD, add_model_argument, build_detectors
from stairsense.cli.sim import int_at_least
from stairsense.eval.dataset import Sample, find_samples, load_sample
from stairsense.eval.metrics import Pair, evaluate
from stairsense.eval.tables import (
    confusion_table,
    frames,
    metrics_table,
    number,
    reliability_table,
)
from stairsense.io._files import write_json

if TYPE_CHECKING:
    from stairsense.methods.base import Detector

NAME = "eval"
HELP = "score detection methods against a data set's ground truth"


def method_names(text: str) -> list[str]:
    """An argparse type: comma-separated method names, each once."""
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"expected NAME[,NAME...], got {text!r}")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise argparse.ArgumentTypeError(f"method(s) listed twice: {', '.join(repeated)}")
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, type=Path, metavar="DIR",
                        help="data set folder (truth, depth and camera files)")
    parser.add_argument("--method", "--methods", dest="methods", type=method_names,
                        default=[DEFAULT_METHOD], metavar="NAME[,NAME...]",
                        help=f"method(s) to evaluate, side by side (default {DEFAULT_METHOD})")
    add_model_argument(parser)
    parser.add_argument("--limit", type=int_at_least(1), metavar="N",
                        help="evaluate only the first N frames")
    parser.add_argument("--json", type=Path, metavar="OUT", help="write every metric here")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: shown when stderr is a terminal)")


def predict(detectors: dict[str, Detector], samples: Sequence[Sample],
            progress: bool) -> dict[str, list[Pair]]:
    """Per method name, the (predicted, truth) pair of every sample, each read once."""
    pairs: dict[str, list[Pair]] = {name: [] for name in detectors}
    with tqdm(total=len(samples), desc="eval", unit="frame", file=sys.stderr,
              disable=not progress) as bar:
        for index, sample in enumerate(samples):
            frame, truth = load_sample(sample, index)
            for name, detector in detectors.items():
                pairs[name].append((detector.detect(frame), truth))
            bar.update(1)
    return pairs


def report(metrics_by_method: dict[str, dict], data: Path) -> str:
    """The printed evaluation: the side-by-side table, then per method its confusion
    matrix and reliability bins."""
    n = next(iter(metrics_by_method.values()))["frames"]
    parts = [f"evaluation of {frames(n)} from {data}",
             metrics_table(metrics_by_method)]
    for name, metrics in metrics_by_method.items():
        calibration = metrics["calibration"]
        parts += [f"{name}: confusion (rows truth, columns predicted)",
                  confusion_table(metrics["classification"]["confusion"]),
                  (f"{name}: confidence reliability ({frames(calibration['frames'])}, expected "
                   f"calibration error {number(calibration['expected_calibration_error'], 3)})"),
                  reliability_table(calibration)]
    return "\n\n".join(parts)


def run(args: argparse.Namespace) -> int:
    samples = find_samples(args.data, args.limit)
    detectors = build_detectors(args.methods, args.model)
    progress = not args.no_progress and sys.stderr.isatty()
    pairs = predict(detectors, samples, progress)
    metrics = {name: evaluate(method_pairs) for name, method_pairs in pairs.items()}
    print(report(metrics, args.data))
    if args.json is not None:
        write_json(args.json, {
            "data": str(args.data), "frames": len(samples),
            "truth_files": [sample.truth_path.name for sample in samples], "methods": metrics,
            "reports": {name: [predicted.to_dict() for predicted, _ in method_pairs]
                        for name, method_pairs in pairs.items()}})
    return 0
