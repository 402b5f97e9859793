"""The hough-profile method: step-edge lines, the feature line and its depth profile on
analytic images, classifiers on analytic stair profiles, model files, the detector."""

from __future__ import annotations

import dataclasses
import itertools
import json

import numpy as np
import pytest

pytest.importorskip("sklearn")
pytest.importorskip("skops")

from stairsense.cli import main
from stairsense.errors import InputError
from stairsense.eval.protocol import (
    balanced_subset,
    class_accuracies,
    holdout_and_cross_validation,
)
from stairsense.methods import get_detector
from stairsense.methods.base import shipped_model_path
from stairsense.methods.hough_profile import (
    CLASSIFIERS,
    FEATURE_LINES,
    SHIPPED_MODEL,
    HoughProfileDetector,
    HoughProfileModel,
    ProfileParams,
    edge_image,
    frame_feature,
    make_classifier,
    normalize_profile,
    perpendicular_line,
    sample_depth_profile,
    step_edge_lines,
)
from stairsense.train.hough_profile import LabelledFeatures, fit_model
from stairsense.types import CameraIntrinsics, Frame

H, W = 480, 640
CAMERA = CameraIntrinsics(W, H, 600.0, 600.0, 319.5, 239.5, 0.001)


def banded_image(theta_deg: float, period_px: float = 40.0) -> np.ndarray:
    """(H, W) uint8 bands of two greys whose boundaries are lines of normal angle
    ``theta_deg`` (image frame, y down): a synthetic step-edge pattern."""
    y, x = np.mgrid[0:H, 0:W].astype(float)
    t = np.radians(theta_deg)
    phase = np.floor((x * np.cos(t) + y * np.sin(t)) / period_px)
    return np.where(phase % 2 == 0, 200, 60).astype(np.uint8)


def ramp_depth() -> np.ndarray:
    """(H, W) depth (m) growing linearly up the image: 1 m at the bottom row."""
    y = np.arange(H, dtype=np.float32)[:, None]
    return np.broadcast_to(1.0 + 0.004 * (H - 1 - y), (H, W)).astype(np.float32)


# ---------------------------------------------------------------------- lines and profile
@pytest.mark.parametrize("theta_deg", [88.0, 93.0, 97.0])
def test_feature_line_is_perpendicular_to_the_step_edges(theta_deg):
    gray = banded_image(theta_deg)
    lines = step_edge_lines(edge_image(gray))
    assert len(lines) > 0
    assert lines[0][1] == pytest.approx(theta_deg, abs=1.0)
    frame = Frame(depth_m=ramp_depth(), intrinsics=CAMERA,
                  color=np.repeat(gray[..., None], 3, axis=2))
    feature = frame_feature(frame, ProfileParams(feature_line="longest"))
    bottom, top = feature.line
    direction = (top - bottom) / np.linalg.norm(top - bottom)
    edge_direction = np.array([-np.sin(np.radians(theta_deg)), np.cos(np.radians(theta_deg))])
    assert abs(direction @ edge_direction) < np.sin(np.radians(1.0))
    assert bottom[1] > top[1]  # the profile runs from the bottom (near) to the top (far)
    for x, y in (bottom, top):  # the line crosses the whole image
        assert min(x, y, W - 1 - x, H - 1 - y) == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("theta_deg", [0.0, 45.0, 80.0, 105.0])
def test_lines_outside_the_theta_range_are_ignored(theta_deg):
    """Railings, door frames and steep lines are no step edges (theta outside 85-100)."""
    assert len(step_edge_lines(edge_image(banded_image(theta_deg)))) == 0


def test_profile_samples_the_expected_depths():
    depth = ramp_depth()
    line = perpendicular_line(np.array([300.0, 200.0]), 93.0, (H, W))
    for band_px in (1, 9):
        profile = sample_depth_profile(depth, line, 32, band_px=band_px)
        # Depth is linear in y, so each bin's mean is the depth at the bin's middle.
        t = (np.arange(32) + 0.5) / 32
        y_mid = line[0][1] + t * (line[1][1] - line[0][1])
        np.testing.assert_allclose(profile, 1.0 + 0.004 * (H - 1 - y_mid), atol=0.003)


