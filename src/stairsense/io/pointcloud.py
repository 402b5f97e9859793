"""Point cloud files: PCD (via ``pypcd4``) and PLY (via ``plyfile``), organized or not.

Points are metres in the frame the file gives (SPEC: the camera frame unless the user says
otherwise). An organized cloud is an image grid: point ``k`` belongs to pixel
``(u, v) = (k % W, k // W)`` and pixels without a measurement hold NaN points.
"""

from __future__ import annotations

import io
import re
import struct
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import plyfile
import pypcd4

from stairsense.errors import InputError
from stairsense.io._files import read_bytes, write_bytes
from stairsense.types import CameraIntrinsics

PCD_ENCODINGS = ("ascii", "binary", "binary_compressed")
PLY_ENCODINGS = ("ascii", "binary")
_PCD_COLOR_FIELDS = ("rgb", "rgba")
_PLY_COLOR_PREFIXES = ("", "diffuse_")
_MIN_FIT_POINTS = 3


@dataclass
class PointCloud:
    """A point cloud in memory.

    - ``points_m``: (N, 3) float32 points, metres; NaN rows for missing pixels of an
      organized cloud.
    - ``colors``: optional (N, 3) uint8 RGB, one per point.
    - ``organized_shape``: (H, W) image grid with H * W == N (row-major), or None.
    """

    points_m: np.ndarray
    colors: np.ndarray | None = None
    organized_shape: tuple[int, int] | None = None

    def __post_init__(self):
        self.points_m = np.asarray(self.points_m, dtype=np.float32)
        if self.points_m.ndim != 2 or self.points_m.shape[1] != 3:
            raise InputError(f"points must be an (N, 3) array, got shape {self.points_m.shape}")
        n = len(self.points_m)
        if self.colors is not None:
            self.colors = np.asarray(self.colors)
            if self.colors.dtype != np.uint8 or self.colors.shape != (n, 3):
                raise InputError(f"colours must be an ({n}, 3) uint8 array, got "
                                 f"{self.colors.dtype} {self.colors.shape}")
        if self.organized_shape is not None:
            h, w = (int(s) for s in self.organized_shape)
            if h * w != n:
                raise InputError(f"an organized {w}x{h} cloud needs {h * w} points, got {n}")
            self.organized_shape = (h, w)


def _pack_rgba(colors: np.ndarray) -> np.ndarray:
    """(N,) uint32 PCL ``rgba`` (0xAARRGGBB, opaque) from (N, 3) uint8 RGB."""
    c = colors.astype(np.uint32)
    return np.uint32(0xFF000000) | (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]


