"""Benchmark a detection method: median and p95 ms per frame and per stage, single thread,
and peak memory.

Frames come from ``--data`` (any folder ``stairsense eval`` accepts; its first N frames
with ``--n``), else from ``stairsense sim`` (preset mixed) run in a subprocess: N frames
at 640x480 and N at 848x480 into a temporary folder. All frames are loaded first; then per
resolution one untimed warm-up call, one timed pass (with ``--repeats K``, every frame
timed K times and its fastest run kept: on a shared machine other load only adds time) and
one untimed pass under ``tracemalloc``. Rows: ``detect_wall`` (the wall time of each detect call, measured
here), ``total`` and the stages as the method reports them in ``timing_ms``.

Single thread: the benchmark runs in a process whose environment sets OMP_NUM_THREADS,
OPENBLAS_NUM_THREADS, MKL_NUM_THREADS and NUMBA_NUM_THREADS to 1 (when they are not, the
command reruns itself in such a process), and with ``cv2.setNumThreads(1)``. Peak memory:
the process's peak RSS, after loading the frames and after detection (the difference is
what detection adds), and the ``tracemalloc`` peak of what detection allocates.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from stairsense.cli._common import DEFAULT_METHOD, add_model_argument, build_detectors
from stairsense.cli.sim import int_at_least
from stairsense.eval.bench import (
    BENCH_CAMERAS,
    SINGLE_THREAD_ENV,
    benchmark,
    is_single_threaded,
    load_frames,
    simulated_folders,
)
from stairsense.eval.tables import bench_table, number
from stairsense.io._files import write_json

NAME = "bench"
HELP = "time a detection method per frame and per stage, single thread, and its memory"
DEFAULT_FRAMES = 30


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", type=Path, metavar="DIR",
                        help="data set folder to time on (default: simulate frames)")
    parser.add_argument("--method", default=DEFAULT_METHOD, metavar="NAME",
                        help=f"detection method (default {DEFAULT_METHOD})")
    add_model_argument(parser)
    parser.add_argument("--n", type=int_at_least(1), metavar="N",
                        help=f"frames simulated per resolution (default {DEFAULT_FRAMES}); "
                             "with --data, time only its first N frames")
    parser.add_argument("--seed", type=int_at_least(0), default=0, metavar="S",
                        help="simulator seed (default 0)")
    parser.add_argument("--repeats", type=int_at_least(1), default=1, metavar="K",
                        help="time every frame K times and keep its fastest run (default 1)")
    parser.add_argument("--json", type=Path, metavar="OUT", help="write the results here")


def command_line(args: argparse.Namespace) -> list[str]:
    """The ``stairsense bench`` arguments that reproduce ``args``."""
    argv = ["--method", args.method, "--seed", str(args.seed), "--repeats", str(args.repeats)]
    for option, value in (("--data", args.data), ("--model", args.model), ("--n", args.n),
                          ("--json", args.json)):
        if value is not None:
            argv += [option, str(value)]
    return argv


def _rerun_single_threaded(args: argparse.Namespace) -> int:
    """Run this benchmark again in a fresh process with one thread per pool."""
    argv = [sys.executable, "-m", "stairsense", NAME, *command_line(args)]
    return subprocess.run(argv, env={**os.environ, **SINGLE_THREAD_ENV}, check=False).returncode


def summary(result: dict) -> str:
    """The printed benchmark: the stage table and the memory figures."""
    resolutions = result["resolutions"]
    traced = ", ".join(f"{name} {number(r['tracemalloc_peak_mb'], 1)} MB"
                       for name, r in resolutions.items())
    fastest = (f", each frame's fastest of {result['repeats']} runs"
               if result["repeats"] > 1 else "")
    return "\n".join([f"method {result['method']}, one thread{fastest}", "",
                      bench_table(resolutions), "",
                      f"tracemalloc peak during detect: {traced}",
                      (f"peak RSS of the process: {number(result['peak_rss_mb'], 1)} MB "
                       f"({number(result['peak_rss_before_detect_mb'], 1)} MB with the "
                       "frames loaded, before detection)")])


def run(args: argparse.Namespace) -> int:
    if not is_single_threaded():
        return _rerun_single_threaded(args)
    import cv2

    cv2.setNumThreads(1)
    detector = build_detectors([args.method], args.model)[args.method]
    with tempfile.TemporaryDirectory(prefix="stairsense-bench-") as tmp:
        if args.data is not None:
            frames = load_frames(args.data, args.n)
        else:
            try:
                folders = simulated_folders(Path(tmp), args.n or DEFAULT_FRAMES, args.seed)
            except RuntimeError as err:
                print(f"stairsense: error: {err}", file=sys.stderr)
                return 1
            frames = [frame for folder in folders for frame in load_frames(folder)]
    result = {**benchmark(detector, frames, args.repeats), "data": None if args.data is None else str(args.data),
              "simulated": None if args.data is not None else list(BENCH_CAMERAS),
              "seed": args.seed, "threads_env": SINGLE_THREAD_ENV}
    print(summary(result))
    if args.json is not None:
        write_json(args.json, result)
    return 0
