"""Simulator speed: median ms per frame and per stage, single thread.

    OMP_NUM_THREADS=1 taskset -c 1 python benchmarks/sim_speed.py [--n 80] [--camera d435-640x480]

Stages: scene (procedural meshes, materials), render (ray cast, shading), sensor (D435
model), truth (labels, edges, boxes), write (five files per frame, OpenCV's default PNG settings).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from stairsense.sim import generate
from stairsense.sim.dataset import write_sim_frame
from stairsense.sim.render import Lighting, Renderer
from stairsense.sim.truth import frame_truth


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--camera", default="d435-640x480", choices=generate.CAMERA_PRESETS)
    parser.add_argument("--preset", default="mixed", choices=generate.PRESETS)
    args = parser.parse_args()
    preset = generate.PRESETS[args.preset]
    stages = {k: [] for k in ("scene", "render", "sensor", "truth", "total", "write")}
    generate.render_frame(args.seed, 10_000, args.preset, camera=args.camera)  # warm-up
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.n):
            t0 = time.perf_counter()
            rng = np.random.default_rng([args.seed, i])
            scene = generate.sample_scene(rng, generate._choice(rng, preset.families), preset)
            pose = generate.sample_pose(rng, scene)
            intrinsics = generate.unit_intrinsics(rng, args.camera)
            sensor = generate.make_sensor("d435", serial=i)
            renderer = Renderer(scene)
            t1 = time.perf_counter()
            result = renderer.render(pose, intrinsics, Lighting.sample(rng), rng)
            t2 = time.perf_counter()
            sensor.apply(result.depth_ideal_m, intrinsics, result.surface, rng)
            t3 = time.perf_counter()
            frame_truth(scene, renderer, pose, intrinsics, result)
            t4 = time.perf_counter()
            sim = generate.render_frame(args.seed, i, args.preset, camera=args.camera)
            t5 = time.perf_counter()
            write_sim_frame(Path(tmp), f"f{i:04d}", sim)
            t6 = time.perf_counter()
            for key, value in zip(stages, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4,
                                           t6 - t5)):
                stages[key].append(value * 1e3)
    h, w = generate.CAMERA_PRESETS[args.camera].shape
    print(f"simulator, {args.n} frames of preset {args.preset!r}, {w}x{h}, one thread")
    print(f"{'stage':<8} {'median ms':>10} {'p90 ms':>8}")
    for key, values in stages.items():
        print(f"{key:<8} {np.median(values):10.1f} {np.percentile(values, 90):8.1f}")
    total = np.median(stages["total"])
    print(f"frames/s (render_frame, files excluded): {1e3 / total:.1f}")
    print(f"frames/s (with writing): {1e3 / (total + np.median(stages['write'])):.1f}")


if __name__ == "__main__":
    main()