def _unpack_rgb(packed: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 RGB from (N,) uint32 PCL ``rgb``/``rgba`` bit patterns."""
    shifts = np.array([16, 8, 0], dtype=np.uint32)
    return ((packed[:, None] >> shifts) & np.uint32(0xFF)).astype(np.uint8)


def _ascii_float_colors(raw: bytes, metadata: pypcd4.MetaData, name: str) -> np.ndarray:
    """(N,) uint32 bit patterns of the float colour field ``name`` of an ASCII PCD.

    Old PCL prints the float itself (a denormal such as 7.28e-39); newer PCL prints the
    bit pattern as an integer, which float32 parsing would round, so re-read as float64.
    """
    column = sum(metadata.count[: metadata.fields.index(name)])
    body = raw[re.search(rb"^DATA[^\n]*\n", raw, re.MULTILINE).end():]
    values = np.loadtxt(io.BytesIO(body), dtype=np.float64, usecols=column, ndmin=1)
    if np.nanmax(values, initial=0.0) >= 1.0:
        return np.nan_to_num(values).astype(np.uint32)
    return values.astype(np.float32).view(np.uint32)


def _read_pcd(path) -> PointCloud:
    raw = read_bytes(path)
    try:
        pcd = pypcd4.PointCloud.from_fileobj(io.BytesIO(raw))
        data = np.atleast_1d(pcd.pc_data)
    except (ValueError, TypeError, RuntimeError, KeyError, IndexError, struct.error) as err:
        first_line = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"not a readable PCD file ({first_line})", path) from None
    meta = pcd.metadata
    if not {"x", "y", "z"} <= set(pcd.fields):
        raise InputError(f"PCD has fields {' '.join(pcd.fields)}; x y z are required", path)
    if len(data) != meta.points or meta.points != meta.width * meta.height:
        raise InputError(f"PCD holds {len(data)} points but its header says {meta.points} "
                         f"({meta.width}x{meta.height}); truncated?", path)
    points = np.stack([data[axis] for axis in "xyz"], axis=1)
    colors = None
    name = next((f for f in _PCD_COLOR_FIELDS if f in pcd.fields), None)
    if name is not None and data[name].dtype.itemsize == 4:
        packed = data[name]
        if packed.dtype.kind == "f" and meta.data == pypcd4.Encoding.ASCII:
            packed = _ascii_float_colors(raw, meta, name)
        colors = _unpack_rgb(packed.view(np.uint32))
    shape = (meta.height, meta.width) if meta.height > 1 else None
    return PointCloud(points, colors, shape)


def _write_pcd(path, cloud: PointCloud, encoding: str) -> None:
    arrays = [cloud.points_m[:, i] for i in range(3)]
    fields, types = ["x", "y", "z"], [np.float32] * 3
    if cloud.colors is not None:
        arrays.append(_pack_rgba(cloud.colors))
        fields.append("rgba")
        types.append(np.uint32)
    pcd = pypcd4.PointCloud.from_points(arrays, fields, types)
    height, width = cloud.organized_shape or (1, len(cloud.points_m))
    pcd.metadata = pcd.metadata.derive(width=width, height=height)
    buffer = io.BytesIO()
    pcd.save(buffer, encoding=pypcd4.Encoding(encoding))
    write_bytes(path, buffer.getvalue())


def _ply_grid(ply: plyfile.PlyData, n_vertices: int, path) -> tuple[np.ndarray, tuple] | None:
    """(H*W,) vertex index per pixel (-1: none) and (H, W) of a range-grid PLY, else None.

    Range-grid PLY (Stanford, PCL): ``obj_info num_cols W`` / ``num_rows H`` and an element
    ``range_grid`` of H*W lists, row-major, each holding the pixel's vertex index or nothing.
    """
    if "range_grid" not in ply:
        return None
    info = dict(line.split(None, 1) for line in ply.obj_info if len(line.split()) == 2)
    try:
        shape = (int(info["num_rows"]), int(info["num_cols"]))
    except (KeyError, ValueError):
        raise InputError("range_grid PLY lacks integer obj_info num_cols / num_rows", path) from None
    lists = ply["range_grid"].data["vertex_indices"]
    if len(lists) != shape[0] * shape[1]:
        raise InputError(f"range_grid has {len(lists)} entries, not {shape[1]}x{shape[0]}", path)
    index = np.array([cell[0] if len(cell) else -1 for cell in lists], dtype=np.int64)
    if index.max(initial=-1) >= n_vertices:
        raise InputError("range_grid points past the last vertex", path)
    return index, shape


def _read_ply(path) -> PointCloud:
    raw = read_bytes(path)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", "loadtxt: input contained no data")
            ply = plyfile.PlyData.read(io.BytesIO(raw))
    except (plyfile.PlyParseError, KeyError, ValueError, TypeError, struct.error) as err:
        raise InputError(f"not a readable PLY file ({err})", path) from None
    if "vertex" not in ply:
        raise InputError("PLY has no vertex element", path)
    vertex = ply["vertex"].data
    names = vertex.dtype.names
    if not {"x", "y", "z"} <= set(names):
        raise InputError(f"PLY vertices have properties {' '.join(names)}; x y z are required",
                         path)
    points = np.stack([vertex[axis] for axis in "xyz"], axis=1).astype(np.float32)
    colors = None
    for prefix in _PLY_COLOR_PREFIXES:
        channels = [f"{prefix}{c}" for c in ("red", "green", "blue")]
        if set(channels) <= set(names):
            colors = np.stack([np.clip(vertex[c], 0, 255) for c in channels], 1).astype(np.uint8)
            break
    grid = _ply_grid(ply, len(points), path)
    if grid is None:
        return PointCloud(points, colors)
    index, shape = grid
    valid = index >= 0
    grid_points = np.full((len(index), 3), np.nan, dtype=np.float32)
    grid_points[valid] = points[index[valid]]
    grid_colors = None
    if colors is not None:
        grid_colors = np.zeros((len(index), 3), dtype=np.uint8)
        grid_colors[valid] = colors[index[valid]]
    return PointCloud(grid_points, grid_colors, shape)


def _write_ply(path, cloud: PointCloud, encoding: str) -> None:
    keep = np.arange(len(cloud.points_m))
    elements, obj_info = [], []
    if cloud.organized_shape is not None:
        keep = np.flatnonzero(np.isfinite(cloud.points_m).all(axis=1))
        cell = np.full(len(cloud.points_m), -1, dtype=np.int64)
        cell[keep] = np.arange(len(keep))
        grid = np.empty(len(cell), dtype=[("vertex_indices", object)])
        grid["vertex_indices"] = [np.array([i] if i >= 0 else [], dtype=np.int32) for i in cell]
        elements.append(plyfile.PlyElement.describe(
            grid, "range_grid", len_types={"vertex_indices": "u1"},
            val_types={"vertex_indices": "i4"}))
        obj_info = [f"num_cols {cloud.organized_shape[1]}", f"num_rows {cloud.organized_shape[0]}"]
    props = [(axis, "<f4") for axis in "xyz"]
    if cloud.colors is not None:
        props += [(c, "u1") for c in ("red", "green", "blue")]
    vertex = np.empty(len(keep), dtype=props)
    for i, axis in enumerate("xyz"):
        vertex[axis] = cloud.points_m[keep, i]
    if cloud.colors is not None:
        for i, c in enumerate(("red", "green", "blue")):
            vertex[c] = cloud.colors[keep, i]
    elements.insert(0, plyfile.PlyElement.describe(vertex, "vertex"))
    buffer = io.BytesIO()
    plyfile.PlyData(elements, text=encoding == "ascii", byte_order="<",
                    obj_info=obj_info).write(buffer)
    write_bytes(path, buffer.getvalue())


def read_point_cloud(path) -> PointCloud:
    """Read a ``.pcd`` (ascii, binary, binary_compressed; fields x y z [rgb|rgba]) or ``.ply``
    (ascii or binary; x y z [red green blue]; organized when it carries a range grid)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".pcd":
        return _read_pcd(path)
    if suffix == ".ply":
        return _read_ply(path)
    raise InputError(f"unsupported point cloud format '{suffix}' (expected .pcd or .ply)", path)


def write_point_cloud(path, cloud: PointCloud, encoding: str = "binary") -> None:
    """Write ``cloud`` as PCD (``encoding`` in :data:`PCD_ENCODINGS`) or PLY (ascii or
    little-endian binary), chosen by suffix. Organized clouds keep their grid: a PCD stores
    every point, NaN ones included; a PLY stores the finite points plus a range grid.
    PCD colours are written as PCL's opaque ``rgba`` (uint32). A binary_compressed PCD
    whose data LZF cannot shrink is written as binary (pypcd4's fallback)."""
    suffix = Path(path).suffix.lower()
    writers = {".pcd": (_write_pcd, PCD_ENCODINGS), ".ply": (_write_ply, PLY_ENCODINGS)}
    if suffix not in writers:
        raise InputError(f"unsupported point cloud format '{suffix}' (expected .pcd or .ply)",
                         path)
    writer, encodings = writers[suffix]
    if encoding not in encodings:
        raise InputError(f"{suffix} encoding must be one of {', '.join(encodings)}, "
                         f"got {encoding!r}", path)
    writer(path, cloud, encoding)


def intrinsics_from_organized(points_m: np.ndarray) -> tuple[CameraIntrinsics | None, float]:
    """Least-squares pinhole fit of an organized camera-frame cloud.

    ``points_m``: (H, W, 3) points, NaN where missing. Fits ``u = fx * x / z + cx`` and
    ``v = fy * y / z + cy`` over the finite points with z > 0 (pixel centres at integer
    coordinates). Returns the intrinsics (depth_scale 0.001; None where the fit is no valid
    camera or fewer than 3 points are usable) and the RMS reprojection error in pixels
    (inf without a fit). A cloud that is not in the camera frame gives a large RMS.
    """
    points = np.asarray(points_m, dtype=np.float64)
    height, width = points.shape[:2]
    v, u = np.mgrid[0:height, 0:width]
    valid = np.isfinite(points).all(axis=2) & (points[..., 2] > 0)
    if valid.sum() < _MIN_FIT_POINTS:
        return None, float("inf")
    p = points[valid]
    params, residuals = [], []
    for ratio, pixel in ((p[:, 0] / p[:, 2], u[valid]), (p[:, 1] / p[:, 2], v[valid])):
        design = np.stack([ratio, np.ones_like(ratio)], axis=1)
        (focal, centre), *_ = np.linalg.lstsq(design, pixel, rcond=None)
        params.append((focal, centre))
        residuals.append(pixel - design @ (focal, centre))
    rms = float(np.sqrt(np.mean(residuals[0] ** 2 + residuals[1] ** 2)))
    (fx, cx), (fy, cy) = params
    try:
        return CameraIntrinsics(width, height, float(fx), float(fy), float(cx), float(cy)), rms
    except InputError:
        return None, rms
