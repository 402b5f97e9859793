"""Depth images on disk (SPEC): 16-bit PNG of raw units, or ``.npy`` float32 metres."""

from __future__ import annotations

import io
import tokenize
from pathlib import Path

import cv2
import numpy as np

from stairsense.errors import InputError
from stairsense.io._files import check_size, read_bytes, read_image, write_bytes, write_image
from stairsense.types import CameraIntrinsics

DEFAULT_DEPTH_SCALE = 0.001


def depth_from_raw(raw: np.ndarray, depth_scale: float) -> np.ndarray:
    """(H, W) float32 metres from (H, W) uint16 raw units; raw 0 (no measurement) -> NaN."""
    depth = raw.astype(np.float32) * np.float32(depth_scale)
    depth[raw == 0] = np.nan
    return depth


def clean_depth(depth_m: np.ndarray) -> np.ndarray:
    """(H, W) float32 copy of ``depth_m`` metres with NaN wherever it is not finite and > 0."""
    depth = np.array(depth_m, dtype=np.float32)
    depth[~(np.isfinite(depth) & (depth > 0))] = np.nan
    return depth


def raw_from_depth(depth_m: np.ndarray, depth_scale: float) -> np.ndarray:
    """(H, W) uint16 raw units nearest to ``depth_m`` metres; NaN or <= 0 -> 0, clipped to 65535."""
    depth = np.nan_to_num(clean_depth(depth_m).astype(np.float64), nan=0.0)
    return np.clip(np.rint(depth / depth_scale), 0, np.iinfo(np.uint16).max).astype(np.uint16)


def _describe(image: np.ndarray) -> str:
    channels = 1 if image.ndim == 2 else image.shape[2]
    return f"{8 * image.dtype.itemsize}-bit {channels}-channel"


def _read_png(path, depth_scale: float) -> np.ndarray:
    raw = read_image(path, cv2.IMREAD_UNCHANGED)
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise InputError(f"depth PNG is {_describe(raw)}; a 16-bit single-channel PNG is "
                         "expected", path)
    return depth_from_raw(raw, depth_scale)


def _read_npy(path) -> np.ndarray:
    try:
        array = np.load(io.BytesIO(read_bytes(path)), allow_pickle=False)
    except (ValueError, EOFError, OSError, SyntaxError, tokenize.TokenError) as err:  # bad header
        raise InputError(f"not a readable .npy array ({err})", path) from None
    if not np.issubdtype(array.dtype, np.floating):
        raise InputError(f"depth .npy holds {array.dtype}; float32 metres are expected", path)
    if array.ndim != 2 or array.size == 0:
        raise InputError(f"depth .npy must be a non-empty 2-D array, got shape {array.shape}",
                         path)
    return clean_depth(array)


def read_depth(path, intrinsics: CameraIntrinsics | None = None) -> np.ndarray:
    """(H, W) float32 z-depth in metres from a depth PNG or ``.npy``; NaN = no measurement.

    A PNG holds uint16 raw units times ``intrinsics.depth_scale`` (0.001 without intrinsics);
    a ``.npy`` holds float metres, where 0, negative and non-finite values mean no measurement.
    With ``intrinsics`` the image size must match the camera's.
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".png":
        scale = DEFAULT_DEPTH_SCALE if intrinsics is None else intrinsics.depth_scale
        depth = _read_png(path, scale)
    elif suffix == ".npy":
        depth = _read_npy(path)
    else:
        raise InputError(f"unsupported depth format '{suffix}' (expected .png or .npy)", path)
    if intrinsics is not None:
        check_size(depth.shape, intrinsics.shape, "depth image", "the camera", path)
    return depth


def write_depth_png(path, depth_m: np.ndarray, depth_scale: float = DEFAULT_DEPTH_SCALE) -> None:
    """Write (H, W) metres as a 16-bit PNG of raw units (metres / ``depth_scale``, rounded)."""
    if Path(path).suffix.lower() != ".png":
        raise InputError("a depth PNG must be named *.png", path)
    write_image(path, raw_from_depth(depth_m, depth_scale))


def write_depth_npy(path, depth_m: np.ndarray) -> None:
    """Write (H, W) metres as a float32 ``.npy``, NaN where there is no measurement."""
    buffer = io.BytesIO()
    np.save(buffer, clean_depth(depth_m), allow_pickle=False)
    write_bytes(path, buffer.getvalue())
