"""The main job on built-in data: the geometric detector (or ``--method``) over a simulated
walk towards and up a staircase, a walk towards a descending one (30 fps, the D435 sensor
model, exact truth), and the real sample frames the package ships (see
``stairsense/data/samples/ATTRIBUTION.md``). Prints a results table and writes, into
``--out``, the reports (``<part>.jsonl``), overlay videos (``<part>.mp4``; the real
frames as PNG pictures in ``real/``) and MCAP files for Foxglove (``<part>.mcap``, with
the foxglove extra).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

from stairsense.cli._common import DEFAULT_METHOD, add_model_argument, build_detectors
from stairsense.cli.run import process
from stairsense.cli.sim import int_at_least
from stairsense.eval.tables import markdown_table, number
from stairsense.io.sinks import JsonlSink, OverlaySink
from stairsense.io.sources import FileSource

NAME = "demo"
HELP = "run a method over built-in data (simulated walks, real samples) and show the results"
WALKS = ("walk-up", "walk-down")


class _Recorder:
    """A sink that keeps (report, truth) pairs; the truth of frame i is ``truths[i]``."""

    def __init__(self, truths):
        self.truths, self.pairs = truths, []

    def write(self, frame, report):
        self.pairs.append((report, self.truths[frame.index] if self.truths else None))

    def close(self):
        pass


def _walk_frames(preset: str, n: int, seed: int, truths: list):
    from stairsense.sim.generate import iter_frames

    for sim in iter_frames(seed, n, preset):
        truths.append(sim.truth)
        yield sim.frame


def _walk_row(part: str, pairs) -> list[str]:
    n = len(pairs)
    direction = part.split("-")[1]
    truth_stairs = [i for i, (_, t) in enumerate(pairs) if t.label == direction]
    right = [i for i in truth_stairs if pairs[i][0].label == direction]
    false = sum(r.label != "none" and r.label != t.label for r, t in pairs)
    first = right[0] if right else None
    warned_at = (number(pairs[first][1].stairs.first_step.distance_m, 2)
                 if first is not None else "-")
    return [part, str(n), f"{len(truth_stairs)}", f"{len(right)}", str(false),
            "-" if first is None else f"frame {first}, {warned_at} m"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("stairsense-demo"), metavar="DIR",
                        help="output folder (default ./stairsense-demo; created if missing)")
    parser.add_argument("--method", default=DEFAULT_METHOD, metavar="NAME",
                        help=f"detection method (default {DEFAULT_METHOD})")
    add_model_argument(parser)
    parser.add_argument("--n", type=int_at_least(1), default=75, metavar="N",
                        help="frames per simulated walk (default 75: 2.5 s at 30 fps)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the walks (default 0)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: shown when stderr is a terminal)")


def run(args: argparse.Namespace) -> int:
    from stairsense.data import sample_paths

    detector = build_detectors([args.method], args.model)[args.method]
    args.out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress and sys.stderr.isatty()
    walk_rows, outputs = [], []
    from stairsense.io.foxglove_mcap import McapSink

    with_mcap = importlib.util.find_spec("foxglove") is not None
    if not with_mcap:
        print("no MCAP files: they need the foxglove extra (pip install "
              "'stairsense[foxglove]')", file=sys.stderr)

    def mcap(part: str) -> list:
        if not with_mcap:
            return []
        outputs.append(args.out / f"{part}.mcap")
        return [McapSink(args.out / f"{part}.mcap")]

    for part in WALKS:
        truths: list = []
        recorder = _Recorder(truths)
        with open(args.out / f"{part}.jsonl", "w", encoding="utf-8") as stream:
            sinks = [JsonlSink(stream), OverlaySink(args.out / f"{part}.mp4"), recorder,
                     *mcap(part)]
            interrupted, _ = process(detector, _walk_frames(part, args.n, args.seed, truths),
                                     sinks, args.n, f"{args.method} on sim:{part}", progress)
        if interrupted:
            return 130
        walk_rows.append(_walk_row(part, recorder.pairs))
        outputs += [args.out / f"{part}.jsonl", args.out / f"{part}.mp4"]
    real = FileSource([(p, None) for p in sample_paths()], name="real samples")
    recorder = _Recorder(None)
    with open(args.out / "real.jsonl", "w", encoding="utf-8") as stream:
        sinks = [JsonlSink(stream), OverlaySink(args.out / "real"), recorder, *mcap("real")]
        interrupted, _ = process(detector, real, sinks, real.frames_total,
                                 f"{args.method} on the real samples", progress)
    if interrupted:
        return 130
    outputs += [args.out / "real.jsonl", args.out / "real"]

    print(f"{args.method}: simulated walks (seed {args.seed}, {args.n} frames at 30 fps each)")
    header = ["walk", "frames", "frames with stairs (truth)", "found, right direction",
              "false alarms", "first warning (truth distance)"]
    print(markdown_table(header, walk_rows))
    print(f"\n{args.method}: real sample frames")
    rows = []
    for path, (report, _) in zip(sample_paths(), recorder.pairs):
        s = report.stairs
        rows.append([path.name, report.label,
                     "-" if s is None or s.num_steps is None else str(s.num_steps),
                     "-" if s is None or s.riser_height_m is None
                     else f"{100 * s.riser_height_m:.1f} cm",
                     "-" if s is None or s.first_step is None
                     else f"{s.first_step.distance_m:.2f} m",
                     number(report.camera_height_m, 2)])
    print(markdown_table(["frame", "label", "steps", "riser", "first step", "camera height, m"],
                         rows))
    print("\nwritten: " + ", ".join(str(p) for p in outputs))
    print("sources and licences of the real frames: stairsense/data/samples/ATTRIBUTION.md")
    return 0
