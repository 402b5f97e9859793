"""Describe input files: depth images, camera JSON, point clouds, truth and data sets.

Each PATH may be a depth image (``.png`` / ``.npy``, with its ``<stem>.camera.json``
beside it), a camera JSON, a colour image (``<stem>.color.png`` / ``.jpg``), a label image
(``<stem>.labels.png``), a point cloud (``.pcd`` / ``.ply``), a PCL ImageGrabber frame
(``*_depth.pclzf`` with its ``.xml``), a truth report (``<stem>.truth.json``) or a
simulator data set folder (holding ``dataset.json``). A bad file prints one line on stderr
and makes the exit code 2; the other paths are still described.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from stairsense.errors import InputError
from stairsense.geometry.frames import camera_from_lidar
from stairsense.geometry.organized import ring_grid
from stairsense.io import (
    intrinsics_from_organized,
    load_frame,
    read_camera,
    read_color,
    read_pclzf_color,
    read_point_cloud,
)
from stairsense.io._files import read_image, read_json
from stairsense.io.dataset_files import (
    DEPTH_SUFFIX,
    MANIFEST,
    SCAN_SUFFIX,
    TRUTH_SUFFIX,
    read_truth,
)
from stairsense.io.frames import MAX_FIT_RMS_PX
from stairsense.types import CameraIntrinsics

NAME = "info"
HELP = "describe depth images, cameras, point clouds, truth files and data sets"
COLOR_NAME_SUFFIXES = (".color.png", ".color.jpg", ".color.jpeg")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="+", type=Path, metavar="PATH",
                        help="files or data set folders to describe")


def _m(value: float) -> str:
    return f"{value:.3f} m"


def _opt_m(value) -> str:
    return "-" if value is None else _m(value)


def _camera_lines(camera: CameraIntrinsics) -> list[str]:
    hfov = math.degrees(2 * math.atan(camera.width / (2 * camera.fx)))
    vfov = math.degrees(2 * math.atan(camera.height / (2 * camera.fy)))
    gravity = ("none" if camera.gravity is None
               else "[" + ", ".join(f"{g:.4f}" for g in camera.gravity) + "]")
    return [(f"camera: {camera.width}x{camera.height}, fx {camera.fx:.2f} fy {camera.fy:.2f} "
            f"cx {camera.cx:.2f} cy {camera.cy:.2f}, field of view {hfov:.1f} x {vfov:.1f} deg"),
            f"depth_scale: {camera.depth_scale:g} m per unit",
            f"gravity: {gravity}"]


def describe_camera(path: Path) -> list[str]:
    return ["camera JSON", *_camera_lines(read_camera(path))]


def describe_depth(path: Path) -> list[str]:
    frame = load_frame(path)
    depth = frame.depth_m
    valid = np.isfinite(depth)
    kind = "16-bit PNG" if path.suffix.lower() == ".png" else path.suffix.lstrip(".")
    lines = [f"depth image ({kind})",
             f"size: {depth.shape[1]}x{depth.shape[0]}",
             f"valid: {100.0 * valid.mean():.1f} % of pixels ({int(valid.sum())})"]
    if valid.any():
        z = depth[valid]
        lines.append(f"z: {_m(float(z.min()))} .. {_m(float(z.max()))} "
                     f"(median {_m(float(np.median(z)))})")
    else:
        lines.append("z: no valid pixels")
    lines += _camera_lines(frame.intrinsics)
    lines.append(f"colour: {'yes' if frame.color is not None else 'none'}")
    return lines


def describe_color(path: Path) -> list[str]:
    if path.suffix.lower() == ".pclzf":
        rgb = read_pclzf_color(path)
    else:
        rgb = read_color(path)
    mean = rgb.reshape(-1, 3).mean(axis=0)
    return ["colour image", f"size: {rgb.shape[1]}x{rgb.shape[0]}",
            f"mean RGB: {mean[0]:.0f} {mean[1]:.0f} {mean[2]:.0f}"]


def describe_labels(path: Path) -> list[str]:
    import cv2

    from stairsense.sim.truth import LABEL_LEGEND, LABEL_RISER_BASE, LABEL_TREAD_BASE

    labels = read_image(path, cv2.IMREAD_UNCHANGED)
    if labels.dtype != np.uint8 or labels.ndim != 2:
        raise InputError("a label image is an 8-bit single-channel PNG", path)
    total = labels.size
    names = {int(k): v for k, v in LABEL_LEGEND.items() if k.isdigit()}
    lines = ["label image (simulator truth)", f"size: {labels.shape[1]}x{labels.shape[0]}"]
    for value, name in names.items():
        count = int((labels == value).sum())
        if count:
            lines.append(f"{name}: {100.0 * count / total:.1f} %")
    for base, name in ((LABEL_TREAD_BASE, "treads"), (LABEL_RISER_BASE, "risers")):
        steps = labels[(labels > base) & (labels < base + 80)].astype(int) - base
        if steps.size:
            lines.append(f"{name}: {100.0 * steps.size / total:.1f} % "
                         f"(steps {steps.min()}..{steps.max()})")
    return lines


def describe_cloud(path: Path) -> list[str]:
    cloud = read_point_cloud(path)
    points = cloud.points_m
    finite = np.isfinite(points).all(axis=1)
    organized = ("no" if cloud.organized_shape is None
                 else f"{cloud.organized_shape[1]}x{cloud.organized_shape[0]}")
    lines = [f"point cloud ({path.suffix.lstrip('.').upper()})",
             f"points: {len(points)}, finite: {int(finite.sum())}",
             f"organized: {organized}",
             f"colours: {'yes' if cloud.colors is not None else 'none'}"]
    if finite.any():
        lo, hi = points[finite].min(axis=0), points[finite].max(axis=0)
        lines.append("bounds: " + ", ".join(f"{axis} {a:.3f} .. {b:.3f}"
                                            for axis, a, b in zip("xyz", lo, hi)) + " m")
    if cloud.organized_shape is not None:
        intrinsics, rms = intrinsics_from_organized(points.reshape(*cloud.organized_shape, 3))
        if intrinsics is not None and rms < MAX_FIT_RMS_PX:
            lines.append(f"read as: depth image (pinhole fit {rms:.3f} px RMS, "
                         f"fx {intrinsics.fx:.1f} fy {intrinsics.fy:.1f} "
                         f"cx {intrinsics.cx:.1f} cy {intrinsics.cy:.1f})")
            return lines
        fit = "no pinhole fit" if not math.isfinite(rms) else f"pinhole fit {rms:.2f} px RMS"
        lines.append(f"read as: unorganized points ({fit}; not a camera's grid)")
    else:
        lines.append("read as: unorganized points")
    rings = ring_grid(points[finite])
    if rings is not None:
        lines.append(f"LiDAR rings: {rings.shape[0]} rings x {rings.shape[1]} firings within "
                     "60 deg of the optical axis (the camera frame's z)")
    elif (turned := ring_grid(camera_from_lidar(points[finite]))) is not None:
        lines.append(f"LiDAR rings about its z axis ({turned.shape[0]} rings): a LiDAR's own "
                     "frame (x forward, z up); read it with --cloud-frame lidar")
    return lines


def describe_truth(path: Path) -> list[str]:
    report = read_truth(path)
    lines = [f"truth report (method {report.method})", f"label: {report.label}"]
    s = report.stairs
    if s is not None:
        lines += [f"steps: {s.num_steps if s.num_steps is not None else '-'}",
                  (f"riser: {_opt_m(s.riser_height_m)}, tread: {_opt_m(s.tread_depth_m)}, "
                  f"width: {_opt_m(s.width_m)}")]
        if s.first_step is not None:
            lines.append(f"first step: {_m(s.first_step.distance_m)} ahead, heading "
                         f"{s.first_step.heading_deg:.1f} deg")
    if report.camera_height_m is not None:
        lines.append(f"camera height: {_m(report.camera_height_m)}")
    extra = report.extra.get("truth")
    if isinstance(extra, dict) and "family" in extra:
        lines.append(f"scene family: {extra['family']}")
    return lines


def describe_dataset(path: Path) -> list[str]:
    folder = path if path.is_dir() else path.parent
    manifest_path = folder / MANIFEST
    if path.is_dir() and not manifest_path.is_file():
        raise InputError(f"folder holds no {MANIFEST}; not a simulator data set", path)
    manifest = read_json(manifest_path)
    needed = ("preset", "seed", "frames", "labels", "families", "stems")
    if (not isinstance(manifest, dict) or any(k not in manifest for k in needed)
            or not isinstance(manifest["labels"], dict)
            or not isinstance(manifest["families"], dict)
            or not isinstance(manifest["stems"], list)):
        raise InputError(f"not a simulator data set manifest (needs {', '.join(needed)})",
                         manifest_path)
    stems = manifest["stems"]
    complete = sum((folder / f"{stem}{DEPTH_SUFFIX}").is_file() for stem in stems)
    scans = sum((folder / f"{stem}{SCAN_SUFFIX}").is_file() for stem in stems)
    present = (f"{scans} LiDAR scans present" if scans and not complete
               else f"{complete} depth images present")

    def counts(d: dict) -> str:
        ordered = sorted(d.items(), key=lambda kv: (-kv[1], kv[0]))
        return ", ".join(f"{k} {v}" for k, v in ordered) or "-"

    return ["simulator data set",
            f"preset: {manifest['preset']} ({manifest.get('description', '')})",
            (f"seed: {manifest['seed']}, camera: "
             f"{'none' if scans and not complete else manifest.get('camera') or 'preset mix'}, "
            f"sensor: {manifest.get('sensor', '-')}"),
            f"frames: {manifest['frames']} ({present})",
            f"labels: {counts(manifest['labels'])}",
            f"families: {counts(manifest['families'])}"]


def _is_8bit_colour(path: Path) -> bool:
    """Whether a PNG not named as colour holds an 8-bit colour image (not depth)."""
    import cv2

    image = read_image(path, cv2.IMREAD_UNCHANGED)
    return image.dtype == np.uint8 and image.ndim == 3


def describe(path: Path) -> list[str]:
    """What ``path`` is: a heading and indented facts; InputError when it is unreadable."""
    name = path.name.lower()
    if not path.exists():
        raise InputError("no such file or folder", path)
    if path.is_dir() or name == MANIFEST:
        return describe_dataset(path)
    if name.endswith(TRUTH_SUFFIX):
        return describe_truth(path)
    if name.endswith(".json"):
        return describe_camera(path)
    if name.endswith(".labels.png"):
        return describe_labels(path)
    if name.endswith(COLOR_NAME_SUFFIXES) or name.endswith(("_rgb.pclzf", ".jpg", ".jpeg")):
        return describe_color(path)
    if path.suffix.lower() in (".pcd", ".ply"):
        return describe_cloud(path)
    if path.suffix.lower() == ".png" and _is_8bit_colour(path):
        return describe_color(path)
    if path.suffix.lower() in (".png", ".npy", ".pclzf"):
        return describe_depth(path)
    raise InputError(f"unknown kind of file '{path.suffix}' (expected a depth image, camera "
                     "JSON, point cloud, truth JSON or data set folder)", path)


def run(args: argparse.Namespace) -> int:
    status = 0
    for path in args.paths:
        try:
            heading, *facts = describe(path)
        except InputError as err:
            print(f"stairsense: error: {err}", file=sys.stderr)
            status = 2
            continue
        print(f"{path}: {heading}")
        for fact in facts:
            print(f"  {fact}")
        sys.stdout.flush()
    return status
