"""Colour images registered to depth (SPEC): 8-bit PNG or JPEG, RGB in memory."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from stairsense.errors import InputError
from stairsense.io._files import check_size, read_image, write_image

COLOR_SUFFIXES = (".png", ".jpg", ".jpeg")
JPEG_QUALITY = 95


def read_color(path, shape: tuple[int, int] | None = None) -> np.ndarray:
    """(H, W, 3) uint8 RGB image from a PNG/JPEG (grey, RGBA and 16-bit inputs converted).

    ``shape``: the (H, W) the image must have (the depth image's), or None for any size.
    The EXIF orientation of a JPEG is ignored, so pixels stay registered to depth.
    """
    bgr = read_image(path, cv2.IMREAD_COLOR | cv2.IMREAD_IGNORE_ORIENTATION)
    if shape is not None:
        check_size(bgr.shape, shape, "colour image", "depth", path)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def write_color(path, rgb: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 RGB image as PNG or JPEG (quality 95), chosen by suffix."""
    suffix = Path(path).suffix.lower()
    if suffix not in COLOR_SUFFIXES:
        raise InputError(f"colour images are written as {', '.join(COLOR_SUFFIXES)}, "
                         f"not '{suffix}'", path)
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise InputError(f"colour must be an HxWx3 uint8 image, got {rgb.dtype} {rgb.shape}", path)
    params = () if suffix == ".png" else (cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY)
    write_image(path, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), params)
