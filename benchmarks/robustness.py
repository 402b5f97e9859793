"""How a method holds up when the frames change as another camera, mounting, driver setting
or sensor model would change them.

    python benchmarks/robustness.py --data bench600 --method geometric --jobs 2

Runs the method on every frame of a simulator folder as it is and under each perturbation
of :data:`stairsense.eval.perturb.PERTURBATIONS` (a rolled camera, a mirrored scene, no
IMU or one a few degrees off, more noise, disparity ripples, disparity layers, holes, a
shorter range, and librealsense's decimation, spatial and hole-filling filters), scored against the same truth (a mirrored frame's headings
mirrored), and prints one Markdown row
per perturbation: accuracy, false alarms, recall up / down, exact step counts, riser MAE
up / down and first-step distance MAE within 3 m. Each frame's random draws (roll sign,
noise, holes) come from a generator seeded by ``--seed`` and the frame's number.
"""

from __future__ import annotations

import argparse
from multiprocessing import Pool

import numpy as np

from stairsense.cli._common import build_detectors
from stairsense.eval.dataset import find_samples, load_sample
from stairsense.eval.metrics import evaluate
from stairsense.eval.perturb import PERTURBATIONS, perturbed
from stairsense.eval.tables import markdown_table, number, percent

_state: dict = {}


def _start(method: str, samples: list, seed: int) -> None:
    _state.update(detector=build_detectors([method])[method], samples=samples, seed=seed)


def _run(job: tuple[str, int]):
    name, index = job
    frame, truth = load_sample(_state["samples"][index], index)
    frame, truth = perturbed(name, frame, truth, np.random.default_rng([_state["seed"], index]))
    return name, _state["detector"].detect(frame), truth


def row(name: str, metrics: dict) -> list[str]:
    c, g = metrics["classification"], metrics["geometry"]
    recall = [c["per_label"][label]["recall"] for label in ("up", "down")]
    riser = [g["by_direction"][d]["riser_height_cm"]["mae"] for d in ("up", "down")]
    near = g["first_step_distance_within_3m_cm"]["mae"]
    return [name, percent(c["accuracy"]), percent(c["false_alarm_rate"]),
            " / ".join(percent(r) for r in recall), percent(g["num_steps_exact"]["fraction"]),
            " / ".join(number(r) for r in riser), number(near, 1)]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="simulator folder (truth beside depth)")
    parser.add_argument("--method", default="geometric")
    parser.add_argument("--limit", type=int, help="the first N frames only")
    parser.add_argument("--only", help="perturbation names, comma-separated (default: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    names = list(PERTURBATIONS) if args.only is None else args.only.split(",")
    unknown = [n for n in names if n not in PERTURBATIONS]
    if unknown:
        parser.error(f"unknown perturbation(s) {unknown}; known: {list(PERTURBATIONS)}")
    samples = find_samples(args.data, args.limit)
    jobs = [(name, i) for name in names for i in range(len(samples))]
    with Pool(args.jobs, initializer=_start, initargs=(args.method, samples, args.seed)) as pool:
        results = pool.map(_run, jobs, chunksize=8)
    rows = []
    for name in names:
        pairs = [(report, truth) for n, report, truth in results if n == name]
        rows.append(row(name, evaluate(pairs)))
    print(f"{args.method} on {len(samples)} frames of {args.data}, perturbed\n")
    print(markdown_table(["perturbation", "accuracy", "false alarms", "recall up / down",
                          "step count exact", "riser MAE up / down, cm",
                          "first step within 3 m MAE, cm"], rows))


if __name__ == "__main__":
    main()
