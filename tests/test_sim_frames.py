"""Whole simulated frames: determinism, SPEC validity, scene families, sequences, files."""

import json

import numpy as np
import pytest

pytest.importorskip("open3d", reason="the simulator needs the sim extra (Open3D)")
jsonschema = pytest.importorskip("jsonschema")

from stairsense.io import load_frame, read_camera
from stairsense.sim.dataset import write_dataset
from stairsense.sim.generate import (
    NEGATIVE_FAMILIES,
    STAIR_KINDS,
    render_frame,
    render_sequence,
)
from stairsense.sim.truth import LABEL_TREAD_BASE
from stairsense.types import StairReport

CAMERA = "d435-640x480"


@pytest.fixture(scope="module")
def schemas(shared_dir):
    spec = shared_dir / "spec"
    return {name: json.loads((spec / f"{name}.schema.json").read_text())
            for name in ("stair_report", "camera")}


def test_frames_are_deterministic_per_seed_and_index():
    a = render_frame(11, 4, camera=CAMERA)
    b = render_frame(11, 4, camera=CAMERA)
    c = render_frame(12, 4, camera=CAMERA)
    assert np.array_equal(a.frame.depth_m, b.frame.depth_m, equal_nan=True)
    assert np.array_equal(a.frame.color, b.frame.color)
    assert np.array_equal(a.labels, b.labels)
    assert a.truth.to_dict() == b.truth.to_dict()
    assert not np.array_equal(a.frame.color, c.frame.color)


@pytest.mark.parametrize("kind", STAIR_KINDS)
@pytest.mark.parametrize("direction", ["up", "down"])
def test_stair_families_give_valid_truth(kind, direction, schemas):
    labelled = 0
    for index in range(3):
        sim = render_frame(5, index, camera=CAMERA, family=f"{kind}:{direction}")
        report = sim.truth.to_dict()
        jsonschema.validate(report, schemas["stair_report"])
        truth = report["truth"]
        assert truth["flight_direction"] == direction
        assert truth["steps_visible"] <= truth["steps_ahead"] <= truth["steps_total"]
        if report["label"] != "none":
            labelled += 1
            s = report["stairs"]
            assert s["direction"] == direction and s["num_steps"] == truth["steps_visible"]
            assert 0.05 <= s["riser_height_m"] <= 0.26
            assert np.sign(s["first_step"]["rise_m"]) == (1 if direction == "up" else -1)
            assert -90 < s["first_step"]["heading_deg"] <= 90
            if truth["steps_visible"] >= 2:  # a lone drop may show no tread
                assert (sim.labels >= LABEL_TREAD_BASE).sum() > 100
                assert any(b["class"] == "stairs" for b in truth["boxes"])
        # Gravity, when given, is within a few degrees of the truth.
        if sim.frame.gravity is not None:
            cos = float(np.dot(sim.frame.gravity, truth["gravity_true"]))
            assert np.degrees(np.arccos(min(cos, 1.0))) < 4.0
    assert labelled >= 1


@pytest.mark.parametrize("family", NEGATIVE_FAMILIES)
def test_negative_families_are_none(family, schemas):
    sim = render_frame(3, 0, camera=CAMERA, family=family)
    report = sim.truth.to_dict()
    jsonschema.validate(report, schemas["stair_report"])
    assert report["label"] == "none" and report["stairs"] is None
    assert (sim.labels >= LABEL_TREAD_BASE).sum() == 0
    assert np.isfinite(sim.frame.depth_m).mean() > 0.2


@pytest.mark.parametrize("seed,index,preset", [(0, 73, "obstacles"), (2026, 403, "mixed")])
def test_camera_stands_on_its_floor(seed, index, preset):
    """Draws that once put a person where the camera stands, or swept a spiral flight over
    it: the camera is over its own floor, at a rig height (0.3-1.6 m)."""
    truth = render_frame(seed, index, preset, camera=CAMERA).truth
    assert 0.3 <= truth.camera_height_m <= 1.6


def test_walk_up_sequence_approaches_and_climbs():
    fps = 10.0  # a sparser clock than the 30 fps default keeps the test short
    frames = list(render_sequence(seed=2, n=60, preset="walk-up", camera=CAMERA, fps=fps))
    times = [f.frame.timestamp_s for f in frames]
    assert np.allclose(np.diff(times), 1 / fps)
    heights = np.array([f.truth.camera_height_m for f in frames])
    assert heights.std() < 0.15
    first = [f.truth.stairs.first_step.distance_m for f in frames[:15] if f.truth.stairs]
    assert len(first) >= 10
    speed = -np.median(np.diff(first)) * fps
    assert 0.9 < speed < 1.5
    ahead = [f.truth.extra["truth"]["steps_ahead"] for f in frames]
    assert ahead[-1] < ahead[0]  # steps were climbed
    z = [f.truth.extra["truth"]["camera"]["floor_z_world_m"] for f in frames]
    assert z[-1] > z[0] + 0.2


def test_walk_down_sequence_descends():
    frames = list(render_sequence(seed=4, n=50, preset="walk-down", camera=CAMERA, fps=10.0))
    labels = [f.truth.label for f in frames[:10]]
    assert labels.count("down") >= 8
    z = [f.truth.extra["truth"]["camera"]["floor_z_world_m"] for f in frames]
    assert z[-1] < z[0] - 0.2


def test_written_dataset_loads_through_the_readers(tmp_path, schemas):
    manifest = write_dataset(tmp_path, n=3, seed=9, preset="stairs", camera=CAMERA,
                             progress=False)
    assert sum(manifest["labels"].values()) == 3
    for stem in manifest["stems"]:
        depth_file = tmp_path / f"{stem}.depth.png"
        frame = load_frame(depth_file)
        assert frame.color is not None and frame.depth_m.shape == (480, 640)
        camera = json.loads((tmp_path / f"{stem}.camera.json").read_text())
        jsonschema.validate(camera, schemas["camera"])
        assert read_camera(tmp_path / f"{stem}.camera.json") == frame.intrinsics
        truth = json.loads((tmp_path / f"{stem}.truth.json").read_text())
        jsonschema.validate(truth, schemas["stair_report"])
        assert StairReport.from_dict(truth).to_dict() == truth
        finite = np.isfinite(frame.depth_m)
        # The 16-bit PNG keeps depth to the millimetre.
        raw = frame.depth_m[finite] / 0.001
        assert np.allclose(raw, np.round(raw), atol=1e-3)
        assert (tmp_path / f"{stem}.labels.png").stat().st_size > 0


def test_jobs_render_the_same_files(tmp_path):
    """Frames rendered in two worker processes are byte for byte those of one process."""
    one, two = tmp_path / "one", tmp_path / "two"
    kwargs = {"n": 5, "seed": 13, "preset": "mixed", "camera": "d435-424x240",
              "progress": False}
    assert write_dataset(one, jobs=1, **kwargs) == write_dataset(two, jobs=2, **kwargs)
    names = sorted(p.name for p in one.iterdir())
    assert len(names) == 5 * 5 + 1 and names == sorted(p.name for p in two.iterdir())
    assert all((one / name).read_bytes() == (two / name).read_bytes() for name in names)
