"""Gravity from the data (cameras without an IMU): the up direction among surface normals."""

import dataclasses

import numpy as np
import pytest

from stairsense.geometry.frames import gravity_from_rotation, rotation_from_pitch_roll
from stairsense.geometry.gravity import estimate_up, grid_up, imu_refined_up, plane_refined_up
from stairsense.geometry.organized import grid_points, grid_steps, smooth_along_rows
from stairsense.methods.geometric import GeometricDetector
from stairsense.sim import generate


def _families(pitch_down_deg: float, floor: int, risers: int, seed: int = 0) -> tuple:
    """Camera-frame unit normals of a floor family and of a riser family facing the camera
    (each scattered by about 3 deg), shuffled, and the true up, for a camera pitched down
    by ``pitch_down_deg``."""
    rotation = rotation_from_pitch_roll(pitch_down_deg)  # floor from camera
    up = -gravity_from_rotation(rotation)
    towards_camera = rotation.T @ np.array([-1.0, 0.0, 0.0])  # the floor frame's x: ahead
    rng = np.random.default_rng(seed)
    normals = np.vstack([np.repeat(up[None], floor, axis=0),
                         np.repeat(towards_camera[None], risers, axis=0)])
    normals += rng.normal(0.0, 0.05, normals.shape)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return rng.permutation(normals), up


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle between two directions, exact for near-parallel ones whatever their
    lengths (arccos of a dot product would give 0.02 deg between a float32-normalised
    vector and itself)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)))


@pytest.mark.parametrize("pitch_down_deg", [0.0, 25.0, 50.0])
def test_up_is_the_floor_family(pitch_down_deg):
    """Risers facing a camera pitched 0-50 deg down could not be its up: all plausible
    normals are the floor's."""
    normals, up = _families(pitch_down_deg, floor=3000, risers=1000)
    estimate, support = estimate_up(normals)
    assert _angle_deg(estimate, up) < 1.0
    assert support > 0.95


def test_risers_faced_by_a_camera_pitched_up_are_not_the_floor():
    """Pitched up 8 deg before a flight, the risers outnumber the floor and treads, and as
    "up" they would pitch the camera 82 deg down: the floor family is up."""
    normals, up = _families(-8.0, floor=1000, risers=2000)
    estimate, _ = estimate_up(normals)
    assert _angle_deg(estimate, up) < 1.0


def test_a_camera_looking_steeply_down_keeps_its_floor():
    """Pitched 76 deg down at the first step (as Zhao et al.'s Kinect frame 0000): the floor
    fills the view and the few riser normals, a near-level "up", do not take over."""
    normals, up = _families(76.0, floor=4000, risers=400)
    estimate, _ = estimate_up(normals)
    assert _angle_deg(estimate, up) < 1.0


@pytest.mark.parametrize("index", [406, 527])
def test_flight_up_from_a_camera_pitched_up_without_an_imu(index):
    """Benchmark frames (seed 2026) with the IMU left out: a camera pitched up 6-8 deg
    before a flight up sees more riser than floor; the flight is still up."""
    sim = generate.render_frame(2026, index, "mixed")
    frame = dataclasses.replace(sim.frame, gravity=None,
                                intrinsics=dataclasses.replace(sim.frame.intrinsics,
                                                               gravity=None))
    report = GeometricDetector().detect(frame)
    assert report.extra["gravity"] == "estimated"
    assert report.label == sim.truth.label == "up"
    assert report.camera_height_m == pytest.approx(sim.truth.camera_height_m, abs=0.05)


def test_grid_already_smoothed_gives_the_same_up():
    """The detector smooths the grid once for gravity and surfaces: a grid passed already
    row-smoothed (``smooth_px=1``) gives the up that smoothing inside gives, within 0.01
    deg, and that up is the true one within 2 deg."""
    sim = generate.render_frame(2026, 406, "mixed")
    frame = sim.frame
    grid = grid_points(frame.depth_m, frame.intrinsics,
                       *grid_steps(frame.depth_m.shape, 240, 212))
    inside = grid_up(grid, 5)
    outside = grid_up(smooth_along_rows(grid, 5), 1)
    assert _angle_deg(inside, outside) < 0.01
    assert _angle_deg(outside, -np.asarray(frame.gravity)) < 2.0


