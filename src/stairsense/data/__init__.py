"""Data the package ships: real sample frames for ``stairsense demo`` (``samples/``, with
their sources and licences in ``samples/ATTRIBUTION.md``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

SAMPLE_FRAMES = ("zhao_0000.depth.png", "zhao_0001.depth.png", "pcl_office_depth.pclzf")


def sample_paths() -> list[Path]:
    """The shipped real sample frames, in :data:`SAMPLE_FRAMES` order."""
    folder = Path(str(resources.files("stairsense.data") / "samples"))
    return [folder / name for name in SAMPLE_FRAMES]
