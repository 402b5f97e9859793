"""How far the geometric detector's gravity is from the truth, by where it came from.

    python benchmarks/gravity_error.py --data bench600 noisy300

For every frame of each simulator folder, the angle (deg) between the gravity the
geometric detector starts from (the IMU's where the camera file has one, else estimated
from the depth: :func:`stairsense.geometry.gravity.frame_up` over the detector's
row-averaged grid, before the levels' own tilt fit) and the true gravity of the camera
pose in the truth file. Prints the median, the 90th percentile and the largest angle per
folder and source. Frames without a plausible floor are counted apart.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict

import numpy as np

from stairsense.eval.dataset import find_samples, load_sample
from stairsense.geometry import rotation_from_pitch_roll
from stairsense.geometry.gravity import frame_up
from stairsense.geometry.organized import (
    frame_depth_image,
    grid_points,
    grid_steps,
    smooth_along_rows,
)
from stairsense.methods.geometric import GeometricDetector


def true_gravity(camera: dict) -> np.ndarray:
    """Unit gravity in the camera frame of the truth file's ``camera`` pose (pitch, roll)."""
    rotation = rotation_from_pitch_roll(camera["pitch_down_deg"], camera["roll_deg"])
    return rotation.T @ np.array([0.0, 0.0, -1.0])


def detector_gravity(frame, detector: GeometricDetector):
    """(unit gravity in the camera frame or None, "imu" or "estimated") as the detector
    starts from on ``frame``."""
    depth, intrinsics = frame_depth_image(frame)
    rs, cs = grid_steps(depth.shape, detector.grid_rows, detector.grid_cols)
    grid = smooth_along_rows(grid_points(depth, intrinsics, rs, cs), detector.smooth_px)
    up, source = frame_up(frame.gravity, grid, smooth_px=1)
    return (None if up is None else -up / np.linalg.norm(up)), source


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", nargs="+", required=True, help="simulator folders")
    parser.add_argument("--limit", type=int, default=None, help="frames per folder")
    args = parser.parse_args(argv)
    detector = GeometricDetector()
    print("| folder | gravity | frames | median deg | p90 deg | max deg |")
    print("|---|---|---:|---:|---:|---:|")
    for folder in args.data:
        errors: dict[str, list[float]] = defaultdict(list)
        missing = 0
        for i, sample in enumerate(find_samples(folder, args.limit)):
            frame, _ = load_sample(sample, i)
            camera = json.loads(sample.truth_path.read_text())["truth"]["camera"]
            gravity, source = detector_gravity(frame, detector)
            if gravity is None:
                missing += 1
                continue
            cosine = np.clip(gravity @ true_gravity(camera), -1.0, 1.0)
            errors[source].append(float(np.degrees(np.arccos(cosine))))
        for source, angles in sorted(errors.items()):
            a = np.array(angles)
            print(f"| {folder} | {source} | {len(a)} | {np.median(a):.2f} | "
                  f"{np.percentile(a, 90):.2f} | {a.max():.2f} |")
        if missing:
            print(f"| {folder} | no floor found | {missing} | | | |")


if __name__ == "__main__":
    main()