def test_profile_fills_holes_and_refuses_mostly_missing_depth():
    depth = ramp_depth().copy()
    line = np.array([[320.0, H - 1.0], [320.0, 0.0]])
    depth[200:260] = np.nan  # a band of holes across the line
    filled = sample_depth_profile(depth, line, 48)
    np.testing.assert_allclose(filled, sample_depth_profile(ramp_depth(), line, 48), atol=0.01)
    depth[60:] = np.nan
    assert sample_depth_profile(depth, line, 48, min_valid_fraction=0.3) is None


def test_normalizations():
    profile = np.array([1.0, 1.25, 2.0, 4.0])
    np.testing.assert_allclose(normalize_profile(profile, "minmax"), [0, 1 / 12, 1 / 3, 1])
    # disparity: 1/z scaled to [0, 1] (far = 0)
    np.testing.assert_allclose(normalize_profile(profile, "disparity"), [1, 0.7333333, 1 / 3, 0])
    z = normalize_profile(profile, "zscore")
    assert z.mean() == pytest.approx(0) and z.std() == pytest.approx(1)
    np.testing.assert_array_equal(normalize_profile(profile, "raw"), profile)
    for mode in ("minmax", "disparity", "zscore"):
        np.testing.assert_array_equal(normalize_profile(np.full(5, 2.0), mode), np.zeros(5))
    with pytest.raises(ValueError):
        normalize_profile(profile, "log")
    with pytest.raises(ValueError):
        ProfileParams(feature_line="diagonal")


# ---------------------------------------------------------------------- analytic profiles
def _cast(origin: np.ndarray, direction: np.ndarray, polyline: np.ndarray) -> float:
    """Distance along a 2-D ray (x forward, z up) to its first hit of a polyline."""
    best = np.inf
    for a, b in itertools.pairwise(polyline):
        m = np.column_stack([direction, a - b])
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        s, u = np.linalg.solve(m, a - origin)
        if s > 1e-6 and 0 <= u <= 1:
            best = min(best, s)
    return best


def analytic_profile(label: str, rng: np.random.Generator, rows: int = 96) -> np.ndarray:
    """The z-depth (m) down the centre column of a pinhole camera (fy 300 px, 240 rows,
    pitched down) seeing, in its vertical plane, a floor with up stairs, down stairs or
    nothing ahead; 1 % depth noise; ``rows`` samples from the bottom row to the top."""
    height, pitch = rng.uniform(0.8, 1.4), np.radians(rng.uniform(20, 40))
    rise, run, start = rng.uniform(0.12, 0.2), rng.uniform(0.22, 0.35), rng.uniform(0.6, 1.6)
    points = [(-1.0, 0.0), (start, 0.0)]
    for k in range(12):
        sign = {"up": 1, "down": -1}.get(label, 0)
        z = sign * rise * (k + 1)
        if label == "none":
            break
        points += [(start + k * run, z), (start + (k + 1) * run, z)]
    points.append((50.0, points[-1][1]))
    polyline = np.array(points)
    origin = np.array([0.0, height])
    v = np.linspace(119.5, -119.5, rows)  # image rows from the bottom to the top, px from cy
    angles = -pitch - np.arctan(v / 300.0)
    depth = []
    for angle, dv in zip(angles, v):
        ray = np.array([np.cos(angle), np.sin(angle)])
        distance = _cast(origin, ray, polyline)
        depth.append(distance * np.cos(np.arctan(dv / 300.0)) if np.isfinite(distance) else 30.0)
    depth = np.minimum(np.array(depth), 30.0)
    return depth * (1 + 0.01 * rng.standard_normal(rows))


