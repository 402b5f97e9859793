"""What the commands that run detectors (detect, eval, bench) share."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from stairsense.methods.base import Detector

DEFAULT_METHOD = "geometric"


def build_detector(name: str) -> Detector:
    """The detector of method ``name`` with its default parameters; ValueError (exit 2)
    naming the known methods when there is none of that name."""
    # Imported here: the methods load their models, which other commands never need.
    from stairsense.methods import get_detector

    return get_detector(name)
