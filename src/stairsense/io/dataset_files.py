"""The files of a data set folder, as ``stairsense sim`` writes it and ``eval`` and ``info``
read it: per frame ``<stem>.depth.png`` (or ``.depth.npy``) and ``<stem>.camera.json``, or
a LiDAR scan's ``<stem>.pcd``, and ``<stem>.truth.json`` (a SPEC report of the true
values), and one ``dataset.json`` manifest for the folder."""

from __future__ import annotations

from stairsense.io._files import read_json
from stairsense.types import StairReport

MANIFEST = "dataset.json"
DEPTH_SUFFIX = ".depth.png"
DEPTH_SUFFIXES = (DEPTH_SUFFIX, ".depth.npy")
SCAN_SUFFIX = ".pcd"
TRUTH_SUFFIX = ".truth.json"


def read_truth(path) -> StairReport:
    """The true report of a ``<stem>.truth.json`` file; InputError naming it when bad."""
    return StairReport.from_dict(read_json(path), path)
