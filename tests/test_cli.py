"""The ``stairsense`` command end to end, through a subprocess like a user runs it."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from stairsense import __version__

CAMERA = "d435-640x480"
FRAME_SUFFIXES = (".depth.png", ".color.png", ".camera.json", ".truth.json", ".labels.png")


def stairsense(*args, cwd=None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "STAIRSENSE_TRACEBACK"}
    return subprocess.run([sys.executable, "-m", "stairsense.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=120,
                          check=False)


def sim(out, *extra):
    return stairsense("sim", "--out", out, "--n", 3, "--seed", 7, "--camera", CAMERA, *extra)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """A 3-frame data set written by ``stairsense sim``, and that run's result."""
    out = tmp_path_factory.mktemp("sim") / "set"
    result = sim(out, "--no-progress")
    assert result.returncode == 0, result.stderr
    return out, result


def test_sim_writes_every_file_of_every_frame(dataset):
    out, result = dataset
    manifest = json.loads((out / "dataset.json").read_text())
    assert manifest["frames"] == 3 and len(manifest["stems"]) == 3
    assert manifest["preset"] == "mixed" and manifest["seed"] == 7 and manifest["camera"] == CAMERA
    for stem in manifest["stems"]:
        for suffix in FRAME_SUFFIXES:
            assert (out / f"{stem}{suffix}").stat().st_size > 0, f"{stem}{suffix}"
    assert sum(manifest["labels"].values()) == 3
    # The summary: frames per label and per family, and where the files are.
    assert f"wrote 3 frames to {out}" in result.stdout
    for label, count in manifest["labels"].items():
        assert any(line.split()[:2] == [label, str(count)] for line in result.stdout.splitlines())
    for family in manifest["families"]:
        assert f"  {family} " in result.stdout
    assert str(out / "dataset.json") in result.stdout
    assert "Traceback" not in result.stderr


def test_sim_is_deterministic(dataset, tmp_path):
    out, _ = dataset
    again = tmp_path / "again"
    result = sim(again)
    assert result.returncode == 0, result.stderr
    stems = json.loads((out / "dataset.json").read_text())["stems"]
    for stem in stems:
        for suffix in (".depth.png", ".truth.json"):
            first, second = out / f"{stem}{suffix}", again / f"{stem}{suffix}"
            assert first.read_bytes() == second.read_bytes(), f"{stem}{suffix} differs"


def test_info_describes_what_sim_wrote(dataset):
    out, _ = dataset
    stem = json.loads((out / "dataset.json").read_text())["stems"][0]
    truth = json.loads((out / f"{stem}.truth.json").read_text())
    paths = [out / f"{stem}{suffix}" for suffix in FRAME_SUFFIXES] + [out]
    result = stairsense("info", *paths)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    text = result.stdout
    assert f"{out / stem}.depth.png: depth image" in text
    assert "size: 640x480" in text and "valid: " in text and " m (median " in text
    assert f"{out / stem}.camera.json: camera JSON" in text
    assert f"{out / stem}.truth.json: truth report" in text
    assert f"label: {truth['label']}" in text
    assert f"{out / stem}.labels.png: label image" in text
    assert f"{out / stem}.color.png: colour image" in text
    assert f"{out}: simulator data set" in text and "frames: 3 (3 depth images present)" in text


def test_version():
    result = stairsense("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"stairsense {__version__}"


def _corrupt_depth(tmp_path, dataset):
    out, _ = dataset
    stem = json.loads((out / "dataset.json").read_text())["stems"][0]
    shutil.copy(out / f"{stem}.camera.json", tmp_path / "broken.camera.json")
    data = (out / f"{stem}.depth.png").read_bytes()
    path = tmp_path / "broken.depth.png"
    path.write_bytes(data[: len(data) // 3])
    return path


def _camera_missing_field(tmp_path, dataset):
    path = tmp_path / "nofx.camera.json"
    path.write_text('{"width": 640, "height": 480, "fy": 385, "cx": 319.5, "cy": 239.5}')
    return path


def _regular_file(tmp_path, dataset):
    path = tmp_path / "occupied"
    path.write_text("not a folder")
    return path


BAD_INPUTS = {
    # name: (make the path or None, argv given that path, what stderr must name)
    "missing file": (lambda tmp, ds: tmp / "absent.depth.png", lambda p: ["info", p],
                     "absent.depth.png"),
    "unknown preset": (None, lambda p: ["sim", "--out", "x", "--n", 1, "--preset", "stairz"],
                       "stairz"),
    "n is zero": (None, lambda p: ["sim", "--out", "x", "--n", 0], "--n"),
    "corrupt depth png": (_corrupt_depth, lambda p: ["info", p], "broken.depth.png"),
    "camera lacks fx": (_camera_missing_field, lambda p: ["info", p], "nofx.camera.json"),
    "out is a file": (_regular_file, lambda p: ["sim", "--out", p, "--n", 1], "occupied"),
    "no command": (None, lambda p: [], "command"),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_is_one_line_and_exit_2(case, tmp_path, dataset):
    make, argv, named = BAD_INPUTS[case]
    path = make(tmp_path, dataset) if make else None
    result = stairsense(*argv(path), cwd=tmp_path)
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert named in lines[0]
    assert not (tmp_path / "x").exists()  # nothing written on a bad command line


def test_camera_missing_field_names_the_field(tmp_path, dataset):
    path = _camera_missing_field(tmp_path, dataset)
    result = stairsense("info", path)
    assert result.returncode == 2 and "fx" in result.stderr
