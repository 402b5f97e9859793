"""Render a synthetic RGB-D stair data set with exact ground truth (needs the ``sim`` extra).

Writes, per frame, ``<stem>.depth.png`` (16-bit, 1 mm units), ``<stem>.color.png``,
``<stem>.camera.json``, ``<stem>.truth.json`` (the true SPEC report) and
``<stem>.labels.png`` (per-pixel labels), or with a LiDAR sensor ``<stem>.pcd`` (the scan's
returns in the camera frame) and ``<stem>.truth.json``, plus a ``dataset.json`` manifest;
then prints how many frames of each label and scene family it wrote.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from stairsense.errors import InputError
from stairsense.io.dataset_files import MANIFEST

NAME = "sim"
HELP = "render a synthetic stair data set with ground truth"
DEFAULT_PRESET = "mixed"
DEFAULT_SENSOR = "d435"


def int_at_least(minimum: int):
    """An argparse type: a whole number >= ``minimum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value
    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from stairsense.sim.generate import CAMERA_PRESETS, PRESETS, SENSORS
    from stairsense.sim.lidar import LIDARS

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = "presets:\n" + "\n".join(
        f"  {name:<10} {preset.description}" for name, preset in PRESETS.items())
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="output folder (created if missing; files of the same names "
                             "are overwritten)")
    parser.add_argument("--n", required=True, type=int_at_least(1), metavar="N",
                        help="number of frames")
    parser.add_argument("--seed", type=int_at_least(0), default=0, metavar="S",
                        help="random seed; the same seed gives the same frames (default 0)")
    parser.add_argument("--preset", choices=list(PRESETS), default=DEFAULT_PRESET,
                        help=f"scene recipe (default {DEFAULT_PRESET}; see below)")
    parser.add_argument("--camera", choices=list(CAMERA_PRESETS), default=None,
                        help="depth stream mode for every frame (default: the preset's mix)")
    parser.add_argument("--sensor", choices=[*SENSORS, *LIDARS], default=DEFAULT_SENSOR,
                        help="sensor model: d435 (noise, holes, edge artefacts), "
                             "d435-noisy (the same in poor conditions: twice the noise), "
                             "ideal (exact depth), or a spinning LiDAR scanning from the "
                             "camera's place, level: os1-128, os1-64 (Ouster OS1, 45 deg "
                             "vertical field), os0-128 (OS0, 90 deg) (single-frame presets, "
                             f"no --camera) (default {DEFAULT_SENSOR})")
    parser.add_argument("--jobs", type=int_at_least(1), default=1, metavar="J",
                        help="render in J processes (the files do not depend on it; a walk "
                             "preset renders in one) (default 1)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: shown when stderr is a terminal)")


def _table(title: str, counts: dict[str, int], total: int) -> list[str]:
    width = max([len(title)] + [len(k) for k in counts])
    lines = [f"  {title:<{width}}  frames"]
    for key, count in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
        lines.append(f"  {key:<{width}}  {count:>6}  {100.0 * count / total:5.1f} %")
    return lines


def summary(manifest: dict, out: Path) -> str:
    """The table printed after a run: frames per label and per family, and where they are."""
    n = manifest["frames"]
    from stairsense.sim.lidar import LIDARS

    camera = ("none (LiDAR)" if manifest["sensor"] in LIDARS
              else manifest["camera"] or "preset mix")
    lines = [(f"wrote {n} frame{'s' if n != 1 else ''} to {out}/ (preset {manifest['preset']}, "
             f"seed {manifest['seed']}, camera {camera}, sensor {manifest['sensor']})")]
    labels = {label: manifest["labels"].get(label, 0) for label in ("up", "down", "none")}
    lines += _table("label", {k: v for k, v in labels.items() if v}, n)
    lines += _table("family", manifest["families"], n)
    lines.append("files per frame: " + ("<stem>.pcd .truth.json" if manifest["sensor"] in LIDARS
                                        else "<stem>.depth.png .color.png .camera.json "
                                             ".truth.json .labels.png"))
    lines.append(f"manifest: {out / MANIFEST}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    out: Path = args.out
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder; --out needs a folder", out)
    from stairsense.sim.dataset import write_dataset

    manifest = write_dataset(out, args.n, args.seed, preset=args.preset, camera=args.camera,
                             sensor=args.sensor, progress=False if args.no_progress else None,
                             jobs=args.jobs)
    print(summary(manifest, out))
    return 0
