"""Whole-file reads and writes (bytes, text, images) that fail with :class:`InputError`."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import numpy as np

from stairsense.errors import InputError
from stairsense.io._native import native_stderr_captured


def read_bytes(path) -> bytes:
    """The bytes of ``path``; InputError when it is missing, unreadable or empty."""
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read file ({err.strerror or err})", path) from None
    if not data:
        raise InputError("file is empty", path)
    return data


def read_text(path) -> str:
    """The UTF-8 text of ``path``; InputError as :func:`read_bytes`, or when not UTF-8."""
    try:
        return read_bytes(path).decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"not a UTF-8 text file (byte {err.start})", path) from None


def read_json(path) -> object:
    """The parsed JSON of ``path``; InputError as :func:`read_text`, or when not valid JSON."""
    try:
        return json.loads(read_text(path))
    except json.JSONDecodeError as err:
        raise InputError(f"invalid JSON at line {err.lineno} column {err.colno}: {err.msg}",
                         path) from None


def write_json(path, data) -> None:
    """Write ``data`` as indented JSON (strict: no NaN or infinity) to ``path``."""
    text = json.dumps(data, indent=1, allow_nan=False) + "\n"
    write_bytes(path, text.encode("utf-8"))


def write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path``, replacing it; InputError when that fails."""
    try:
        Path(path).write_bytes(data)
    except OSError as err:
        raise InputError(f"cannot write file ({err.strerror or err})", path) from None


def read_image(path, flags: int) -> np.ndarray:
    """Decode the PNG/JPEG ``path`` with ``cv2.imdecode`` ``flags`` (channels in BGR order).

    A corrupt file gives one InputError; the codec's own messages on stderr are dropped then
    (and passed through when the image decodes after all, e.g. libpng warnings).
    """
    data = np.frombuffer(read_bytes(path), dtype=np.uint8)
    with native_stderr_captured() as native:
        image = cv2.imdecode(data, flags)
    if image is None:
        raise InputError("not a readable image (corrupt or truncated?)", path)
    sys.stderr.write("".join(native))
    return image


def write_image(path, image: np.ndarray, params: tuple[int, ...] = ()) -> None:
    """Encode ``image`` (BGR channel order) in the format its suffix names and write it."""
    suffix = Path(path).suffix.lower()
    ok, encoded = cv2.imencode(suffix, image, list(params))
    if not ok:
        raise InputError(f"cannot encode a {image.dtype} {image.shape} image as '{suffix}'", path)
    write_bytes(path, encoded.tobytes())


def check_size(shape: tuple[int, ...], expected: tuple[int, int], what: str, reference: str,
               path) -> None:
    """InputError unless the leading (H, W) of ``shape`` (of ``what``) is ``expected`` (of
    ``reference``)."""
    if tuple(shape[:2]) != tuple(expected):
        raise InputError(f"{what} is {shape[1]}x{shape[0]} but {reference} is "
                         f"{expected[1]}x{expected[0]}", path)
