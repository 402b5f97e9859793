"""The pointnet method: pre-processing invariants, the network's permutation invariance,
a tiny seeded training run on analytic stair clouds, ONNX parity and safe loading."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stairsense.cli import main
from stairsense.errors import InputError
from stairsense.geometry import voxel_downsample
from stairsense.geometry.frames import gravity_from_rotation, rotation_from_pitch_roll
from stairsense.methods import get_detector
from stairsense.methods.base import shipped_model_path
from stairsense.methods.pointnet import (
    CLASSES,
    SHIPPED_MODEL,
    CloudParams,
    PointNetDetector,
    PointNetModel,
    front_region,
    normalize_cloud,
    prepare_cloud,
    sample_fixed,
    voxel_cloud,
)
from stairsense.train.pointnet import Augmentation, VoxelClouds, batch_clouds, stratified_split
from stairsense.types import CameraIntrinsics, Frame

pytest.importorskip("onnxruntime")

CAMERA = CameraIntrinsics(160, 120, 100.0, 100.0, 79.5, 59.5, 0.001)


# ---------------------------------------------------------------------- pre-processing
def test_voxel_downsample_gives_the_centroid_of_each_voxel():
    points = np.array([[0.01, 0.01, 0.01], [0.03, 0.03, 0.01],  # voxel (0, 0, 0)
                       [0.12, 0.01, 0.01],                      # voxel (2, 0, 0)
                       [-0.01, 0.02, 0.04], [-0.03, 0.04, 0.02]])  # voxel (-1, 0, 0)
    voxels = voxel_downsample(points, 0.05)
    np.testing.assert_allclose(voxels, [[-0.02, 0.03, 0.03], [0.02, 0.02, 0.01],
                                        [0.12, 0.01, 0.01]], atol=1e-6)
    assert voxel_downsample(np.empty((0, 3)), 0.05).shape == (0, 3)


def test_voxel_downsample_leaves_one_point_per_occupied_voxel():
    rng = np.random.default_rng(1)
    points = rng.uniform(0.0, 1.0, (20000, 3))
    voxels = voxel_downsample(points, 0.25)
    assert len(voxels) == 64  # a dense cube of 4 x 4 x 4 voxels
    cells = np.floor(voxels / 0.25).astype(int)
    assert len(np.unique(cells, axis=0)) == 64  # each centroid lies in its own voxel
    np.testing.assert_allclose(np.sort(voxels[:, 0]), np.repeat([0.125, 0.375, 0.625, 0.875], 16),
                               atol=0.01)


def test_normalized_cloud_is_centred_in_the_unit_ball():
    rng = np.random.default_rng(2)
    cloud = normalize_cloud(rng.normal([3.0, -1.0, 7.0], [2.0, 0.5, 1.0], (500, 3)))
    np.testing.assert_allclose(cloud.mean(axis=0), 0.0, atol=1e-6)
    radius = np.linalg.norm(cloud, axis=1)
    assert radius.max() == pytest.approx(1.0, abs=1e-6)
    assert normalize_cloud(np.ones((4, 3))).tolist() == [[0.0] * 3] * 4
    with pytest.raises(ValueError, match="empty"):
        normalize_cloud(np.empty((0, 3)))


def test_sample_fixed_size_with_and_without_repeats():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(50, 3))
    fewer = sample_fixed(points, 20, rng)
    assert fewer.shape == (20, 3) and len(np.unique(fewer, axis=0)) == 20
    more = sample_fixed(points, 80, rng)
    assert more.shape == (80, 3)
    assert len(np.unique(more, axis=0)) == 50  # every point, and repeats of them
    with pytest.raises(ValueError, match="empty"):
        sample_fixed(np.empty((0, 3)), 10, rng)


def test_front_region_in_camera_and_levelled_axes():
    points = np.array([[0.0, 0.0, 0.1], [0.5, 0.3, 2.0], [1.5, 0.0, 2.0], [0.0, 0.0, 4.5],
                       [-0.9, 1.0, 3.9]], np.float32)
    params = CloudParams(forward_range_m=(0.2, 4.0), half_width_m=1.0)
    np.testing.assert_array_equal(front_region(points, params), points[[1, 4]])
    level = rotation_from_pitch_roll(0.0)  # a level camera: ahead is camera z, aside x
    levelled = front_region(points, params, level)
    np.testing.assert_allclose(levelled, points[[1, 4]] @ level.T)
    np.testing.assert_allclose(levelled[:, 2], -points[[1, 4], 1])  # z is up


# ---------------------------------------------------------------------- analytic scenes
def analytic_points(label: str, rng: np.random.Generator, n: int = 1500) -> np.ndarray:
    """(n, 3) camera-frame points of a random flight up or down ahead of a pitched,
    yawed camera, or (``none``) of a floor with a box or a ramp; 1 cm noise."""
    height, pitch, yaw = rng.uniform(0.8, 1.5), rng.uniform(25, 45), rng.uniform(-25, 25)
    rise, run, start = rng.uniform(0.13, 0.2), rng.uniform(0.25, 0.35), rng.uniform(0.6, 1.2)
    x = rng.uniform(0.3, 3.8, n)
    y = rng.uniform(-0.9, 0.9, n)
    k = np.floor((x - start) / run) + 1  # step index under x (0 or less: the floor)
    if label == "up":
        z = np.maximum(k, 0) * rise
        riser = rng.random(n) < 0.4  # points on the risers, in front of each tread
        z = np.where(riser & (k > 0), z - rng.uniform(0, rise, n), z)
        x = np.where(riser & (k > 0), start + (k - 1) * run, x)
    elif label == "down":
        z = -np.maximum(k, 0) * rise
        x = np.where(k > 0, x + (k - 1) * 0.1, x)  # farther treads show less
    else:
        slope = rng.uniform(0.0, 0.2) if rng.random() < 0.5 else 0.0
        z = np.maximum(x - start, 0) * slope
        box = (x > start) & (x < start + 0.5) & (np.abs(y) < 0.3) & (slope == 0)
        z = np.where(box, 0.45, z)
    floor = np.stack([x, y, z], axis=1) + rng.normal(0.0, 0.01, (n, 3))
    c, s = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
    floor[:, :2] = floor[:, :2] @ np.array([[c, -s], [s, c]]).T
    rotation = rotation_from_pitch_roll(pitch)
    camera = (floor - [0.0, 0.0, height]) @ rotation  # rows: R^T (p - t)
    return camera.astype(np.float32), gravity_from_rotation(rotation)


def analytic_clouds(count: int, seed: int, params: CloudParams) -> VoxelClouds:
    rng = np.random.default_rng(seed)
    clouds, ups, labels = [], [], []
    for i in range(count):
        label = CLASSES[i % 3]
        points, gravity = analytic_points(label, rng)
        prepared = voxel_cloud(Frame(points_m=points, gravity=gravity), params)
        clouds.append(prepared.points)
        ups.append(-gravity)
        labels.append(label)
    return VoxelClouds(params, clouds, np.array(ups, np.float32), np.array(labels))


def test_prepare_cloud_gives_a_fixed_size_cloud_in_the_unit_ball():
    rng = np.random.default_rng(4)
    points, gravity = analytic_points("up", rng)
    for level in (False, True):
        params = CloudParams(points=256, level=level)
        prepared = prepare_cloud(Frame(points_m=points, gravity=gravity), params,
                                 np.random.default_rng(0))
        assert prepared.points.shape == (256, 3) and prepared.points.dtype == np.float32
        np.testing.assert_allclose(prepared.points.mean(axis=0), 0.0, atol=0.2)
        assert np.linalg.norm(prepared.points, axis=1).max() <= 1.0 + 1e-6
        assert prepared.gravity == ("imu" if level else None)
        assert prepared.voxels > 256
    levelled = voxel_cloud(Frame(points_m=points, gravity=gravity), CloudParams(level=True)).points
    # levelled by gravity: the floor ahead of the flight lies flat at one height
    floor = levelled[levelled[:, 0] < 0.5]
    assert np.ptp(np.percentile(floor[:, 2], [10, 90])) < 0.05


def test_levelled_cloud_of_a_depth_image_stays_level_with_its_imu_6_deg_off():
    """Benchmark frame 14 (seed 2026), a bare floor seen from 0.91 m: levelled with its
    IMU 6 deg off (an accelerometer read in motion), the floor's points within 3 m still
    lie within 5 cm of one height (10th to 90th percentile), as with the IMU as it is:
    the IMU's gravity is refined by the floor's plane. Tilted by 6 deg they would spread
    over 20 cm."""
    from stairsense.eval.perturb import with_gravity_error
    from stairsense.sim import generate

    sim = generate.render_frame(2026, 14, "mixed")
    assert sim.truth.extra["truth"]["family"] == "floor"
    off = with_gravity_error(sim.frame, 6.0, np.random.default_rng(1))
    for frame in (sim.frame, off):
        cloud = voxel_cloud(frame, CloudParams(level=True)).points
        near = cloud[np.hypot(cloud[:, 0], cloud[:, 1]) < 3.0]
        assert len(near) > 200
        assert np.ptp(np.percentile(near[:, 2], [10, 90])) < 0.05


def test_too_few_points_or_no_gravity_give_none_not_an_error(tmp_path):
    model_path = shipped_model_path(SHIPPED_MODEL)
    detector = PointNetDetector(model_path)
    sparse = Frame(points_m=np.array([[0.0, 0.0, 1.0], [0.1, 0.0, 1.0]], np.float32))
    report = detector.detect(sparse)
    assert report.label == "none" and report.confidence is None
    assert "fewer than the 32 required" in report.extra["reason"]
    behind = Frame(points_m=np.random.default_rng(5).normal(0, 1, (500, 3)).astype(np.float32)
                   * [1, 1, 0] - [0, 0, 1])  # all behind the camera
    assert "0 occupied voxels" in detector.detect(behind).extra["reason"]
    points, _ = analytic_points("up", np.random.default_rng(6))
    levelled = get_detector("pointnet-levelled").detect(Frame(points_m=points))
    assert levelled.label == "none" and "no gravity" in levelled.extra["reason"]


# ---------------------------------------------------------------------- network
torch = pytest.importorskip("torch")


@pytest.fixture(scope="module")
def tiny_training():
    """A tiny seeded training run: 300 analytic clouds of 128 points, a narrow network."""
    from stairsense.train.pointnet import TrainingParams
    from stairsense.train.pointnet_torch import train_pointnet

    torch.set_num_threads(1)
    params = CloudParams(points=128, voxel_size_m=0.08)
    data = analytic_clouds(300, seed=7, params=params)
    training = TrainingParams(epochs=14, batch_size=16, width=0.125, patience=14,
                              lr_step_epochs=5)
    return params, data, train_pointnet(data, training, seed=0)


def test_tiny_training_beats_chance_clearly(tiny_training):
    from stairsense.train.pointnet_torch import evaluate_logits

    params, _, result = tiny_training
    test = analytic_clouds(90, seed=8, params=params)
    logits = evaluate_logits(result.net, test, np.arange(90), 32, seed=0)
    accuracy = np.mean(logits.argmax(axis=1) == [CLASSES.index(c) for c in test.labels])
    assert accuracy > 0.7, accuracy  # chance: 1/3
    assert result.history[-1]["loss"] < result.history[0]["loss"]
    assert 1 <= result.best_epoch <= len(result.history)
    assert result.temperature > 0


def test_training_is_reproducible(tiny_training):
    from stairsense.train.pointnet import TrainingParams
    from stairsense.train.pointnet_torch import train_pointnet

    _, data, _ = tiny_training
    again = train_pointnet(data, TrainingParams(epochs=2, batch_size=16, width=0.125), seed=0)
    once = train_pointnet(data, TrainingParams(epochs=2, batch_size=16, width=0.125), seed=0)
    assert again.history == once.history


def test_moving_average_of_the_weights_is_what_is_validated_and_kept(tiny_training):
    """With ``ema_decay`` (and the cosine schedule) the training itself is the same, but
    the network returned is the averaged one that scored best on the validation split,
    and it learns."""
    from dataclasses import replace

    from stairsense.train.pointnet import TrainingParams
    from stairsense.train.pointnet_torch import evaluate_logits, train_pointnet

    params, data, _ = tiny_training
    raw = TrainingParams(epochs=10, batch_size=16, width=0.125, patience=10,
                         lr_schedule="cosine")
    result = train_pointnet(data, replace(raw, ema_decay=0.95), seed=0)
    as_trained = train_pointnet(data, raw, seed=0)
    assert [r["loss"] for r in result.history] == [r["loss"] for r in as_trained.history]
    best = result.history[result.best_epoch - 1]["val_accuracy"]
    assert result.validation["accuracy"] == pytest.approx(best)
    assert not torch.equal(result.net.head[-1].weight, as_trained.net.head[-1].weight)
    test = analytic_clouds(90, seed=8, params=params)
    logits = evaluate_logits(result.net, test, np.arange(90), 32, seed=0)
    assert np.mean(logits.argmax(axis=1) == [CLASSES.index(c) for c in test.labels]) > 0.7


def test_training_settings_are_checked():
    from stairsense.train.pointnet import TrainingParams

    with pytest.raises(ValueError, match="lr_schedule must be one of step, cosine"):
        TrainingParams(lr_schedule="linear")
    with pytest.raises(ValueError, match="ema_decay must be in"):
        TrainingParams(ema_decay=1.0)


def test_onnx_export_matches_torch_and_is_permutation_invariant(tmp_path, tiny_training):
    from stairsense.train.pointnet_torch import export_onnx

    params, data, result = tiny_training
    path = tmp_path / "tiny.onnx"
    export_onnx(result.net, params, path, result.temperature, {"test": "analytic"})
    model = PointNetModel.load(path)
    assert model.params == params and model.classes == CLASSES
    assert model.temperature == pytest.approx(result.temperature)
    assert model.training == {"test": "analytic"}
    clouds = batch_clouds(data, np.arange(5), np.random.default_rng(9), None)
    with torch.no_grad():
        expected = result.net(torch.from_numpy(clouds))[0].numpy()
    np.testing.assert_allclose(model.logits(clouds), expected, rtol=1e-4, atol=1e-4)
    shuffled = clouds[:, np.random.default_rng(10).permutation(params.points)]
    np.testing.assert_allclose(model.logits(shuffled), model.logits(clouds), atol=1e-5)


def test_augmentation_keeps_up_and_size():
    params = CloudParams(points=64)
    rng = np.random.default_rng(11)
    points = rng.normal(size=(200, 3)).astype(np.float32)
    data = VoxelClouds(params, [points], np.array([[0.0, 0.0, 1.0]], np.float32),
                       np.array(["up"]))
    plain = batch_clouds(data, np.array([0]), np.random.default_rng(1), None)
    turned = batch_clouds(data, np.array([0]), np.random.default_rng(1),
                          Augmentation(scale_range=(1.0, 1.0), jitter_sigma=0.0,
                                       max_dropout=0.0))
    assert turned.shape == (1, 64, 3)
    np.testing.assert_allclose(turned[0, :, 2], plain[0, :, 2], atol=1e-5)  # about z only
    np.testing.assert_allclose(np.linalg.norm(turned[0], axis=1),
                               np.linalg.norm(plain[0], axis=1), atol=1e-5)


def test_stratified_split_keeps_each_label():
    labels = np.array(["up"] * 30 + ["down"] * 10 + ["none"] * 2)
    train, val = stratified_split(labels, 0.2, seed=0)
    assert sorted(np.concatenate([train, val]).tolist()) == list(range(42))
    assert [int((labels[val] == c).sum()) for c in ("up", "down", "none")] == [6, 2, 1]


# ---------------------------------------------------------------------- model files
def test_model_loading_refuses_bad_files(tmp_path):
    onnx = pytest.importorskip("onnx")
    with pytest.raises(InputError, match="no such model file"):
        PointNetModel.load(tmp_path / "missing.onnx")
    garbage = tmp_path / "garbage.onnx"
    garbage.write_bytes(b"\x80\x04not a protobuf")
    with pytest.raises(InputError, match="not a usable ONNX model"):
        PointNetModel.load(garbage)
    graph = onnx.helper.make_graph(
        [onnx.helper.make_node("Identity", ["points"], ["logits"])], "g",
        [onnx.helper.make_tensor_value_info("points", onnx.TensorProto.FLOAT, [1, 3])],
        [onnx.helper.make_tensor_value_info("logits", onnx.TensorProto.FLOAT, [1, 3])])
    # A released opset and IR version that onnxruntime runs: make_model's defaults follow
    # the onnx package, whose newest opset onnxruntime may not support yet.
    def make_model(graph):
        return onnx.helper.make_model(graph, opset_imports=[onnx.helper.make_opsetid("", 17)],
                                      ir_version=8)

    plain = tmp_path / "plain.onnx"
    onnx.save(make_model(graph), plain)
    with pytest.raises(InputError, match="metadata lacks 'stairsense'"):
        PointNetModel.load(plain)
    proto = make_model(graph)
    entry = proto.metadata_props.add()
    entry.key, entry.value = "stairsense", PointNetModel.metadata(CloudParams(), CLASSES, 1.0, {})
    wrong_shape = tmp_path / "shape.onnx"
    onnx.save(proto, wrong_shape)
    with pytest.raises(InputError, match=r"does not take 'points' of \(batch, 512, 3\)"):
        PointNetModel.load(wrong_shape)
    entry.value = json.dumps({"format": "stairsense.pointnet/1", "params": {"points": -1}})
    broken = tmp_path / "broken.onnx"
    onnx.save(proto, broken)
    with pytest.raises(InputError, match="broken stairsense.pointnet/1 model"):
        PointNetModel.load(broken)


def test_shipped_models_name_their_training_data():
    for name in ("pointnet", "pointnet-levelled"):
        detector = get_detector(name)
        training = detector.model_.training
        assert training["source"]["generator"] == "stairsense.sim"
        assert training["source"]["preset"] == "mixed" and training["source"]["seed"] == 4
        assert detector.model_.params.level == (name == "pointnet-levelled")
        assert detector.model_.classes == CLASSES


# ---------------------------------------------------------------------- on frames
@pytest.fixture(scope="module")
def mixed_dataset(tmp_path_factory):
    """30 simulated 640x480 frames of every scene family (seed 11), with their truth."""
    from stairsense.sim.dataset import write_dataset

    out = tmp_path_factory.mktemp("pointnet") / "mixed"
    write_dataset(out, 30, seed=11, preset="mixed", camera="d435-640x480", progress=False)
    return out


def test_shipped_models_on_simulated_frames(mixed_dataset, validator, capsys):
    """Both shipped models on frames they never saw, as depth images and as clouds (as
    from a PLY file); on the benchmark set they reach 87-89 % (README)."""
    from stairsense.eval.dataset import find_samples, load_sample

    samples = find_samples(mixed_dataset)
    truths = [load_sample(s, i)[1].label for i, s in enumerate(samples)]
    assert main(["detect", "--method", "pointnet", *(str(s.depth_path) for s in samples)]) == 0
    reports = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    for report in reports:
        validator.validate(report)
        assert report["method"] == "pointnet" and report["model"] == "pointnet.onnx"
        assert set(report["probabilities"]) == set(CLASSES)
        assert report["confidence"] == pytest.approx(max(report["probabilities"].values()),
                                                     abs=1e-4)  # the label's probability
    assert np.mean([r["label"] == t for r, t in zip(reports, truths)]) >= 0.8
    for name in ("pointnet", "pointnet-levelled"):
        detector = get_detector(name)
        right = []
        for index, sample in enumerate(samples):
            frame, truth = load_sample(sample, index)
            right.append(detector.detect(_cloud_of(frame)).label == truth.label)
        assert np.mean(right) >= 0.8, name
    # without an IMU the levelled variant estimates gravity from the floor's normals
    stairs = next(i for i, t in enumerate(truths) if t != "none")
    frame, _ = load_sample(samples[stairs], stairs)
    frame.gravity = None
    report = get_detector("pointnet-levelled").detect(frame)
    assert report.extra["gravity"] == "estimated" and report.label in CLASSES


def _cloud_of(frame: Frame) -> Frame:
    """The frame as an unorganized cloud of its valid points (as from a PLY file)."""
    from stairsense.geometry.pointcloud import depth_to_points

    points = depth_to_points(frame.depth_m, frame.intrinsics).reshape(-1, 3)
    return Frame(points_m=points[np.isfinite(points[:, 2])], gravity=frame.gravity)


def test_train_command_writes_a_model_that_detects(tmp_path, sim_dataset, capsys):
    out = tmp_path / "pn.onnx"
    assert main(["train", "pointnet", "--data", str(sim_dataset), "--out", str(out),
                 "--points", "64", "--width", "0.125", "--epochs", "2", "--batch", "2",
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "trained 2 epochs" in printed and f"wrote {out}" in printed
    model = PointNetModel.load(out)
    assert model.params.points == 64
    assert model.training["source"]["seed"] == 4 and model.training["training"]["width"] == 0.125
    depth = str(min(sim_dataset.glob("*.depth.png")))
    assert main(["detect", "--method", "pointnet", "--model", str(out), depth]) == 0
    assert json.loads(capsys.readouterr().out)["model"] == "pn.onnx"


def test_one_model_file_for_one_learned_method(sim_dataset, capsys):
    """``--model`` with two learned methods would hand one file to both: refused."""
    assert main(["eval", "--data", str(sim_dataset), "--methods", "hough-profile,pointnet",
                 "--model", str(shipped_model_path(SHIPPED_MODEL)), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "hough-profile, pointnet each take a model file" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, message", [
    (["detect", "--method", "pointnet", "--model", "/nonexistent.onnx", "x.png"],
     "no such model file"),
    (["train", "pointnet", "--data", ".", "--out", "m.onnx", "--voxel-size", "-1"],
     "must be positive"),
    (["train", "pointnet", "--data", ".", "--out", "m.onnx", "--points", "3"], "at least 8"),
    (["train", "pointnet", "--data", ".", "--out", "m.onnx", "--ema", "1"], "in [0, 1)"),
    (["train", "pointnet", "--data", ".", "--out", "m.onnx", "--schedule", "linear"],
     "invalid choice"),
])
def test_bad_input(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------------- real recordings
def test_real_staircases_and_scenes(shared_dir):
    """Real clouds and depth images: the moatazelmasry2 close-up of two steps ascending
    away (camera-frame PCDs), Zhao et al.'s Kinect staircase (depth PNG) and three of
    PCL's scenes without stairs (its other four are false alarms: see the README)."""
    from stairsense.io import load_frame, read_depth

    detector = get_detector("pointnet")
    root = shared_dir / "realdata"
    for path in sorted((root / "moatazelmasry2__stair_perception/pcds").glob("*.pcd")):
        assert detector.detect(load_frame(path)).label == "up", path
    kinect = CameraIntrinsics(512, 424, 365.3, 365.3, 254.7, 208.6, 0.001)
    depth = read_depth(root / "Shiaoming__stair-perception/samples/0000_depth.png", kinect)
    assert detector.detect(Frame(depth_m=depth, intrinsics=kinect)).label == "up"
    for name in ("five_people.pcd", "milk_cartoon_all_small_clorox.pcd", "office1.pcd"):
        report = detector.detect(load_frame(root / "PointCloudLibrary__pcl/test" / name))
        assert report.label == "none", name