@pytest.fixture(scope="module")
def analytic_set():
    rng = np.random.default_rng(11)
    labels = np.array(["up", "down", "none"] * 50)
    vectors = np.array([normalize_profile(analytic_profile(label, rng), "disparity")
                        for label in labels])
    return vectors, labels


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_classifiers_learn_analytic_stair_profiles(analytic_set, name):
    vectors, labels = analytic_set
    result = holdout_and_cross_validation(vectors, labels, lambda: make_classifier(name, 0),
                                          ("up", "down", "none"), folds=5, seed=0)
    least = {"mlp": 0.9, "svm": 0.9, "gaussian-nb": 0.7, "multinomial-nb": 0.6}[name]
    assert result["holdout"]["overall"] >= least
    assert result["cross_validation"]["overall"] >= least
    assert result["samples"] == 150 and result["holdout"]["test_samples"] == 45


def test_protocol_helpers():
    labels = np.array(["up"] * 10 + ["down"] * 30)
    picked = balanced_subset(labels, 17, ("up", "down"), seed=3)
    assert len(picked) == 17 and sorted(np.unique(labels[picked], return_counts=True)[1]) == [8, 9]
    np.testing.assert_array_equal(picked, balanced_subset(labels, 17, ("up", "down"), seed=3))
    with pytest.raises(ValueError):
        balanced_subset(labels, 30, ("up", "down"))
    acc = class_accuracies(np.array(["up", "up", "down", "down"]),
                           np.array(["up", "down", "down", "down"]), ("up", "down"))
    assert acc == {"overall": 0.75, "up": 0.5, "down": 1.0}


# ---------------------------------------------------------------------- models
@pytest.fixture(scope="module")
def analytic_model(analytic_set):
    vectors, labels = analytic_set
    lineless = np.full((4, vectors.shape[1]), np.nan)  # frames with no line: 3 none, 1 up
    features = LabelledFeatures(ProfileParams(profile_length=vectors.shape[1]),
                                np.concatenate([labels, ["none", "none", "none", "up"]]),
                                np.vstack([vectors, lineless]), np.zeros(154, bool))
    return fit_model(features, ("up", "down", "none"), seed=0, source={"test": "analytic"})


def test_model_round_trip(tmp_path, analytic_model, analytic_set):
    path = tmp_path / "model.skops"
    analytic_model.save(path)
    loaded = HoughProfileModel.load(path)
    assert loaded.params == analytic_model.params
    assert loaded.classes == ("up", "down", "none")
    assert loaded.none_share_without_line == pytest.approx(0.75)
    assert loaded.training["trained_per_class"] == {"up": 50, "down": 50, "none": 50}
    vectors, _ = analytic_set
    for name in CLASSIFIERS:
        np.testing.assert_array_equal(loaded.classifiers[name].predict_proba(vectors),
                                      analytic_model.classifiers[name].predict_proba(vectors))


def test_training_is_reproducible(analytic_set, analytic_model):
    """The same features and seed give the same classifiers (the shipped models' claim)."""
    vectors, labels = analytic_set
    features = LabelledFeatures(analytic_model.params, labels, vectors,
                                np.zeros(len(labels), bool))
    again = fit_model(features, ("up", "down", "none"), ("mlp", "svm"), seed=0)
    for name in ("mlp", "svm"):
        np.testing.assert_array_equal(again.classifiers[name].predict_proba(vectors),
                                      analytic_model.classifiers[name].predict_proba(vectors))


def test_model_loading_refuses_bad_files(tmp_path):
    import os

    import skops.io as sio

    missing = tmp_path / "missing.skops"
    with pytest.raises(InputError, match="no such model file"):
        HoughProfileModel.load(missing)
    garbage = tmp_path / "garbage.skops"
    garbage.write_bytes(b"\x80\x04not a zip at all")
    with pytest.raises(InputError, match="not a skops model file"):
        HoughProfileModel.load(garbage)
    untrusted = tmp_path / "untrusted.skops"
    sio.dump({"format": "stairsense.hough-profile/1", "run": os.system}, untrusted)
    with pytest.raises(InputError, match="not trusted: .*system"):
        HoughProfileModel.load(untrusted)
    broken = tmp_path / "broken.skops"
    sio.dump({"format": "stairsense.hough-profile/1", "classes": ["up"]}, broken)
    with pytest.raises(InputError, match="broken .* model"):
        HoughProfileModel.load(broken)
    other = tmp_path / "other.skops"
    sio.dump({"format": "something-else"}, other)
    with pytest.raises(InputError, match="not a stairsense.hough-profile/1 model"):
        HoughProfileModel.load(other)


