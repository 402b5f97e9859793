"""Writing simulated frames to disk in the SPEC formats, with their truth."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
from tqdm import tqdm

from stairsense.io import write_camera, write_color, write_depth_png
from stairsense.io.dataset_files import DEPTH_SUFFIX, MANIFEST, TRUTH_SUFFIX
from stairsense.sim.generate import PRESETS, SimFrame, iter_frames


def write_sim_frame(out_dir: Path, stem: str, sim: SimFrame) -> None:
    """``<stem>.depth.png``, ``.color.png``, ``.camera.json``, ``.truth.json``, ``.labels.png``."""
    frame = sim.frame
    write_depth_png(out_dir / f"{stem}{DEPTH_SUFFIX}", frame.depth_m, frame.intrinsics.depth_scale)
    write_color(out_dir / f"{stem}.color.png", frame.color)
    write_camera(out_dir / f"{stem}.camera.json", frame.intrinsics)
    # OpenCV's default PNG settings: faster and smaller than compression level 1 here.
    cv2.imwrite(str(out_dir / f"{stem}.labels.png"), sim.labels)
    truth = sim.truth.to_dict()
    truth["source"] = f"{stem}{DEPTH_SUFFIX}"
    (out_dir / f"{stem}{TRUTH_SUFFIX}").write_text(json.dumps(truth, indent=1) + "\n")


def write_dataset(out_dir, n: int, seed: int, preset: str = "mixed", camera: str | None = None,
                  sensor: str = "d435", progress: bool | None = None) -> dict:
    """Render ``n`` frames of ``preset`` into ``out_dir``; returns the manifest it writes.

    ``progress=None`` shows a progress bar on an interactive stderr only.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    counts: dict[str, int] = {}
    families: dict[str, int] = {}
    stems = []
    bar = tqdm(total=n, desc=f"sim {preset}", unit="frame", file=sys.stderr,
               disable=(not sys.stderr.isatty()) if progress is None else not progress)
    for sim in iter_frames(seed, n, preset, camera=camera, sensor=sensor):
        stem = sim.frame.source
        write_sim_frame(out, stem, sim)
        stems.append(stem)
        counts[sim.truth.label] = counts.get(sim.truth.label, 0) + 1
        family = sim.truth.extra["truth"]["family"]
        families[family] = families.get(family, 0) + 1
        bar.update(1)
    bar.close()
    manifest = {"generator": "stairsense.sim", "preset": preset,
                "description": PRESETS[preset].description, "seed": seed, "frames": n,
                "camera": camera, "sensor": sensor, "labels": counts, "families": families,
                "stems": stems}
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest
