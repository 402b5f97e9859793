"""Run a detection method over a source of frames: one SPEC report per frame, in frame
order, on stdout (or ``--out DIR``/reports.jsonl); progress and a summary on stderr.

SOURCE is ``realsense[:SERIAL]`` (a live camera: depth, colour aligned to depth and the
accelerometer; ``--rs-mode``, ``--rs-filters``, ``--no-color``), a RealSense recording
(``.bag``, ``.db3``, played back by librealsense as fast as it is read), a ROS 2 bag (a rosbag2 folder with ``metadata.yaml``, an ``.mcap`` or ``.db3``
file: depth ``Image`` 16UC1 / 32FC1, ``CameraInfo``, ``Imu``, or a LiDAR's ``PointCloud2``;
topics found by type or given with ``--depth-topic``, ``--info-topic``, ``--imu-topic``,
``--gyro-topic``, ``--cloud-topic``), a folder of frames (depth images with their ``<stem>.camera.json``, ``.pcd`` /
``.ply`` clouds, PCL ``*_depth.pclzf`` frames; sorted by name), an input list file
(``.txt`` / ``.list``: ``depth_path [camera_path]`` a line), one frame file, or
``sim:PRESET`` (``--n`` frames rendered by the simulator; ``sim:walk-up`` and
``sim:walk-down`` are 30 fps walks). Each report is written as soon as its frame is done.
A file that cannot be read stops the run with one line on stderr and exit code 2; Ctrl-C
stops it with exit code 130; either way the reports written so far stay intact and the
summary is printed. ``--out DIR`` also writes ``summary.json``; ``--overlay FILE`` writes
the colour (or depth) image of each frame with the step edges, label, steps, distance and
riser drawn on it, as an MP4 video (``.mp4``) or PNG files in a folder; ``--mcap FILE``
an MCAP file for Foxglove (see :mod:`stairsense.io.foxglove_mcap`); ``--rrd FILE`` a Rerun
recording (:mod:`stairsense.io.rerun_rrd`).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
import time
from pathlib import Path

from tqdm import tqdm

from stairsense.cli._common import (
    DEFAULT_METHOD,
    add_cloud_frame_argument,
    add_model_argument,
    build_detectors,
)
from stairsense.cli.sim import int_at_least
from stairsense.errors import InputError
from stairsense.io._files import write_json
from stairsense.io.sinks import JsonlSink, OverlaySink, SummarySink
from stairsense.io.sources import open_source

TOPICS = ("depth", "info", "imu", "gyro", "color", "cloud")  # ROS 2 bag topic options
NAME = "run"
HELP = "run a method over a folder, list, file or simulated sequence of frames"
DEFAULT_SIM_FRAMES = 90
REPORTS_FILE, SUMMARY_FILE = "reports.jsonl", "summary.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", metavar="SOURCE",
                        help="realsense[:SERIAL], a .bag/.db3 recording, a ROS 2 bag, a "
                             "folder, an input list (.txt/.list), a frame file, or sim:PRESET")
    parser.add_argument("--method", default=DEFAULT_METHOD, metavar="NAME",
                        help=f"detection method (default {DEFAULT_METHOD})")
    add_model_argument(parser)
    parser.add_argument("--camera", type=Path, metavar="CAM.json",
                        help="camera JSON of depth images that have none beside them")
    add_cloud_frame_argument(parser)
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help=f"write {REPORTS_FILE} and {SUMMARY_FILE} here instead of "
                             "reports on stdout (created if missing)")
    parser.add_argument("--mcap", type=Path, metavar="FILE",
                        help="write an MCAP file for Foxglove: depth, colour, point cloud, "
                             "the stair model in 3-D, the reports (needs the foxglove extra)")
    parser.add_argument("--rrd", type=Path, metavar="FILE",
                        help="write a Rerun recording with the same content (needs the rerun "
                             "extra)")
    parser.add_argument("--viewer", action="store_true",
                        help="show the run live in a Rerun viewer spawned for it (needs a "
                             "display and the rerun extra)")
    parser.add_argument("--overlay", type=Path, metavar="FILE",
                        help="write overlay pictures: a .mp4 video, or PNG files in a folder")
    parser.add_argument("--n", type=int_at_least(1), default=DEFAULT_SIM_FRAMES, metavar="N",
                        help=f"frames of a sim: source (default {DEFAULT_SIM_FRAMES})")
    parser.add_argument("--seed", type=int, default=0, help="seed of a sim: source (default 0)")
    parser.add_argument("--rs-mode", default="848x480@30", metavar="WxH@FPS",
                        help="live RealSense stream mode (default 848x480@30, the D435i's "
                             "recommended depth mode)")
    parser.add_argument("--rs-filters", default="", metavar="NAME[,NAME...]",
                        help="RealSense post-processing on the depth: decimation, spatial, "
                             "temporal, hole-filling (default none; hole filling invents "
                             "surfaces beyond the floor's end, false drop-offs: leave it off)")
    parser.add_argument("--no-color", action="store_true",
                        help="live RealSense: no colour stream")
    for name in TOPICS:
        kind = {"depth": "the depth Image", "info": "its CameraInfo", "imu": "the Imu",
                "gyro": "a separate gyroscope's Imu", "color": "the colour Image",
                "cloud": "the PointCloud2 (in place of depth images)"}[name]
        parser.add_argument(f"--{name}-topic", metavar="TOPIC",
                            help=f"ROS 2 bag: {kind} topic (default: found by type)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: shown when stderr is a terminal)")


def realsense_options(args: argparse.Namespace) -> dict:
    """RealSenseSource options from ``--rs-mode``, ``--rs-filters`` and ``--no-color``."""
    try:
        size, fps = args.rs_mode.split("@")
        width, height = (int(v) for v in size.lower().split("x"))
        fps = int(fps)
    except ValueError:
        raise InputError(f"expected WIDTHxHEIGHT@FPS, got {args.rs_mode!r}", "--rs-mode") \
            from None
    filters = [f.strip() for f in args.rs_filters.split(",") if f.strip()]
    return {"width": width, "height": height, "fps": fps, "color": not args.no_color,
            "filters": filters}


def run(args: argparse.Namespace) -> int:
    detector = build_detectors([args.method], args.model)[args.method]
    topics = {f"{k}_topic": getattr(args, f"{k}_topic") for k in TOPICS
              if getattr(args, f"{k}_topic") is not None}
    source = open_source(args.source, camera=args.camera, n=args.n, seed=args.seed,
                         topics=topics, realsense=realsense_options(args),
                         cloud_frame=args.cloud_frame)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        stream = open(args.out / REPORTS_FILE, "w", encoding="utf-8")  # noqa: SIM115
    else:
        stream = sys.stdout
    reports, summary = JsonlSink(stream), SummarySink()
    sinks = [reports, summary] + ([OverlaySink(args.overlay)] if args.overlay else [])
    if args.mcap is not None:
        from stairsense.io.foxglove_mcap import McapSink

        sinks.append(McapSink(args.mcap))
    if args.rrd is not None or args.viewer:
        from stairsense.io.rerun_rrd import RerunSink

        sinks.append(RerunSink(args.rrd, viewer=args.viewer))
    progress = not args.no_progress and sys.stderr.isatty()
    try:
        interrupted, elapsed = process(detector, source, sinks, source.frames_total,
                                       f"{args.method} on {source.name}", progress)
    finally:
        if stream is not sys.stdout:
            stream.close()
    done = summary.summary()
    done.update({"source": source.name, "method": args.method,
                 "frames_per_s": done["frames"] / elapsed if elapsed > 0 else None,
                 "interrupted": interrupted})
    if args.out is not None:
        write_json(args.out / SUMMARY_FILE, done)
        print(f"reports: {args.out / REPORTS_FILE}; summary: {args.out / SUMMARY_FILE}",
              file=sys.stderr)
    return 130 if interrupted else 0


STATUS_EVERY_S = 5.0


def status_line(desc: str, count: int, elapsed_s: float, report) -> str:
    """A live source's status: frames so far, their rate, and the latest report."""
    s = report.stairs
    latest = "no stairs" if s is None else f"stairs {s.direction}"
    if s is not None and s.first_step is not None:
        latest += f" at {s.first_step.distance_m:.2f} m"
    return f"{desc}: {count} frames, {count / max(elapsed_s, 1e-9):.1f} frames/s, latest {latest}"


@contextlib.contextmanager
def sigint_deferred():
    """Ctrl-C held back while the block runs and handled as it ends (in the main thread,
    where Python handles signals): every sink then gets a frame's report or none, so that
    the reports written and the summary's count agree."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, _: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught and callable(previous):
        previous(signal.SIGINT, None)  # Python's own handler raises KeyboardInterrupt


def process(detector, frames, sinks, total: int | None, desc: str,
            progress: bool) -> tuple[bool, float]:
    """Detect on every frame of ``frames`` and give each report to every sink, in frame
    order; the sinks are closed at the end, also after an error or Ctrl-C, and a one-line
    account plus the summary table of any :class:`SummarySink` goes to stderr. A source of
    unknown length (a live camera) without the progress bar prints a status line every
    :data:`STATUS_EVERY_S` seconds. Returns (interrupted by Ctrl-C, seconds taken); an
    InputError of a frame propagates after."""
    start, interrupted, count = time.perf_counter(), False, 0
    next_status = start + STATUS_EVERY_S
    try:
        with tqdm(total=total, desc=desc, unit="frame", file=sys.stderr,
                  disable=not progress) as bar:
            for frame in frames:
                report = detector.detect(frame)
                with sigint_deferred():
                    for sink in sinks:
                        sink.write(frame, report)
                    count += 1
                bar.update(1)
                now = time.perf_counter()
                if total is None and not progress and now >= next_status:
                    print(status_line(desc, count, now - start, report), file=sys.stderr,
                          flush=True)
                    next_status = now + STATUS_EVERY_S
    except KeyboardInterrupt:
        interrupted = True
    finally:
        for sink in sinks:
            sink.close()
        elapsed = time.perf_counter() - start
        print(f"{desc}: {count} frames in {elapsed:.1f} s"
              f"{' (interrupted)' if interrupted else ''}", file=sys.stderr)
        for sink in sinks:
            if isinstance(sink, SummarySink):
                print(sink.table(), file=sys.stderr)
    return interrupted, elapsed
