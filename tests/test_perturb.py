"""Perturbations for robustness checks (stairsense.eval.perturb) against analytic depth, and
the geometric detector on perturbed frames of a rendered flight."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from stairsense.eval import perturb
from stairsense.geometry import pixel_rays
from stairsense.io.realsense import post_processed
from stairsense.methods import GeometricDetector
from stairsense.sim import generate
from stairsense.types import CameraIntrinsics, Frame

K = CameraIntrinsics(width=160, height=120, fx=110.0, fy=100.0, cx=83.3, cy=57.6)


def floor_depth(k: CameraIntrinsics, gravity, height_m: float = 1.2) -> np.ndarray:
    """(H, W) z-depth of a floor ``height_m`` below a camera whose down is ``gravity``
    (camera frame), NaN where the ray misses it or meets it beyond 8 m."""
    down = pixel_rays(k).astype(float) @ np.asarray(gravity, float)
    z = np.where(down > 1e-6, height_m / np.maximum(down, 1e-6), np.nan)
    return np.where(z < 8.0, z, np.nan).astype(np.float32)


def pitched_down(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([0.0, np.cos(a), np.sin(a)])


def floor_frame(gravity) -> Frame:
    return Frame(depth_m=floor_depth(K, gravity), intrinsics=K.with_gravity(gravity))


def test_rolled_frame_is_the_floor_seen_by_the_rolled_camera():
    """A floor seen pitched 25 deg down, rolled 15 deg: the depth of the same floor seen
    with gravity turned by the roll (within the nearest pixel's change of depth), and
    the frame's gravity is that turned vector; rolled by 0 deg it is unchanged."""
    g = pitched_down(25.0)
    frame = floor_frame(g)
    assert np.array_equal(perturb.rolled(frame, 0.0).depth_m, frame.depth_m, equal_nan=True)
    out = perturb.rolled(frame, 15.0)
    a = np.radians(15.0)
    turned = np.array([np.cos(a) * g[0] + np.sin(a) * g[1], -np.sin(a) * g[0] + np.cos(a) * g[1],
                       g[2]])
    np.testing.assert_allclose(out.gravity, turned, atol=1e-9)
    expected = floor_depth(K, turned)
    both = np.isfinite(out.depth_m) & np.isfinite(expected)
    assert both.mean() > 0.5
    # Nearest-pixel lookups: a floor's depth changes by a few % from one pixel to the next.
    rel = np.abs(out.depth_m[both] - expected[both]) / expected[both]
    assert np.median(rel) < 0.01 and rel.max() < 0.08
    # The bottom corners' rays came from outside the old image (left of it, below it):
    # invalid there, though the turned camera sees the floor.
    assert np.isfinite(expected[-1, [0, -1]]).all() and np.isnan(out.depth_m[-1, [0, -1]]).all()


def test_mirrored_frame_is_the_mirrored_floor_and_mirrors_back():
    g = np.array([0.2, 0.9, 0.39]) / np.linalg.norm([0.2, 0.9, 0.39])
    frame = floor_frame(g)
    out = perturb.mirrored(frame)
    np.testing.assert_allclose(out.gravity, [-g[0], g[1], g[2]], atol=1e-12)
    assert out.intrinsics.cx == pytest.approx(K.width - 1 - K.cx)
    np.testing.assert_allclose(out.depth_m, floor_depth(out.intrinsics, out.gravity), rtol=1e-5)
    back = perturb.mirrored(out)
    assert np.array_equal(back.depth_m, frame.depth_m, equal_nan=True)
    assert back.intrinsics == frame.intrinsics


def test_decimation_through_librealsense_halves_the_camera_and_takes_block_medians():
    """librealsense's decimation filter (run by the SDK on a software device): the image
    and the focal lengths halve, and so does the principal point (the SDK's convention, a
    quarter of a pixel off the 2x2 blocks' centres). The depth is the floor's as seen
    through the blocks' centres, within 3 % (of four values the SDK takes the lower
    middle one: a nearer row's). A block with one valid pixel takes it, one with none
    stays invalid, one with three takes their median."""
    frame = floor_frame(pitched_down(30.0))
    out = perturb.PERTURBATIONS["decimation 2"](frame, np.random.default_rng(0))
    k = out.intrinsics
    assert (k.width, k.height) == (80, 60)
    assert (k.fx, k.fy, k.cx, k.cy) == pytest.approx((55.0, 50.0, K.cx / 2, K.cy / 2), abs=1e-4)
    centred = replace(k, cx=(K.cx + 0.5) / 2 - 0.5, cy=(K.cy + 0.5) / 2 - 0.5)
    expected = floor_depth(centred, out.gravity)
    both = np.isfinite(out.depth_m) & np.isfinite(expected)
    assert both.mean() > 0.5
    ratio = out.depth_m[both] / expected[both]
    assert 0.97 < ratio.min() and ratio.max() <= 1.0 + 1e-3
    depth = np.full((8, 8), np.nan, np.float32)
    depth[0, 1], depth[2:4, 2:4] = 3.0, [[1.0, 2.0], [4.0, np.nan]]
    small = Frame(depth_m=depth, intrinsics=CameraIntrinsics(8, 8, 5.0, 5.0, 3.5, 3.5))
    np.testing.assert_allclose(post_processed(small, ("decimation",)).depth_m[:2, :2],
                               [[3.0, np.nan], [np.nan, 2.0]], atol=1e-6)


def test_spatial_filter_smooths_a_surface_and_keeps_a_step():
    """librealsense's edge-preserving spatial filter (on disparity, as the RealSense Viewer
    runs it) before a D435-like camera: a noisy wall's depth residual shrinks by more than
    half, and a step from 2 to 2.5 m (2 px of disparity, over the filter's threshold)
    stays sharp: no pixel pulled more than 2 cm towards the other side."""
    rng = np.random.default_rng(5)
    depth = np.full((60, 80), 2.0, np.float32)
    depth[:, 40:] = 2.5
    noisy = depth + rng.normal(0.0, 0.004, depth.shape).astype(np.float32)
    frame = Frame(depth_m=noisy, intrinsics=CameraIntrinsics(80, 60, 400.0, 400.0, 39.5, 29.5))
    out = perturb.PERTURBATIONS["spatial filter"](frame, rng).depth_m
    assert out.shape == depth.shape and np.isfinite(out).all()
    inner = np.s_[5:-5, 5:35]
    assert np.std(out[inner] - depth[inner]) < 0.5 * np.std(noisy[inner] - depth[inner])
    assert np.abs(out - depth).max() < 0.02


def test_hole_filling_takes_the_farthest_valid_neighbour():
    """librealsense's hole-filling filter with its default mode (farthest from around): a
    hole between a near and a far surface takes the far one's depth; nothing stays
    invalid where a valid pixel is near."""
    depth = np.full((6, 8), 1.0, np.float32)
    depth[:, 4:] = 3.0
    depth[2:4, 3:5] = np.nan
    frame = Frame(depth_m=depth, intrinsics=CameraIntrinsics(8, 6, 5.0, 5.0, 3.5, 2.5))
    out = perturb.PERTURBATIONS["hole filling"](frame, np.random.default_rng(0)).depth_m
    assert np.isfinite(out).all()
    np.testing.assert_allclose(out[2:4, 4], 3.0, atol=1e-3)
    np.testing.assert_allclose(out[~np.isnan(depth)], depth[~np.isnan(depth)], atol=1e-3)


def test_noise_holes_and_range_are_seeded_and_do_what_they_say():
    frame = floor_frame(pitched_down(30.0))
    valid = np.isfinite(frame.depth_m)
    a = perturb.with_axial_noise(frame, 0.01, np.random.default_rng(3))
    b = perturb.with_axial_noise(frame, 0.01, np.random.default_rng(3))
    assert np.array_equal(a.depth_m, b.depth_m, equal_nan=True)
    z = frame.depth_m[valid]
    residual = (a.depth_m[valid] - z) / (0.01 * z * z)
    assert 0.95 < residual.std() < 1.05 and abs(residual.mean()) < 0.05
    holes = perturb.with_dropout_blobs(frame, 0.12, 8, np.random.default_rng(3))
    lost = valid & np.isnan(holes.depth_m)
    assert 0.10 < lost.sum() / valid.sum() < 0.14
    near = perturb.range_limited(frame, 2.5)
    assert np.nanmax(near.depth_m) <= 2.5 and np.isfinite(near.depth_m).sum() < valid.sum()
    assert perturb.without_gravity(frame).gravity is None


def test_gravity_error_turns_the_imu_by_the_angle_asked():
    """The IMU's gravity turned by 3 deg, each frame its own way: a unit vector 3 deg from
    the one before, the depth unchanged; the same seed, the same turn; no IMU stays none."""
    g = pitched_down(30.0)
    frame = floor_frame(g)
    turned = [perturb.with_gravity_error(frame, 3.0, np.random.default_rng(seed)).gravity
              for seed in (1, 2, 1)]
    for t in turned:
        assert np.linalg.norm(t) == pytest.approx(1.0)
        assert np.degrees(np.arccos(np.clip(np.dot(t, g), -1, 1))) == pytest.approx(3.0)
    np.testing.assert_array_equal(turned[0], turned[2])
    assert not np.allclose(turned[0], turned[1])
    out = perturb.with_gravity_error(frame, 3.0, np.random.default_rng(1))
    assert np.array_equal(out.depth_m, frame.depth_m, equal_nan=True)
    np.testing.assert_allclose(out.intrinsics.gravity, out.gravity, atol=1e-12)
    none = perturb.without_gravity(frame)
    assert perturb.with_gravity_error(none, 3.0, np.random.default_rng(1)).gravity is None


def test_disparity_ripples_are_seeded_correlated_noise_of_the_asked_rms():
    """Ripples of 0.1 px over 4 px: the disparity residual has that RMS and no mean, is
    correlated between neighbours (0.9 or more one pixel apart, less ten apart), and the
    same seed gives the same frame."""
    frame = floor_frame(pitched_down(30.0))
    a = perturb.with_disparity_ripples(frame, 0.1, 4.0, np.random.default_rng(3))
    b = perturb.with_disparity_ripples(frame, 0.1, 4.0, np.random.default_rng(3))
    assert np.array_equal(a.depth_m, b.depth_m, equal_nan=True)
    fb = K.fx * perturb.D435_BASELINE_M
    residual = fb / a.depth_m.astype(float) - fb / frame.depth_m.astype(float)
    valid = np.isfinite(residual)
    assert valid.mean() > 0.5
    assert 0.08 < residual[valid].std() < 0.12 and abs(residual[valid].mean()) < 0.03

    def correlation(shift: int) -> float:
        x, y = residual[:, :-shift], residual[:, shift:]
        both = np.isfinite(x) & np.isfinite(y)
        return float(np.corrcoef(x[both], y[both])[0, 1])

    assert correlation(1) > 0.9 and correlation(10) < 0.6


def test_disparity_quantum_puts_depth_on_layers_a_step_of_disparity_apart():
    """Disparity rounded to 1/8 px: every depth is fx B over a multiple of 1/8 px, within
    half a step of disparity of the true one (z^2 (step / 2) / (fx B - z step / 2) in
    depth), and far off the floor's depth takes few distinct values."""
    frame = floor_frame(pitched_down(30.0))
    out = perturb.with_disparity_quantum(frame, 0.125)
    fb = K.fx * perturb.D435_BASELINE_M
    valid = np.isfinite(frame.depth_m)
    assert np.array_equal(valid, np.isfinite(out.depth_m))
    z, zq = frame.depth_m[valid].astype(float), out.depth_m[valid].astype(float)
    steps = fb / zq / 0.125
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-3)
    half = 0.0625
    assert np.all(np.abs(zq - z) <= z * z * half / (fb - z * half) * 1.001 + 1e-6)
    far = z > 5.0
    assert len(np.unique(np.round(zq[far], 4))) < 0.05 * far.sum()


