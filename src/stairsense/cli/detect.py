"""Detect stairs in depth frames: one SPEC report per frame on stdout, one JSON object a line.

Inputs, in this order: the DEPTH paths, then the lines of ``--list FILE``. Each is a depth
image (``.png`` / ``.npy``), a point cloud (``.pcd`` / ``.ply``) or a PCL ImageGrabber
``*_depth.pclzf`` frame. A depth image's camera is the list line's camera, else
``--camera``, else the ``<stem>.camera.json`` beside it. A list line is
``depth_path [camera_path]`` (shell-style quoting for paths with spaces); blank lines and
``#`` comments are ignored, relative paths are relative to the list file's folder.

Reports come in input order (``frame`` counts the inputs from 0), each printed as soon as
its frame is done; ``timing_ms`` is the detector's own time, reading the file excluded.
The detector is built once. The first input that cannot be read stops the command: one
line on stderr names the file and the problem, the exit code is 2, and the reports of the
inputs before it are already printed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from stairsense.cli._common import (
    DEFAULT_METHOD,
    add_cloud_frame_argument,
    add_model_argument,
    build_detectors,
)
from stairsense.errors import InputError
from stairsense.io.sinks import report_line
from stairsense.io.sources import FileSource, read_input_list

NAME = "detect"
HELP = "detect stairs in depth frames; one JSON report per frame on stdout"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("depths", nargs="*", type=Path, metavar="DEPTH",
                        help="depth images (.png/.npy), point clouds (.pcd/.ply) or "
                             "*_depth.pclzf frames")
    parser.add_argument("--camera", type=Path, metavar="CAM.json",
                        help="camera JSON of the inputs that name none (default: "
                             "<stem>.camera.json beside each depth image)")
    parser.add_argument("--list", type=Path, metavar="FILE", dest="list_file",
                        help="more inputs, one 'depth_path [camera_path]' a line")
    add_cloud_frame_argument(parser)
    parser.add_argument("--method", default=DEFAULT_METHOD, metavar="NAME",
                        help=f"detection method (default {DEFAULT_METHOD})")
    add_model_argument(parser)


def run(args: argparse.Namespace) -> int:
    inputs = [(depth, None) for depth in args.depths]
    if args.list_file is not None:
        inputs += read_input_list(args.list_file)
    if not inputs:
        raise InputError("no inputs: give DEPTH paths or --list FILE")
    detector = build_detectors([args.method], args.model)[args.method]
    for frame in FileSource(inputs, args.camera, cloud_frame=args.cloud_frame):
        print(report_line(detector.detect(frame)), flush=True)
    return 0
