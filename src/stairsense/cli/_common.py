"""What the commands that run detectors (detect, eval, bench) share."""

from __future__ import annotations

import argparse
import inspect
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from stairsense.methods.base import Detector

DEFAULT_METHOD = "geometric"


def add_cloud_frame_argument(parser: argparse.ArgumentParser) -> None:
    from stairsense.io.frames import CLOUD_FRAMES

    parser.add_argument("--cloud-frame", choices=CLOUD_FRAMES, default=CLOUD_FRAMES[0],
                        help="frame of point cloud files' points (and of a camera JSON's "
                             "gravity beside them): camera (x right, y down, z forward, as "
                             "SPEC) or lidar (x forward, y left, z up, as a LiDAR's driver "
                             "publishes them) (default camera)")


def add_model_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", type=Path, metavar="FILE",
                        help="model file for the learned method(s) (from 'stairsense train'; "
                             "default: the model the package ships)")


def build_detectors(names: Sequence[str], model: Path | None = None) -> dict[str, Detector]:
    """The detector of each method name with its default parameters, ``model`` given to
    the one method that takes a model file; ValueError (exit 2) naming the known methods
    for an unknown name, or when ``model`` is given and not exactly one of the methods
    takes one (one file cannot be the model of two methods)."""
    # Imported here: the methods load their models, which other commands never need.
    from stairsense.methods import METHODS, get_detector

    def takes_model(name: str) -> bool:
        return name in METHODS and "model_path" in inspect.signature(METHODS[name]).parameters

    learned = [name for name in names if takes_model(name)]
    if model is not None and not learned:
        raise ValueError(f"--model {model}: method(s) {', '.join(names)} take no model file")
    if model is not None and len(learned) > 1:
        raise ValueError(f"--model {model}: methods {', '.join(learned)} each take a model "
                         "file; evaluate them one at a time, or with their shipped models")
    return {name: get_detector(name, **({"model_path": model} if model is not None
                                        and name in learned else {}))
            for name in names}
