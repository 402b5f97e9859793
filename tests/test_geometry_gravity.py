"""Gravity from the data (cameras without an IMU): the up direction among surface normals."""

import dataclasses

import numpy as np
import pytest

from stairsense.geometry.frames import gravity_from_rotation, rotation_from_pitch_roll
from stairsense.geometry.gravity import estimate_up, grid_up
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
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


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