@pytest.mark.parametrize("name", ["roll 20 deg", "roll 10 deg + no IMU", "mirror",
                                  "decimation 2", "ripples 0.1 px", "disparity 1/8 px"])
def test_geometric_detector_holds_on_a_perturbed_flight(name):
    """Benchmark frame 0 (seed 2026): 4 steps up from 0.46 m, 17.7 cm risers. Rolled 20 deg,
    rolled 10 deg without IMU, mirrored, decimated, with disparity ripples or with
    disparity on 1/8 px layers, it still gives 4 steps up, the riser
    within 1 cm, the first step within 3 cm and the heading within 1.5 deg (mirrored: its
    sign changed)."""
    sim = generate.render_frame(2026, 0, "mixed")
    frame, truth = perturb.perturbed(name, sim.frame, sim.truth, np.random.default_rng([0, 0]))
    report = GeometricDetector().detect(frame)
    assert report.label == truth.label == "up"
    assert report.stairs.num_steps == truth.stairs.num_steps == 4
    assert report.stairs.riser_height_m == pytest.approx(truth.stairs.riser_height_m, abs=0.01)
    assert report.stairs.first_step.distance_m == pytest.approx(
        truth.stairs.first_step.distance_m, abs=0.03)
    assert report.stairs.first_step.heading_deg == pytest.approx(
        truth.stairs.first_step.heading_deg, abs=1.5)


def test_hole_filled_corridor_gives_no_drop_off():
    """Benchmark frame 22 (seed 2026): a corridor without stairs, its floor fading out
    about 2 m away. librealsense's hole filling copies the farthest depth around (10 m,
    the walls' far ends) into the holes beyond the floor's end, and that range jump read
    as a drop-off one step down (0.96); the copies are found and left out: no stairs."""
    sim = generate.render_frame(2026, 22, "mixed")
    assert sim.truth.label == "none"
    frame, _ = perturb.perturbed("hole filling", sim.frame, sim.truth, np.random.default_rng(0))
    report = GeometricDetector().detect(frame)
    assert report.label == "none"
    assert GeometricDetector().detect(sim.frame).label == "none"