def _two_levels(pitch_down_deg: float, seed: int = 0, pull_deg: float = 5.0) -> tuple:
    """Camera-frame points of a floor 1.2 m below a camera pitched down by
    ``pitch_down_deg`` (1.5-6 m ahead, 3000 points, range noise growing as z^2 along the
    rays) and of a tread 0.1 m above it (2.5-3.5 m ahead, 1000 points), their normals
    pulled ``pull_deg`` towards the camera (as far normals are in twice a D435's noise),
    and the true up."""
    rotation = rotation_from_pitch_roll(pitch_down_deg)  # floor from camera
    up = -gravity_from_rotation(rotation)
    rng = np.random.default_rng(seed)
    floor = np.column_stack([rng.uniform(1.5, 6.0, 3000), rng.uniform(-1.5, 1.5, 3000),
                             np.full(3000, -1.2)])
    tread = np.column_stack([rng.uniform(2.5, 3.5, 1000), rng.uniform(-0.5, 0.5, 1000),
                             np.full(1000, -1.1)])
    points = np.vstack([floor, tread]) @ rotation  # floor frame to camera frame
    rays = points / np.linalg.norm(points, axis=1, keepdims=True)
    points += rays * rng.normal(0.0, 1.0, (len(points), 1)) * 0.002 * points[:, 2:] ** 2
    towards_camera = rotation.T @ np.array([-1.0, 0.0, 0.0])
    pulled = np.cos(np.radians(pull_deg)) * up + np.sin(np.radians(pull_deg)) * towards_camera
    normals = np.repeat(pulled[None], len(points), axis=0)
    return points, normals, up


@pytest.mark.parametrize("pitch_down_deg", [10.0, 35.0])
def test_plane_through_the_points_corrects_the_normals_pull(pitch_down_deg):
    """Normals pulled 5 deg off (beyond what the levels' tilt fit corrects): the plane
    fitted through the floor's points gives the true up within 0.3 deg, and the tread
    0.1 m above the floor is not fitted with it (that would tilt the plane)."""
    points, normals, up = _two_levels(pitch_down_deg)
    start = normals[0]
    assert _angle_deg(start, up) == pytest.approx(5.0, abs=0.01)
    assert _angle_deg(plane_refined_up(points, normals, start), up) < 0.3


def test_plane_refinement_keeps_up_without_enough_points():
    """Fewer than 50 points with normals near up: ``up`` is returned as it came."""
    points, normals, _ = _two_levels(20.0)
    start = normals[0]
    np.testing.assert_array_equal(plane_refined_up(points[:40], normals[:40], start), start)


def test_plane_refinement_keeps_up_within_the_normals_own_error():
    """Normals pulled 1 deg off, within their own error in a D435's noise (which the
    detector's tilt fit over its levels takes out): ``up`` is returned as it came."""
    points, normals, _ = _two_levels(20.0, pull_deg=1.0)
    start = normals[0]
    np.testing.assert_array_equal(plane_refined_up(points, normals, start), start)
    refined = plane_refined_up(points, normals, start, min_turn_deg=0.0)
    assert _angle_deg(refined, start) > 0.5


def test_gravity_in_twice_the_noise_from_the_floors_plane():
    """Benchmark scenes (seed 2026) in twice a D435's noise, without an IMU: in frame 229
    the mean of the floor's normals lay 6 deg off, the floor was measured 12 cm high
    (1.39 m below a camera 1.52 m up) and nothing was found down; in frame 280 a flight
    up had two of its four steps counted. Refined by the floor's plane, the camera height
    is right within 3 cm and the frame is down (229: the floor's drop-off 4.2 m ahead; the
    flight's first, 10 cm nosings 1.4 m ahead are still missed), and all four steps up are
    counted (280)."""
    sim = generate.render_frame(2026, 229, "mixed", sensor="d435-noisy")
    report = GeometricDetector().detect(sim.frame)
    assert report.extra["gravity"] == "estimated"
    assert report.camera_height_m == pytest.approx(sim.truth.camera_height_m, abs=0.03)
    assert report.label == sim.truth.label == "down"
    sim = generate.render_frame(2026, 280, "mixed", sensor="d435-noisy")
    report = GeometricDetector().detect(sim.frame)
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps == 4


def test_imu_gravity_off_by_6_deg_is_refined_by_the_floors_plane():
    """Benchmark frame 406 (seed 2026): its IMU turned 6 deg (as an accelerometer read in
    motion can be) is refined by the floor's plane to within 1 deg of the true gravity;
    the IMU as it is (about 1 deg off, under the 1.5 deg the plane needs to turn it) stays
    as it is."""
    from stairsense.eval.perturb import with_gravity_error

    sim = generate.render_frame(2026, 406, "mixed")
    grid = grid_points(sim.frame.depth_m, sim.frame.intrinsics,
                       *grid_steps(sim.frame.depth_m.shape, 240, 212))
    true_up = -np.asarray(sim.truth.extra["truth"]["gravity_true"])
    off = with_gravity_error(sim.frame, 6.0, np.random.default_rng(1)).gravity
    assert _angle_deg(-np.asarray(off), true_up) > 4.5
    assert _angle_deg(imu_refined_up(off, grid), true_up) < 1.0
    as_is = imu_refined_up(sim.frame.gravity, grid)
    assert _angle_deg(as_is, -np.asarray(sim.frame.gravity)) < 1e-9
