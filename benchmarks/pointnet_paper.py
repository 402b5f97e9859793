"""The PointNet paper's evaluation (Matsumura & Premachandra 2022, Tables 3-5) on a
benchmark set, both variants beside the geometric method, a test of the paper's claim of
rotation invariance, and the time per estimate.

    OMP_NUM_THREADS=1 taskset -c 1 python benchmarks/pointnet_paper.py --bench BENCH_DIR \
        [--models CAMERA.onnx,LEVELLED.onnx] [--rolls 0,15,30] [--limit N] [--json OUT]

1. Per method, the paper's Table 3 (3-class confusion: downstairs, upstairs, other), the
   2-class stairs / non-stairs matrix derived from it (Table 4: a flight taken for the
   other direction still counts as stairs found), and Table 5 (accuracy, precision and
   recall of stairs), with the 3-class accuracy and the false alarms on ``none`` frames.
2. Rotation invariance: the frames as unorganized clouds (as from a PLY file) turned about
   the optical axis (a camera rolled by that angle; gravity turned with it), 3-class
   accuracy per roll.
3. Per estimate (pre-processing + onnxruntime inference, on the threads onnxruntime is
   given: one by default, pin the process to one core): median and p95 over the
   benchmark frames, against the paper's 2.13 s; the training time the model records.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from stairsense.eval.dataset import find_samples, load_sample
from stairsense.eval.tables import markdown_table, percent
from stairsense.geometry.pointcloud import depth_to_points
from stairsense.io._files import write_json
from stairsense.methods import get_detector
from stairsense.types import Frame

PAPER_SECONDS = 2.13
PAPER_ORDER = (("down", "downstairs"), ("up", "upstairs"), ("none", "other"))


def rolled_cloud(frame: Frame, roll_deg: float) -> Frame:
    """The frame's valid points as an unorganized cloud seen by a camera rolled by
    ``roll_deg`` about its optical axis (points and gravity turned by -roll)."""
    points = depth_to_points(frame.depth_m, frame.intrinsics).reshape(-1, 3)
    points = points[np.isfinite(points[:, 2])]
    turn = Rotation.from_euler("z", roll_deg, degrees=True).as_matrix()  # about camera z
    gravity = None if frame.gravity is None else turn @ frame.gravity
    return Frame(points_m=(points @ turn.T).astype(np.float32), gravity=gravity,
                 source=frame.source, index=frame.index)


def paper_tables(truth: list[str], predicted: list[str]) -> dict:
    """Tables 3-5 of the paper from the true and predicted labels."""
    t, p = np.array(truth), np.array(predicted)
    matrix = [[int(np.sum((t == a) & (p == b))) for b, _ in PAPER_ORDER] for a, _ in PAPER_ORDER]
    stairs_t, stairs_p = t != "none", p != "none"
    tp, fn = int(np.sum(stairs_t & stairs_p)), int(np.sum(stairs_t & ~stairs_p))
    fp, tn = int(np.sum(~stairs_t & stairs_p)), int(np.sum(~stairs_t & ~stairs_p))
    return {"confusion_3": matrix, "confusion_2": [[tp, fn], [fp, tn]],
            "accuracy_3": float(np.mean(t == p)),
            "accuracy_2": (tp + tn) / len(t), "precision": tp / max(tp + fp, 1),
            "recall": tp / max(tp + fn, 1), "false_alarm_rate": fp / max(fp + tn, 1)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench", required=True, type=Path, help="benchmark data set folder")
    parser.add_argument("--models", help="CAMERA.onnx,LEVELLED.onnx (default: the shipped ones)")
    parser.add_argument("--rolls", default="0,15,30", help="camera rolls to test, degrees")
    parser.add_argument("--limit", type=int, help="only the first N frames")
    parser.add_argument("--json", type=Path, help="write every figure here")
    args = parser.parse_args()

    models = args.models.split(",") if args.models else [None, None]
    detectors = {"pointnet": get_detector("pointnet", **({"model_path": models[0]}
                                                         if models[0] else {})),
                 "pointnet-levelled": get_detector("pointnet-levelled", **(
                     {"model_path": models[1]} if models[1] else {})),
                 "geometric": get_detector("geometric")}
    rolls = [float(r) for r in args.rolls.split(",")]
    samples = find_samples(args.bench, args.limit)
    truth, labels = [], {name: [] for name in detectors}
    rolled = {(name, roll): [] for name in detectors for roll in rolls}
    times = {name: [] for name in detectors}
    for index, sample in enumerate(tqdm(samples, desc="frames", file=sys.stderr)):
        frame, true = load_sample(sample, index)
        truth.append(true.label)
        for name, detector in detectors.items():
            report = detector.detect(frame)
            labels[name].append(report.label)
            times[name].append(report.timing_ms["total"])
            for roll in rolls:
                rolled[name, roll].append(detector.detect(rolled_cloud(frame, roll)).label)

    results = {"frames": len(samples), "data": str(args.bench), "methods": {}}
    for name, detector in detectors.items():
        tables = paper_tables(truth, labels[name])
        tables["rolls"] = {str(r): float(np.mean(np.array(rolled[name, r]) == truth))
                           for r in rolls}
        ms = np.array(times[name])
        tables["per_estimate_ms"] = {"median": float(np.median(ms)),
                                     "p95": float(np.percentile(ms, 95))}
        model = getattr(detector, "model_", None)
        if model is not None:
            tables["model"] = detector.model_name_
            tables["training"] = model.training.get("training", {})
        results["methods"][name] = tables

    print(f"the PointNet paper's evaluation on {len(samples)} frames of {args.bench}\n")
    header = ["", *(label for _, label in PAPER_ORDER)]
    for name, t in results["methods"].items():
        print(f"{name}: 3-class confusion (Table 3; rows truth, columns predicted)")
        print(markdown_table(header, [[f"truth {label}", *map(str, row)]
                                      for (_, label), row in zip(PAPER_ORDER, t["confusion_3"])]))
        print(f"\n{name}: stairs / non-stairs (Table 4)")
        print(markdown_table(["", "predicted stairs", "predicted non-stairs"],
                             [["truth stairs", *map(str, t["confusion_2"][0])],
                              ["truth non-stairs", *map(str, t["confusion_2"][1])]]))
        print()
    names = list(results["methods"])
    rows = [["3-class accuracy", *(percent(results["methods"][n]["accuracy_3"]) for n in names)],
            ["stairs / non-stairs accuracy",
             *(percent(results["methods"][n]["accuracy_2"]) for n in names)],
            ["stairs precision", *(percent(results["methods"][n]["precision"]) for n in names)],
            ["stairs recall", *(percent(results["methods"][n]["recall"]) for n in names)],
            ["false alarms (truth none)",
             *(percent(results["methods"][n]["false_alarm_rate"]) for n in names)]]
    rows += [[f"3-class accuracy, camera rolled {r:g} deg (clouds)",
              *(percent(results["methods"][n]["rolls"][str(r)]) for n in names)] for r in rolls]
    rows.append(["per estimate: median / p95, ms",
                 *(f"{results['methods'][n]['per_estimate_ms']['median']:.1f} / "
                   f"{results['methods'][n]['per_estimate_ms']['p95']:.1f}" for n in names)])
    rows.append(["speed-up on the paper's 2.13 s (median)",
                 *(f"{PAPER_SECONDS * 1e3 / results['methods'][n]['per_estimate_ms']['median']:.0f}x"
                   for n in names)])
    rows.append(["training time (recorded by the model), min",
                 *(f"{results['methods'][n]['training']['seconds'] / 60:.0f}"
                   if "training" in results["methods"][n] else "-" for n in names)])
    print("Table 5 and beyond")
    print(markdown_table(["", *names], rows))
    if args.json is not None:
        write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
