"""PCL ImageGrabber recordings: ``*_depth.pclzf`` / ``*_rgb.pclzf`` images and their ``.xml``.

A PCLZF file (PCL ``io/src/lzf_image_io.cpp``) is a 37-byte little-endian header: the magic
``PCLZF``, uint32 width and height, a 16-character space-padded image type, uint32
compressed and uncompressed sizes; then the LZF-compressed pixels. ``depth16`` holds uint16
raw depth (times the XML's ``z_multiplication_factor`` gives metres, 0 = no measurement);
``rgb24`` holds the colour planes one after the other (all R, then all G, then all B).
"""

from __future__ import annotations

import re
import struct
from xml.etree import ElementTree

import lzf
import numpy as np

from stairsense.errors import InputError
from stairsense.io._files import check_size, read_bytes, read_text
from stairsense.io.depth import depth_from_raw
from stairsense.types import CameraIntrinsics

_HEADER = struct.Struct("<5sII16sII")
_MAGIC = b"PCLZF"
_BYTES_PER_PIXEL = {"depth16": 2, "rgb24": 3}
_XML_DEPTH_FIELDS = {"fx": "focal_length_x", "fy": "focal_length_y", "cx": "principal_point_x",
                     "cy": "principal_point_y", "depth_scale": "z_multiplication_factor"}


def _decode(path, kind: str) -> tuple[bytes, int, int]:
    """Uncompressed pixel bytes, width and height of the PCLZF image ``path`` of type ``kind``."""
    raw = read_bytes(path)
    if len(raw) < _HEADER.size or not raw.startswith(_MAGIC):
        raise InputError("not a PCLZF image (no 'PCLZF' header)", path)
    _, width, height, image_type, compressed, uncompressed = _HEADER.unpack_from(raw)
    image_type = image_type.decode("ascii", "replace").strip()
    if image_type != kind:
        raise InputError(f"PCLZF image holds '{image_type}', expected '{kind}'", path)
    if _HEADER.size + compressed != len(raw):
        raise InputError(f"PCLZF header announces {compressed} compressed bytes but "
                         f"{len(raw) - _HEADER.size} follow; truncated?", path)
    if width * height == 0 or uncompressed != width * height * _BYTES_PER_PIXEL[kind]:
        raise InputError(f"PCLZF sizes disagree: {width}x{height} {kind} in {uncompressed} "
                         "bytes", path)
    try:
        pixels = lzf.decompress(raw[_HEADER.size:], uncompressed)
    except ValueError:
        pixels = None
    if pixels is None or len(pixels) != uncompressed:
        raise InputError("corrupt LZF data", path)
    return pixels, width, height


def _read_xml_depth(xml_path) -> dict[str, float]:
    """The ``<depth>`` parameters of an ImageGrabber XML, keyed like the SPEC camera JSON."""
    text = re.sub(r"^\s*<\?xml[^>]*\?>", "", read_text(xml_path))
    try:  # Boost property trees write several top-level elements; give them one root.
        root = ElementTree.fromstring(f"<root>{text}</root>")
    except ElementTree.ParseError as err:
        raise InputError(f"invalid XML ({err})", xml_path) from None
    values = {}
    for key, tag in _XML_DEPTH_FIELDS.items():
        node = root.find(f"depth/{tag}")
        if node is None:
            raise InputError(f"camera XML lacks depth/{tag}", xml_path)
        try:
            values[key] = float(node.text)
        except (TypeError, ValueError):
            raise InputError(f"camera XML depth/{tag} is not a number: {node.text!r}",
                             xml_path) from None
    return values


def read_pclzf_depth(path, xml_path) -> tuple[np.ndarray, CameraIntrinsics]:
    """(H, W) float32 metres (NaN = no measurement) of a ``depth16`` PCLZF image, and the
    intrinsics from the ImageGrabber XML ``xml_path`` (whose size is the image's)."""
    pixels, width, height = _decode(path, "depth16")
    camera = {"width": width, "height": height, **_read_xml_depth(xml_path)}
    intrinsics = CameraIntrinsics.from_dict(camera, xml_path)
    raw = np.frombuffer(pixels, dtype="<u2").reshape(height, width)
    return depth_from_raw(raw, intrinsics.depth_scale), intrinsics


def read_pclzf_color(path, shape: tuple[int, int] | None = None) -> np.ndarray:
    """(H, W, 3) uint8 RGB of an ``rgb24`` PCLZF image; ``shape`` (H, W) it must have, or None."""
    pixels, width, height = _decode(path, "rgb24")
    if shape is not None:
        check_size((height, width), shape, "colour image", "depth", path)
    planes = np.frombuffer(pixels, dtype=np.uint8).reshape(3, height, width)
    return np.ascontiguousarray(planes.transpose(1, 2, 0))
