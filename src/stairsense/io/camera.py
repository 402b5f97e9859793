"""Camera intrinsics JSON files (SPEC ``camera.schema.json``)."""

from __future__ import annotations

import json

from stairsense.errors import InputError
from stairsense.io._files import read_text, write_bytes
from stairsense.types import CameraIntrinsics


def read_camera(path) -> CameraIntrinsics:
    """Parse a SPEC camera JSON file (pixels, metres per raw depth unit, gravity down)."""
    try:
        data = json.loads(read_text(path))
    except json.JSONDecodeError as err:
        raise InputError(f"invalid JSON at line {err.lineno} column {err.colno}: {err.msg}",
                         path) from None
    return CameraIntrinsics.from_dict(data, path)


def write_camera(path, intrinsics: CameraIntrinsics) -> None:
    """Write ``intrinsics`` as a SPEC camera JSON file."""
    write_bytes(path, (json.dumps(intrinsics.to_dict(), indent=2) + "\n").encode("utf-8"))