# ---------------------------------------------------------------------- the detector
def saved_variant(model: HoughProfileModel, path, feature_line: str):
    """``path``, where ``model`` is saved with its profile taken on ``feature_line``."""
    dataclasses.replace(model, params=dataclasses.replace(
        model.params, feature_line=feature_line)).save(path)
    return path


def test_no_line_and_no_colour_give_none(tmp_path, analytic_model):
    path = saved_variant(analytic_model, tmp_path / "model.skops", "longest")
    detector = HoughProfileDetector(path)
    grey = np.full((H, W, 3), 90, np.uint8)  # a dark, textureless scene: no edge at all
    report = detector.detect(Frame(depth_m=ramp_depth(), intrinsics=CAMERA, color=grey))
    assert report.label == "none" and report.stairs is None
    assert report.confidence == pytest.approx(0.75)
    assert "no step-edge line" in report.extra["reason"]
    blind = detector.detect(Frame(depth_m=ramp_depth(), intrinsics=CAMERA))
    assert blind.label == "none" and blind.confidence is None
    assert "no colour" in blind.extra["reason"]
    centre = HoughProfileDetector(saved_variant(analytic_model, tmp_path / "c.skops", "center"))
    assert centre.detect(Frame(depth_m=ramp_depth(), intrinsics=CAMERA)).extra.get(
        "reason") is None  # the centre column needs no colour
    cloud = detector.detect(Frame(points_m=np.ones((10, 3), np.float32)))
    assert cloud.label == "none" and "point cloud" in cloud.extra["reason"]
    with pytest.raises(ValueError, match="no classifier 'tree'"):
        HoughProfileDetector(path, classifier="tree")


@pytest.mark.parametrize("feature_line", FEATURE_LINES)
def test_detector_reports_direction_and_confidence(tmp_path, analytic_model, feature_line):
    path = saved_variant(analytic_model, tmp_path / "model.skops", feature_line)
    gray = banded_image(92.0)
    frame = Frame(depth_m=ramp_depth(), intrinsics=CAMERA,
                  color=np.repeat(gray[..., None], 3, axis=2), source="bands")
    stages = {"profile", "classify", "total"} | ({"lines"} if feature_line != "center" else set())
    for classifier in CLASSIFIERS:
        report = HoughProfileDetector(path, classifier=classifier).detect(frame)
        assert report.label in ("up", "down", "none")
        assert 0.0 <= report.confidence <= 1.0
        if report.label != "none":
            assert report.stairs.direction == report.label
            assert report.stairs.num_steps is None
        assert set(report.timing_ms) == stages
        assert report.extra["classifier"] == classifier


