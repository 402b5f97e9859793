"""Spinning-LiDAR clouds: organizing them into rings (analytic scans), the simulator's
scanner against analytic geometry, the geometric detector on scanned flights, and reading
a cloud in the LiDAR's own frame."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from stairsense.geometry import depth_to_points, voxel_downsample
from stairsense.geometry.frames import LIDAR_FROM_CAMERA
from stairsense.geometry.organized import ring_grid
from stairsense.io import PointCloud, load_frame, write_point_cloud
from stairsense.methods import GeometricDetector
from stairsense.types import CameraIntrinsics


def analytic_scan(rings=32, columns=720, elevation=(-15.0, 15.0), height_m=0.8,
                  wall_m=6.0, beam_origin_m=0.0, door_m=None) -> np.ndarray:
    """(rings, columns, 3) LiDAR-frame points of a level scanner ``height_m`` above a floor
    with a wall ``wall_m`` ahead (x) and none elsewhere (with ``door_m``, a panel that far
    ahead in front of it, 20 deg to either side), its beams leaving from a circle of radius
    ``beam_origin_m`` at their azimuths; NaN where a beam hits nothing."""
    e = np.radians(np.linspace(elevation[1], elevation[0], rings))[:, None]
    a = np.pi - 2 * np.pi * np.arange(columns)[None, :] / columns
    d = np.stack(np.broadcast_arrays(np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)),
                 axis=-1)
    origin = beam_origin_m * np.stack(np.broadcast_arrays(np.cos(a), np.sin(a), 0 * a), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = np.where(d[..., 2] < 0, -height_m / d[..., 2], np.inf)
        ahead = np.where((np.abs(a) < np.radians(20.0)) & (door_m is not None),
                         door_m or wall_m, wall_m)
        t_wall = np.where(d[..., 0] > 0, (ahead - origin[..., 0]) / d[..., 0], np.inf)
    t = np.minimum(t_floor, t_wall)
    return np.where(np.isfinite(t)[..., None], origin + d * t[..., None], np.nan)


def to_camera(points_lidar: np.ndarray) -> np.ndarray:
    return points_lidar @ LIDAR_FROM_CAMERA  # row vectors: the transpose's inverse


# Beams from the sensor's origin, and from a circle 15.8 mm out (Ouster's OS1): seen from
# the origin, a ring's elevations on a panel 1.2 m away and on the wall 8 m away then differ
# by up to 0.17 deg (the rings are 0.24 deg apart), splitting rings unless corrected.
@pytest.mark.parametrize("beam_origin_m", [0.0, 0.0158])
def test_ring_grid_recovers_the_rings_and_firings_of_a_shuffled_scan(beam_origin_m):
    scan = analytic_scan(rings=128, wall_m=8.0, door_m=1.2, beam_origin_m=beam_origin_m)
    cloud = to_camera(scan.reshape(-1, 3))
    cloud = cloud[np.isfinite(cloud).all(axis=1)]
    rng = np.random.default_rng(0)
    shuffled = cloud[rng.permutation(len(cloud))]
    # A duplicate return farther away in one firing's cell: the nearer one stays.
    duplicate = shuffled[0] * 1.5
    grid = ring_grid(np.vstack([shuffled, duplicate]))
    assert grid is not None
    # 128 rings; a column per firing 0.5 deg apart, within 60 deg either side.
    azimuths = np.degrees(np.arctan2(cloud[:, 0], cloud[:, 2]))
    forward = np.abs(azimuths) <= 60.0
    assert grid.shape == (128, len(np.unique(np.round(azimuths[forward], 3))), 3)
    assert 239 <= grid.shape[1] <= 241
    valid = np.isfinite(grid[..., 0])
    elevation = np.degrees(np.arctan2(-grid[..., 1],
                                      np.hypot(grid[..., 0], grid[..., 2]) - beam_origin_m))
    expected = np.linspace(15.0, -15.0, 128)
    for row in range(128):
        assert np.allclose(elevation[row][valid[row]], expected[row], atol=1e-3)
    azimuth = np.degrees(np.arctan2(grid[..., 0], grid[..., 2]))
    assert np.all(np.diff(np.nanmedian(np.where(valid, azimuth, np.nan), axis=0)) > 0)
    # Every forward return is in the grid, each in its own cell, the duplicate's nearer twin.
    assert valid.sum() == forward.sum()
    assert not np.any(np.all(np.isclose(grid, duplicate, atol=1e-6), axis=-1))


def test_ring_grid_refuses_clouds_without_rings():
    camera = CameraIntrinsics(640, 480, 385.0, 385.0, 319.5, 239.5)
    v = np.arange(480)[:, None]
    # A floor 1 m below a camera pitched 20 deg down: elevations run continuously.
    depth = np.broadcast_to(np.where(v > 100, 2.0 + 0.01 * v, 0.0), (480, 640)).astype(np.float32)
    cloud = depth_to_points(np.where(depth > 0, depth, np.nan), camera).reshape(-1, 3)
    cloud = cloud[np.isfinite(cloud).all(axis=1)]
    assert ring_grid(cloud) is None
    # Thinned to 2 cm voxels (as PCL pipelines do), its elevations leave gaps: no rings yet.
    assert ring_grid(voxel_downsample(cloud, 0.02)) is None
    # A scan turned out of the LiDAR's frame (5 deg of roll): its rings tilt across the view.
    c, s = np.cos(np.radians(5.0)), np.sin(np.radians(5.0))
    roll = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    tilted = analytic_scan().reshape(-1, 3) @ roll.T
    tilted = tilted[np.isfinite(tilted).all(axis=1)]
    assert ring_grid(to_camera(tilted)) is None


sim = pytest.importorskip("stairsense.sim.lidar", reason="the simulator needs the sim extra")


def test_scanned_floor_lies_at_the_scanners_height_within_the_range_noise():
    from stairsense.sim import generate
    from stairsense.sim.render import CameraPose, Renderer

    rng = np.random.default_rng(0)
    scene = generate.sample_scene(rng, "floor", generate.PRESETS["negatives"])
    model = sim.LIDARS["os1-64"]
    pose = CameraPose(position_m=np.array([0.0, 0.0, scene.camera_floor_z_m + 0.9]))
    points = sim.scan(Renderer(scene), pose, model, rng)
    assert points.shape == (64, 1024, 3)
    lidar = points.reshape(-1, 3) @ LIDAR_FROM_CAMERA.T
    hit = np.isfinite(lidar).all(axis=1)
    elevation = np.repeat(np.linspace(22.5, -22.5, 64), 1024)
    # Beams above the horizon see the sky; those 7 deg down or more meet the floor within
    # 7.4 m and return but for the 1 % dropped; the floor's returns lie 0.9 m down, the
    # range noise (1.5 cm) shrunk by the beam's sine.
    assert not hit[elevation > 0].any()
    assert hit[elevation < -7.0].mean() > 0.97
    floor = hit & (elevation < -3.0) & (np.linalg.norm(lidar, axis=1) < 8.0)
    residual = lidar[floor, 2] + 0.9
    sigma = model.range_sigma_m * np.abs(np.sin(np.radians(elevation[floor])))
    assert np.sqrt(np.mean((residual / sigma) ** 2)) == pytest.approx(1.0, abs=0.1)


@pytest.mark.parametrize("direction,lidar,height_m,distance_m,riser_m,tread_m,pitch_deg", [
    # A robot's OS1 0.7 m up sees a flight up 3 m ahead riser by riser.
    ("up", "os1-128", 0.7, 3.0, 0.17, 0.28, 1.0),
    # Looking down a flight takes the OS0's 45 deg below the horizon, and treads shallower
    # than the beams, or the nosings hide them (a drop-off alone has no riser)...
    ("down", "os0-128", 1.4, 2.5, 0.15, 0.30, 1.0),
    # ... or an OS1 pitched down (its cloud in its own, tilted frame: gravity is found).
    ("down", "os1-128", 1.0, 1.8, 0.15, 0.30, 20.0),
])
def test_scanned_flight_gives_its_direction_riser_and_first_step(direction, lidar, height_m,
                                                                  distance_m, riser_m, tread_m,
                                                                  pitch_deg):
    from stairsense.sim import scenes
    from stairsense.sim.render import CameraPose, Renderer

    rng = np.random.default_rng(7)
    params = scenes.StairParams(direction=direction, num_steps=6, riser_m=riser_m,
                                tread_m=tread_m, width_m=1.3, distance_m=distance_m,
                                heading_deg=10.0, nosing_m=0.02, closed_risers=True)
    scene = scenes.build_stairs(rng, params)
    pose = CameraPose(position_m=np.array([0.0, 0.0, scene.camera_floor_z_m + height_m]),
                      pitch_down_deg=pitch_deg, roll_deg=-0.5)
    frame, truth, _ = sim.scan_frame(scene, Renderer(scene), pose, sim.LIDARS[lidar], rng,
                                     "test", 0)
    assert not frame.is_organized
    report = GeometricDetector().detect(frame)
    assert report.label == truth.label == direction
    s, t = report.stairs, truth.stairs
    assert s.riser_height_m == pytest.approx(t.riser_height_m, abs=0.01)
    assert s.tread_depth_m == pytest.approx(t.tread_depth_m, abs=0.02)
    assert s.first_step.distance_m == pytest.approx(t.first_step.distance_m, abs=0.05)
    assert s.first_step.heading_deg == pytest.approx(t.first_step.heading_deg, abs=2.0)
    assert report.camera_height_m == pytest.approx(height_m, abs=0.02)
    assert 2 <= s.num_steps <= t.num_steps


def test_a_cloud_in_the_lidars_own_frame_is_read_with_cloud_frame_lidar(tmp_path):
    from stairsense.sim import generate

    frame = generate.render_frame(2026, 0, "mixed", sensor="os1-128").frame
    path = tmp_path / "scan.pcd"
    write_point_cloud(path, PointCloud(frame.points_m @ LIDAR_FROM_CAMERA.T.astype(np.float32)))
    read = load_frame(path, cloud_frame="lidar")
    assert np.allclose(read.points_m, frame.points_m, atol=1e-6)
    camera_frame = GeometricDetector().detect(frame)
    assert camera_frame.label == "up"

    def detect(*options):
        out = subprocess.run([sys.executable, "-m", "stairsense", "detect", str(path),
                              *options], capture_output=True, text=True, check=True)
        return json.loads(out.stdout)

    assert detect("--cloud-frame", "lidar")["label"] == "up"
    # Read as a camera-frame cloud, the LiDAR's z (up) is taken for depth: no stairs; info
    # says what the file looks like.
    assert detect()["label"] == "none"
    info = subprocess.run([sys.executable, "-m", "stairsense", "info", str(path)],
                          capture_output=True, text=True, check=True).stdout
    assert "a LiDAR's own frame (x forward, z up); read it with --cloud-frame lidar" in info
    bad = subprocess.run([sys.executable, "-m", "stairsense", "detect", str(path),
                          "--cloud-frame", "body"], capture_output=True, text=True,
                         check=False)
    assert bad.returncode == 2 and "invalid choice: 'body'" in bad.stderr


def test_sim_writes_and_eval_reads_a_lidar_data_set(tmp_path):
    from stairsense.eval.dataset import find_samples, load_sample

    out = tmp_path / "lidar"
    run = subprocess.run([sys.executable, "-m", "stairsense", "sim", "--out", str(out),
                          "--n", "3", "--seed", "2026", "--sensor", "os1-128"],
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert "files per frame: <stem>.pcd .truth.json" in run.stdout
    samples = find_samples(out)
    assert [s.depth_path.name for s in samples] == [f"mixed_{i:05d}.pcd" for i in range(3)]
    frame, truth = load_sample(samples[0], 0)
    assert not frame.is_organized and truth.label == "up"
    manifest = json.loads((out / "dataset.json").read_text())
    assert manifest["sensor"] == "os1-128" and manifest["camera"] is None
    refused = subprocess.run([sys.executable, "-m", "stairsense", "sim", "--out", str(out),
                              "--n", "1", "--sensor", "os1-128", "--camera", "d435-640x480"],
                             capture_output=True, text=True, check=False)
    assert refused.returncode == 2
    assert refused.stderr.strip().endswith("no walk preset, no --camera")


def test_flight_whose_foot_lies_under_the_lowest_beam_is_found_by_its_upper_treads():
    from stairsense.sim import scenes
    from stairsense.sim.render import CameraPose, Renderer

    rng = np.random.default_rng(3)
    params = scenes.StairParams(direction="up", num_steps=10, riser_m=0.18, tread_m=0.28,
                                width_m=1.4, distance_m=1.2, heading_deg=-5.0, nosing_m=0.02,
                                closed_risers=True)
    scene = scenes.build_stairs(rng, params)
    # An OS1 1.4 m up sees the floor from 3.4 m on: the first three treads lie under it.
    pose = CameraPose(position_m=np.array([0.0, 0.0, scene.camera_floor_z_m + 1.4]),
                      pitch_down_deg=0.5)
    frame, truth, _ = sim.scan_frame(scene, Renderer(scene), pose, sim.LIDARS["os1-128"], rng,
                                     "test", 0)
    report = GeometricDetector().detect(frame)
    assert report.label == truth.label == "up"
    s, t = report.stairs, truth.stairs
    assert s.riser_height_m == pytest.approx(0.18, abs=0.01)
    # The first edges are placed one run apart back from the first seen.
    assert s.first_step.distance_m == pytest.approx(t.first_step.distance_m, abs=0.1)
    assert s.num_steps >= 5


def test_scan_whose_steep_points_make_no_height_slice_is_none_not_an_error():
    from stairsense.methods.geometric import _edge_lines
    from stairsense.sim.generate import render_frame

    assert _edge_lines([]) is None
    # A floor scene's OS0 scan: too few steep points in every slice for the risers' heading.
    report = GeometricDetector().detect(render_frame(99, 43, "negatives", sensor="os0-128").frame)
    assert report.label == "none"
