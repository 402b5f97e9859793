"""``stairsense run`` end to end on a recorded 848x480 sequence: reading each frame's files,
detecting, writing the JSON Lines reports, one thread.

    OMP_NUM_THREADS=1 taskset -c 1 python benchmarks/run_speed.py [--n 300] [--method geometric]

The sequence is a 30 fps ``walk-up`` walk (seed 0) rendered by ``stairsense sim`` into a
temporary folder first (not timed). Prints the median ms per frame of each part and the
frames per second of the whole run (the wall time of ``run``'s loop over the folder), to
set against the camera's 30 fps.
"""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from stairsense.io.sinks import JsonlSink
from stairsense.io.sources import FileSource
from stairsense.methods import get_detector


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300)
    parser.add_argument("--method", default="geometric")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "walk"
        subprocess.run([sys.executable, "-m", "stairsense", "sim", "--out", str(folder),
                        "--n", str(args.n), "--preset", "walk-up", "--seed", "0",
                        "--no-progress"], check=True, stdout=subprocess.DEVNULL)
        source = FileSource.from_folder(folder)
        detector = get_detector(args.method)
        sink = JsonlSink(io.StringIO())
        read_ms, detect_ms, write_ms = [], [], []
        start = time.perf_counter()
        frames = iter(source)
        while True:
            t0 = time.perf_counter()
            frame = next(frames, None)
            if frame is None:
                break
            t1 = time.perf_counter()
            report = detector.detect(frame)
            t2 = time.perf_counter()
            sink.write(frame, report)
            t3 = time.perf_counter()
            read_ms.append((t1 - t0) * 1e3)
            detect_ms.append((t2 - t1) * 1e3)
            write_ms.append((t3 - t2) * 1e3)
        wall = time.perf_counter() - start
    n = len(detect_ms)
    print(f"stairsense run, {args.method}, {n} frames of an 848x480 walk, one thread")
    print(f"{'part':<8} {'median ms':>10} {'p95 ms':>8}")
    for name, values in (("read", read_ms), ("detect", detect_ms), ("write", write_ms)):
        print(f"{name:<8} {np.median(values):10.2f} {np.percentile(values, 95):8.2f}")
    print(f"whole run: {n / wall:.1f} frames/s ({1e3 * wall / n:.2f} ms per frame); "
          f"the camera streams 30")
    return 0


if __name__ == "__main__":
    sys.exit(main())