def test_detector_labels_analytic_stairs_down_the_centre_column(tmp_path, analytic_model):
    """Depth images whose centre column is an analytic profile (5 rows a sample, so the
    detector's 96 bins are the profile): the label of the stairs seen."""
    path = saved_variant(analytic_model, tmp_path / "c.skops", "center")
    rng = np.random.default_rng(12)
    for classifier in ("mlp", "svm"):
        detector = HoughProfileDetector(path, classifier=classifier)
        right = 0
        for label in ["up", "down", "none"] * 4:
            rows = np.repeat(analytic_profile(label, rng)[::-1], H // 96).astype(np.float32)
            depth = np.broadcast_to(rows[:, None], (H, W)).copy()
            right += detector.detect(Frame(depth_m=depth, intrinsics=CAMERA)).label == label
        assert right >= 11, (classifier, right)  # of 12


def test_shipped_model_is_reproducible_provenance():
    """The shipped model names the simulator data set it was trained on (README command)."""
    model = HoughProfileModel.load(shipped_model_path(SHIPPED_MODEL))
    source = model.training["source"]
    assert source["generator"] == "stairsense.sim" and source["preset"] == "mixed"
    assert source["seed"] == 4
    assert model.classes == ("up", "down", "none")
    assert set(model.classifiers) == set(CLASSIFIERS)
    assert get_detector("hough-profile").model_.params == model.params


# ---------------------------------------------------------------------- command line
@pytest.fixture(scope="module")
def stairs_dataset(tmp_path_factory):
    """24 simulated 640x480 frames of up and down flights (seed 5)."""
    from stairsense.sim.dataset import write_dataset

    out = tmp_path_factory.mktemp("hough") / "stairs"
    write_dataset(out, 24, seed=5, preset="stairs", camera="d435-640x480", progress=False)
    return out


def test_train_and_detect_from_the_command_line(tmp_path, stairs_dataset, validator, capsys):
    out = tmp_path / "hp.skops"
    assert main(["train", "hough-profile", "--data", str(stairs_dataset), "--out", str(out),
                 "--classes", "up,down", "--classifiers", "gaussian-nb,mlp",
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "wrote" in printed and "| up" in printed
    model = HoughProfileModel.load(out)
    assert model.classes == ("up", "down") and set(model.classifiers) == {"gaussian-nb", "mlp"}

    depths = sorted(str(p) for p in stairs_dataset.glob("*.depth.png"))[:6]
    for model in ([], ["--model", str(out)]):
        assert main(["detect", "--method", "hough-profile", *model, *depths]) == 0
        reports = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
        assert len(reports) == len(depths)
        for report in reports:
            validator.validate(report)
            assert report["method"] == "hough-profile"
            assert report["model"] == ("hp.skops" if model else "hough_profile.skops")
            if model and "reason" not in report:
                assert report["label"] in ("up", "down")  # the 2-class model never says none

    assert main(["eval", "--data", str(stairs_dataset), "--methods", "geometric,hough-profile",
                 "--model", str(out), "--no-progress"]) == 0
    assert "| up/down accuracy (truth up or down)" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["train", "hough-profile", "--data", "/nonexistent", "--out", "m.skops"], "no such folder"),
    (["detect", "--method", "geometric", "--model", "m.skops", "x.png"], "take no model file"),
    (["detect", "--method", "hough-profile", "--model", "/nonexistent.skops", "x.png"],
     "no such model file"),
    (["train", "hough-profile", "--data", ".", "--out", "m.skops", "--classifiers", "tree"],
     "unknown classifier"),
    (["train"], "METHOD"),
])
def test_train_bad_input(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------------- real recordings
KINECT = CameraIntrinsics(512, 424, 365.3, 365.3, 254.7, 208.6, 0.001)


def test_real_kinect_staircase_is_up(shared_dir):
    """Zhao et al.'s mock-up staircase seen whole from 1.5 m (depth only: the shipped
    centre-column profile needs no colour)."""
    from stairsense.io import read_depth

    path = shared_dir / "realdata/Shiaoming__stair-perception/samples/0001_depth.png"
    report = get_detector("hough-profile").detect(
        Frame(depth_m=read_depth(path, KINECT), intrinsics=KINECT))
    assert report.label == "up" and report.confidence > 0.5


def test_real_pcl_grabber_frames_are_none(shared_dir):
    """PCL's office grabber sequence (organized clouds with colour): no stairs."""
    from stairsense.io import load_frame

    paths = sorted((shared_dir / "realdata/PointCloudLibrary__pcl/test/grabber_sequences/pcd")
                   .glob("*.pcd"))
    assert len(paths) == 3
    for name in ("hough-profile", "hough-profile-paper"):
        detector = get_detector(name)
        for path in paths:
            assert detector.detect(load_frame(path)).label == "none", (name, path)


def test_train_refuses_a_missing_model_folder_before_training(sim_dataset, capsys):
    assert main(["train", "hough-profile", "--data", str(sim_dataset), "--out",
                 "/nonexistent/m.skops", "--no-progress"]) == 2
    assert "/nonexistent: the model's folder does not exist" in capsys.readouterr().err
