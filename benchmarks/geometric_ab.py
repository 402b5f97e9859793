"""The geometric detector against its own code at an earlier commit, run alternately frame
by frame, single thread: how much a change saves, on a shared machine whose speed drifts.

    OMP_NUM_THREADS=1 taskset -c 1 python benchmarks/geometric_ab.py --rev REV [--n 30] [--seed 7]

The frames are ``bench``'s (``stairsense sim`` of the ``mixed`` preset at 848x480, rendered
into a temporary folder first, not timed; ``--data DIR`` takes a folder instead). The old
``stairsense/methods/geometric.py`` is read from ``git show REV:...`` and imported beside the
current one (the rest of the package is today's). Each frame is detected ``--repeats`` times
by each code in turn and its fastest run kept; prints both medians and the median of the
per-frame differences, and whether every report is the same.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from stairsense.eval.bench import load_frames, simulate
from stairsense.methods.geometric import GeometricDetector

MODULE = "src/stairsense/methods/geometric.py"


def old_detector(rev: str, folder: Path) -> GeometricDetector:
    """A detector of ``stairsense.methods.geometric`` as it was at ``rev``."""
    root = Path(__file__).resolve().parent.parent
    source = subprocess.run(["git", "-C", str(root), "show", f"{rev}:{MODULE}"],
                            capture_output=True, text=True, check=True).stdout
    path = folder / "geometric_old.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("geometric_old", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["geometric_old"] = module
    spec.loader.exec_module(module)
    return module.GeometricDetector()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rev", required=True, help="the commit to compare against")
    parser.add_argument("--data", type=Path, help="a data set folder (default: render one)")
    parser.add_argument("--n", type=int, default=30)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.data
        if folder is None:
            folder = Path(tmp) / "frames"
            simulate(folder, args.n, args.seed, "d435-848x480")
        frames = load_frames(folder)
        detectors = {"old": old_detector(args.rev, Path(tmp)), "new": GeometricDetector()}
        fastest = {name: np.full(len(frames), np.inf) for name in detectors}
        same = True
        for _ in range(args.repeats):
            for i, frame in enumerate(frames):
                reports = {}
                for name, detector in detectors.items():
                    t0 = time.perf_counter()
                    reports[name] = detector.detect(frame)
                    fastest[name][i] = min(fastest[name][i], time.perf_counter() - t0)
                old, new = (reports[k].to_dict() for k in ("old", "new"))
                old.pop("timing_ms", None)
                new.pop("timing_ms", None)
                same &= old == new
    print(f"{len(frames)} frames from {args.data or 'bench frames'}, each one's fastest of "
          f"{args.repeats}, the two codes alternately")
    for name in detectors:
        print(f"{name} ({args.rev if name == 'old' else 'working tree'}): median "
              f"{1e3 * np.median(fastest[name]):.2f} ms")
    print(f"median per-frame difference new - old: "
          f"{1e3 * np.median(fastest['new'] - fastest['old']):+.2f} ms")
    print("reports: " + ("all the same" if same else "some differ"))


if __name__ == "__main__":
    main()
