"""Evaluation data sets: depth frames with their true reports, read from one folder.

A folder qualifies when it holds ``<stem>.truth.json`` files (SPEC reports of the true
values; ``stairsense sim`` writes such folders), each with its depth image
``<stem>.depth.png`` or ``<stem>.depth.npy`` beside it, and the camera JSON that
:func:`stairsense.io.load_frame` finds beside that (``<stem>.camera.json``), or with its
camera-frame point cloud ``<stem>.pcd`` (a LiDAR scan). Frames are taken in the sorted
order of their truth file names.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from stairsense.errors import InputError
from stairsense.io import load_frame
from stairsense.io.dataset_files import (
    DEPTH_SUFFIXES,
    MANIFEST,
    SCAN_SUFFIX,
    TRUTH_SUFFIX,
    read_truth,
)
from stairsense.types import Frame, StairReport


@dataclass(frozen=True)
class Sample:
    """One evaluation frame: the depth file to detect on and the truth file to score with."""

    depth_path: Path
    truth_path: Path


def _depth_beside(truth_path: Path) -> Path:
    stem = truth_path.name.removesuffix(TRUTH_SUFFIX)
    candidates = [truth_path.with_name(stem + suffix)
                  for suffix in (*DEPTH_SUFFIXES, SCAN_SUFFIX)]
    found = next((c for c in candidates if c.is_file()), None)
    if found is None:
        raise InputError(f"no depth image or scan beside it (expected {stem}"
                         f"{DEPTH_SUFFIXES[0]}, {stem}{DEPTH_SUFFIXES[1]} or "
                         f"{stem}{SCAN_SUFFIX})", truth_path)
    return found


def find_samples(folder, limit: int | None = None) -> list[Sample]:
    """The frames of the data set ``folder`` (or of the folder of its ``dataset.json``), in
    sorted order, the first ``limit`` of them when given; InputError when the folder is
    missing, holds no truth files, or a truth file lacks its depth image."""
    folder = Path(folder)
    if folder.name == MANIFEST and folder.is_file():
        folder = folder.parent
    if not folder.is_dir():
        raise InputError("no such folder", folder)
    truth_paths = sorted(folder.glob("*" + TRUTH_SUFFIX))
    if not truth_paths:
        raise InputError(f"folder holds no *{TRUTH_SUFFIX} files; not an evaluation data set",
                         folder)
    return [Sample(_depth_beside(p), p) for p in truth_paths[:limit]]


def load_sample(sample: Sample, index: int) -> tuple[Frame, StairReport]:
    """The frame (numbered ``index``) and the true report of one sample."""
    return load_frame(sample.depth_path, index=index), read_truth(sample.truth_path)
