"""Camera intrinsics JSON files (SPEC ``camera.schema.json``)."""

from __future__ import annotations

import json

from stairsense.io._files import read_json, write_bytes
from stairsense.types import CameraIntrinsics


def read_camera(path) -> CameraIntrinsics:
    """Parse a SPEC camera JSON file (pixels, metres per raw depth unit, gravity down)."""
    return CameraIntrinsics.from_dict(read_json(path), path)


def write_camera(path, intrinsics: CameraIntrinsics) -> None:
    """Write ``intrinsics`` as a SPEC camera JSON file."""
    write_bytes(path, (json.dumps(intrinsics.to_dict(), indent=2) + "\n").encode("utf-8"))
