"""Detector speed and memory: ms per frame and per stage, single thread, peak memory.

Frames are loaded before any timing, so file reading never counts. Per resolution, one
untimed warm-up call (JIT compilation, caches), then one timed pass over the frames, then
one untimed pass under ``tracemalloc`` (tracing slows allocation, so it never overlaps
the timed pass). Simulated frames come from ``stairsense sim`` in a subprocess so that the
simulator (Open3D, numba) never enters the measured process and its memory.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
import tracemalloc
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from stairsense.eval.dataset import find_samples
from stairsense.eval.metrics import timing_summary
from stairsense.io import load_frame

if TYPE_CHECKING:  # importing stairsense.methods imports every method
    from stairsense.methods.base import Detector
    from stairsense.types import Frame

# Thread pools read these when they start (at import), so they must be in the environment
# of a fresh process: BLAS under numpy / scipy, OpenMP, numba.
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
BENCH_CAMERAS = ("d435-640x480", "d435-848x480")
BENCH_PRESET = "mixed"
WALL_STAGE = "detect_wall"  # the wall time of the detect call, measured by the benchmark
BYTES_PER_MB = 2.0 ** 20


def is_single_threaded(environ: Mapping[str, str] = os.environ) -> bool:
    """Whether ``environ`` limits every thread pool of :data:`SINGLE_THREAD_ENV` to one."""
    return all(environ.get(name) == value for name, value in SINGLE_THREAD_ENV.items())


def simulate(out_dir, n: int, seed: int, camera: str) -> None:
    """Render ``n`` frames of :data:`BENCH_PRESET` at ``camera`` into ``out_dir`` by running
    ``stairsense sim`` in a subprocess; RuntimeError with its last stderr line on failure."""
    argv = [sys.executable, "-m", "stairsense", "sim", "--out", str(out_dir), "--n", str(n),
            "--seed", str(seed), "--preset", BENCH_PRESET, "--camera", camera, "--no-progress"]
    result = subprocess.run(argv, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        last = (result.stderr.strip().splitlines() or [f"exit code {result.returncode}"])[-1]
        raise RuntimeError(f"stairsense sim failed: {last}")


def load_frames(folder, limit: int | None = None) -> list[Frame]:
    """The frames of an evaluation data set folder (:func:`find_samples`), the first
    ``limit`` of them when given."""
    samples = find_samples(folder, limit)
    return [load_frame(s.depth_path, index=i) for i, s in enumerate(samples)]


UNORGANIZED = "unorganized"


def resolution(frame: Frame) -> str:
    """``"640x480"`` for a depth frame, ``"unorganized"`` for a point cloud."""
    if frame.depth_m is None:
        return UNORGANIZED
    height, width = frame.depth_m.shape
    return f"{width}x{height}"


def by_resolution(frames: Sequence[Frame]) -> dict[str, list[Frame]]:
    """The frames grouped by :func:`resolution`, smallest images first, point clouds last."""
    groups: dict[str, list[Frame]] = {}
    for frame in frames:
        groups.setdefault(resolution(frame), []).append(frame)

    def pixels(name: str) -> float:
        depth = groups[name][0].depth_m
        return float("inf") if depth is None else depth.size

    return {name: groups[name] for name in sorted(groups, key=pixels)}


def time_detector(detector: Detector, frames: Sequence[Frame],
                  repeats: int = 1) -> list[dict[str, float]]:
    """Per frame, the detector's own ``timing_ms`` plus :data:`WALL_STAGE`, after one
    untimed warm-up call on the first frame. With ``repeats`` > 1 every frame is
    detected that many times and the run of least wall time kept: on a shared machine
    other load only ever adds time, so the fastest run is the frame's own cost."""
    detector.detect(frames[0])
    timings = []
    for frame in frames:
        runs = []
        for _ in range(repeats):
            start = time.perf_counter()
            report = detector.detect(frame)
            wall_ms = (time.perf_counter() - start) * 1e3
            runs.append({WALL_STAGE: wall_ms, **report.timing_ms})
        timings.append(min(runs, key=lambda run: run[WALL_STAGE]))
    return timings


def traced_peak_mb(detector: Detector, frames: Sequence[Frame]) -> float:
    """The ``tracemalloc`` peak (MB) of the memory that detecting ``frames`` allocates
    (Python objects and numpy buffers; the frames themselves predate the trace)."""
    tracemalloc.start()
    try:
        for frame in frames:
            detector.detect(frame)
        _, peak_bytes = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak_bytes / BYTES_PER_MB


def peak_rss_mb() -> float:
    """This process's peak resident set size so far, MB (``ru_maxrss``: KiB on Linux,
    bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (BYTES_PER_MB if sys.platform == "darwin" else 1024.0)


def benchmark(detector: Detector, frames: Sequence[Frame], repeats: int = 1) -> dict:
    """Per resolution of ``frames``: frame count, per stage median / p95 ms
    (:func:`timing_summary`; ``total`` and the stages as the detector reports them, and
    :data:`WALL_STAGE`; of each frame's fastest of ``repeats`` runs, :func:`time_detector`),
    and the ``tracemalloc`` peak MB; then the process's peak RSS before detection (the
    frames loaded) and after it."""
    rss_loaded_mb = peak_rss_mb()
    resolutions = {}
    for name, group in by_resolution(frames).items():
        timings = time_detector(detector, group, repeats)
        resolutions[name] = {"frames": len(group), "stages_ms": timing_summary(timings),
                             "tracemalloc_peak_mb": traced_peak_mb(detector, group)}
    return {"method": detector.name, "repeats": repeats, "resolutions": resolutions,
            "peak_rss_before_detect_mb": rss_loaded_mb, "peak_rss_mb": peak_rss_mb()}


def simulated_folders(root: Path, n: int, seed: int) -> list[Path]:
    """One simulated data set of ``n`` frames per camera of :data:`BENCH_CAMERAS`, in
    sub-folders of ``root``."""
    folders = []
    for camera in BENCH_CAMERAS:
        folder = root / camera
        simulate(folder, n, seed, camera)
        folders.append(folder)
    return folders
