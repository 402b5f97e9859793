"""Writing simulated frames to disk in the SPEC formats, with their truth."""

from __future__ import annotations

import json
import multiprocessing
import sys
from pathlib import Path

import cv2
from tqdm import tqdm

from stairsense.io import PointCloud, write_camera, write_color, write_depth_png, write_point_cloud
from stairsense.io.dataset_files import DEPTH_SUFFIX, MANIFEST, SCAN_SUFFIX, TRUTH_SUFFIX
from stairsense.sim.generate import PRESETS, SimFrame, check_preset, iter_frames, render_frame


def write_sim_frame(out_dir: Path, stem: str, sim: SimFrame) -> None:
    """``<stem>.depth.png``, ``.color.png``, ``.camera.json``, ``.truth.json``, ``.labels.png``;
    for a LiDAR scan ``<stem>.pcd`` (its returns, camera frame, binary) and ``.truth.json``."""
    frame = sim.frame
    if frame.is_organized:
        data = f"{stem}{DEPTH_SUFFIX}"
        write_depth_png(out_dir / data, frame.depth_m, frame.intrinsics.depth_scale)
        write_color(out_dir / f"{stem}.color.png", frame.color)
        write_camera(out_dir / f"{stem}.camera.json", frame.intrinsics)
        # OpenCV's default PNG settings: faster and smaller than compression level 1 here.
        cv2.imwrite(str(out_dir / f"{stem}.labels.png"), sim.labels)
    else:
        data = f"{stem}{SCAN_SUFFIX}"
        write_point_cloud(out_dir / data, PointCloud(frame.points_m))
    truth = sim.truth.to_dict()
    truth["source"] = data
    (out_dir / f"{stem}{TRUTH_SUFFIX}").write_text(json.dumps(truth, indent=1) + "\n")


def _written(out_dir: Path, sim: SimFrame) -> tuple[str, str, str]:
    """Write one frame's files; returns its stem, label and scene family."""
    write_sim_frame(out_dir, sim.frame.source, sim)
    return sim.frame.source, sim.truth.label, sim.truth.extra["truth"]["family"]


def _render_and_write(task: tuple) -> tuple[str, str, str]:
    """A worker's job: frame ``index`` of a single-frame preset, ``task`` = (out_dir,
    seed, index, preset, camera, sensor)."""
    out_dir, seed, index, preset, camera, sensor = task
    return _written(Path(out_dir), render_frame(seed, index, preset, camera=camera,
                                                sensor=sensor))


def _written_frames(out: Path, n: int, seed: int, preset: str, camera, sensor, jobs: int):
    """Render and write the ``n`` frames, yielding (stem, label, family) in frame order.
    Independent frames spread over ``jobs`` processes (a frame depends on its seed and
    index alone, so the files do not depend on ``jobs``); a walk is one sequence and is
    rendered in this process."""
    check_preset(preset, camera, sensor)
    if jobs == 1 or PRESETS[preset].sequence:
        for sim in iter_frames(seed, n, preset, camera=camera, sensor=sensor):
            yield _written(out, sim)
        return
    tasks = [(str(out), seed, i, preset, camera, sensor) for i in range(n)]
    # Spawned, not forked: the parent's Open3D and numba thread pools do not survive a fork.
    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        yield from pool.imap(_render_and_write, tasks, chunksize=4)


def write_dataset(out_dir, n: int, seed: int, preset: str = "mixed", camera: str | None = None,
                  sensor: str = "d435", progress: bool | None = None, jobs: int = 1) -> dict:
    """Render ``n`` frames of ``preset`` into ``out_dir`` with ``jobs`` processes; returns
    the manifest it writes.

    ``progress=None`` shows a progress bar on an interactive stderr only.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    counts: dict[str, int] = {}
    families: dict[str, int] = {}
    stems = []
    bar = tqdm(total=n, desc=f"sim {preset}", unit="frame", file=sys.stderr,
               disable=(not sys.stderr.isatty()) if progress is None else not progress)
    for stem, label, family in _written_frames(out, n, seed, preset, camera, sensor, jobs):
        stems.append(stem)
        counts[label] = counts.get(label, 0) + 1
        families[family] = families.get(family, 0) + 1
        bar.update(1)
    bar.close()
    manifest = {"generator": "stairsense.sim", "preset": preset,
                "description": PRESETS[preset].description, "seed": seed, "frames": n,
                "camera": camera, "sensor": sensor, "labels": counts, "families": families,
                "stems": stems}
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest
