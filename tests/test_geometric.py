"""The geometric detector against ground truth: rendered flights, hard negatives, bad
frames and the real recordings in ../shared/realdata."""

from __future__ import annotations

import glob
from dataclasses import replace

import numpy as np
import pytest

from stairsense.geometry import depth_to_points, rotation_from_pitch_roll
from stairsense.io import load_frame, read_depth
from stairsense.methods import GeometricDetector, get_detector
from stairsense.methods.geometric import (
    _densest,
    _densest_per_group,
    _edge_lines,
    _flight_width_m,
    _regular_chain,
)
from stairsense.sim import generate, scenes
from stairsense.sim.render import CameraPose, Renderer
from stairsense.sim.sensor import D435Sensor, IdealSensor
from stairsense.types import CameraIntrinsics, Frame

CAM = generate.CAMERA_PRESETS["d435-848x480"]


def detect_rendered(seed: int, index: int, preset: str = "mixed", **options):
    """Frame ``index`` of the simulator's data set ``seed`` / ``preset`` (rendered afresh;
    ``options`` as :func:`generate.render_frame` takes them) and the geometric detector's
    report on it."""
    sim = generate.render_frame(seed, index, preset, **options)
    return sim, GeometricDetector().detect(sim.frame)


def detect_riser_flight(seed: int, index: int, preset: str = "mixed"):
    """:func:`detect_rendered`, checked to be a flight up that the truth calls up, found by
    its risers alone: (the true stairs, the reported ones)."""
    sim, report = detect_rendered(seed, index, preset)
    assert report.label == sim.truth.label == "up"
    assert report.extra["hypothesis"] == "risers"
    return sim.truth.stairs, report.stairs


def render_flight(direction: str, sensor, *, gravity: bool = True, riser_m=0.17, tread_m=0.28,
                  distance_m=1.6, heading_deg=8.0, height_m=1.1, num_steps=6, seed=3,
                  closed_risers=True, pitch_deg=None, **params):
    """One frame of a straight flight (or one of ``params``' kind) with walls, the camera
    pitched at its first steps unless ``pitch_deg`` says otherwise."""
    rng = np.random.default_rng(seed)
    params = scenes.StairParams(direction=direction, num_steps=num_steps, riser_m=riser_m,
                                tread_m=tread_m, width_m=1.3, distance_m=distance_m,
                                heading_deg=heading_deg, nosing_m=0.02,
                                closed_risers=closed_risers, **params)
    scene = scenes.build_stairs(rng, params)
    dz = 2 * riser_m * (1 if direction == "up" else -1)
    pitch = pitch_deg if pitch_deg is not None else float(
        np.degrees(np.arctan2(height_m - dz, distance_m + 2 * tread_m)))
    pose = CameraPose(position_m=np.array([0.0, 0.0, scene.camera_floor_z_m + height_m]),
                      pitch_down_deg=pitch)
    sim = generate._render_frame(scene, Renderer(scene), pose, CAM, sensor, rng,
                                 0.0 if gravity else None, "test", 0, 0.0)
    return sim.frame, sim.truth


def assert_edges(sim, report, direction: str, count: int, tolerance_m: float,
                 per_m: float = 0.0, first: int | None = None):
    """The report and the truth are ``direction``, the report counts ``count`` steps and
    each of its edges (its ``first`` ones, if given) lies within max(``tolerance_m``,
    ``per_m`` x its range) of the truth's edge of the same index."""
    assert report.label == sim.truth.label == direction
    true_edges = [step.edge_distance_m for step in sim.truth.stairs.steps]
    found = [step.edge_distance_m for step in report.stairs.steps]
    assert len(found) == count
    for edge, true in zip(found[:first], true_edges):
        assert edge == pytest.approx(true, abs=max(tolerance_m, per_m * true))


@pytest.mark.parametrize("direction", ["up", "down"])
def test_ideal_flight_geometry(direction):
    frame, truth = render_flight(direction, IdealSensor())
    report = GeometricDetector().detect(frame)
    assert report.label == direction
    s, t = report.stairs, truth.stairs
    assert s.riser_height_m == pytest.approx(t.riser_height_m, abs=0.005)
    assert s.tread_depth_m == pytest.approx(t.tread_depth_m, abs=0.01)
    assert s.first_step.distance_m == pytest.approx(t.first_step.distance_m, abs=0.03)
    assert s.first_step.heading_deg == pytest.approx(t.first_step.heading_deg, abs=1.5)
    assert report.camera_height_m == pytest.approx(truth.camera_height_m, abs=0.01)
    # Descending, the far nosings are slivers: some may be missed, none invented.
    assert t.num_steps - (2 if direction == "down" else 0) <= s.num_steps <= t.num_steps
    assert [st.index for st in s.steps] == list(range(1, s.num_steps + 1))
    assert all(np.sign(st.rise_m) == (1 if direction == "up" else -1) for st in s.steps)


@pytest.mark.parametrize("direction", ["up", "down"])
@pytest.mark.parametrize("gravity", [True, False])
def test_d435_flight_geometry(direction, gravity):
    frame, truth = render_flight(direction, D435Sensor(serial=5), gravity=gravity)
    report = GeometricDetector().detect(frame)
    assert report.label == direction
    assert report.extra["gravity"] == ("imu" if gravity else "estimated")
    s, t = report.stairs, truth.stairs
    # The targets: riser within 0.8 cm on average, 1.2 cm descending.
    tolerance = 0.01 if direction == "up" else 0.012
    assert s.riser_height_m == pytest.approx(t.riser_height_m, abs=tolerance)
    assert s.first_step.distance_m == pytest.approx(t.first_step.distance_m, abs=0.04)
    assert s.first_step.heading_deg == pytest.approx(t.first_step.heading_deg, abs=2.0)
    assert report.camera_height_m == pytest.approx(truth.camera_height_m, abs=0.03)
    # The reported one-sigma uncertainty is small and positive.
    assert 0.0 < s.riser_height_std_m < 0.01
    assert 0.0 < report.confidence <= 1.0


def test_confidence_calibration_changes_confidence_not_the_report():
    """Platt scaling of the evidence: a larger offset raises the confidence, nothing else."""
    frame, _ = render_flight("up", D435Sensor(serial=5))
    plain = GeometricDetector(confidence_scale=1.0, confidence_offset=0.0).detect(frame)
    raised = GeometricDetector(confidence_scale=1.0, confidence_offset=2.0).detect(frame)
    assert raised.confidence > plain.confidence
    evidence = np.log(plain.confidence / (1.0 - plain.confidence))
    assert raised.confidence == pytest.approx(1.0 / (1.0 + np.exp(-(evidence + 2.0))))
    assert raised.stairs == plain.stairs


def test_uncertainty_model_widens_the_stds_not_the_report():
    """The std model: riser std hypot(scale * se, per_m * first-step distance), tread std
    hypot(scale * se, floor); the fitted standard errors are the identity model's stds."""
    frame, _ = render_flight("up", D435Sensor(serial=5))
    identity = {"rise_std_scale": 1.0, "rise_std_per_m": 0.0, "run_std_scale": 1.0,
                "run_std_floor_m": 0.0}
    plain = GeometricDetector(**identity).detect(frame).stairs
    wide = GeometricDetector(**{**identity, "rise_std_scale": 2.0, "rise_std_per_m": 0.01,
                                "run_std_scale": 3.0, "run_std_floor_m": 0.004}
                             ).detect(frame).stairs
    assert wide.riser_height_std_m == pytest.approx(np.hypot(
        2.0 * plain.riser_height_std_m, 0.01 * plain.first_step.distance_m))
    assert wide.tread_depth_std_m == pytest.approx(np.hypot(3.0 * plain.tread_depth_std_m,
                                                            0.004))
    assert replace(wide, riser_height_std_m=None, tread_depth_std_m=None) == replace(
        plain, riser_height_std_m=None, tread_depth_std_m=None)


def _densest_by_brute_force(values: np.ndarray, window_m: float, nearest_share=None) -> float:
    """The densest window's median, from its definition: every value starts a window
    [v, v + window_m]; the first (from the smallest) of those holding the most values, or
    with ``nearest_share`` at least that share of the most (and 3)."""
    v = np.sort(values)
    counts = [int(np.count_nonzero((v >= x) & (v <= x + window_m))) for x in v]
    need = max(counts) if nearest_share is None else min(max(counts),
                                                         max(3, nearest_share * max(counts)))
    i = next(k for k, c in enumerate(counts) if c >= need)
    return float(np.median(v[i:i + counts[i]]))


def test_densest_windows_of_all_groups_at_once_match_their_definition():
    """The densest-window search of the line refinement, on random groups (1-60 values on a
    1 mm grid, so that windows tie) all at once, with the nearest-share rule on the first
    group or none, gives each group's centre by its definition; so does the single-group
    form."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        sizes = rng.integers(1, 60, rng.integers(1, 8))
        groups = [np.round(rng.normal(rng.normal(0.0, 2.0), rng.uniform(0.01, 0.3), n), 3)
                  for n in sizes]
        group = np.repeat(np.arange(len(sizes)), sizes)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        for share in (None, 0.3):
            expected = [_densest_by_brute_force(g, 0.04, share if i == 0 else None)
                        for i, g in enumerate(groups)]
            got = _densest_per_group(np.concatenate(groups), group, starts, 0.04, share)
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
            assert _densest(groups[0], 0.04, share) == pytest.approx(expected[0], abs=1e-12)


def test_open_risers_first_step_is_the_first_nosing():
    """Through open risers the camera sees the floor under the first treads; the first
    edge is still where the flight begins, not where the floor disappears."""
    frame, truth = render_flight("up", D435Sensor(serial=2), closed_risers=False)
    report = GeometricDetector().detect(frame)
    assert report.label == "up"
    assert report.stairs.first_step.distance_m == pytest.approx(
        truth.stairs.first_step.distance_m, abs=0.05)


@pytest.mark.parametrize("index", [202, 578])
def test_first_drop_is_the_stairwell_not_the_gallery_edge_beyond(index):
    """Frames of the benchmark set (seed 2026) where the floor around a stairwell ends again
    farther on and the stairwell's own edge is partly hidden (a person on the flight) or
    short: the first step is the nearer drop, where the user would step off."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "down"
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.1)


def test_first_nosing_line_lies_before_the_second():
    """The nosings' lines (``nearest_first``): the floor's own jumps, the first group, lie
    on the flight's first nosing 1.4 m away and, ten times as many, on a drop-off at the
    floor's height 4 m away; the second and third nosings lie 1.8 and 2.2 m away. The first
    line is the nosing before the second (the nearest window with 30 % of the densest one's
    points would pass over it). Where the second group is no line (six scattered points),
    the first group's densest window stands."""
    rng = np.random.default_rng(5)

    def line(s_m: float, n: int) -> np.ndarray:
        return np.column_stack([rng.normal(s_m, 0.005, n), rng.uniform(-0.5, 0.5, n)])

    first = np.vstack([line(1.4, 20), line(4.0, 200)])
    normal, inliers = _edge_lines([first, line(1.8, 80), line(2.2, 60)], nearest_first=True)
    assert abs(normal[0]) == pytest.approx(1.0, abs=1e-3)
    assert inliers[0].sum() == 20
    assert np.abs(first[inliers[0], 0] - 1.4).max() < 0.03
    scattered = np.column_stack([rng.uniform(1.0, 6.0, 6), rng.uniform(-0.5, 0.5, 6)])
    _, inliers = _edge_lines([first, scattered], nearest_first=True)
    assert np.abs(first[inliers[0], 0] - 4.0).max() < 0.03


def test_flight_down_before_a_far_drop_off_starts_at_its_first_nosing():
    """Benchmark frame 229 (seed 2026) with exact depth: four 10 cm drops from 1.44 m, seen
    from 1.52 m, and the floor ending again 4.1 m away. The first nosing's jumps are few
    (a 10 cm drop seen steeply hides little), the far drop-off's many; it was reported as
    that drop-off alone, 2.7 m too far. The first nosing is the one before the second."""
    sim, report = detect_rendered(2026, 229, sensor="ideal")
    assert report.label == sim.truth.label == "down"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps == 4
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.005)


@pytest.mark.parametrize("seed,index,steps", [(2026, 230, 4), (4, 142, 9)])
def test_stairwell_side_drop_off_is_set_aside_for_the_nosings(seed, index, steps):
    """Frames (benchmark seed 2026, training seed 4) looking down steeply into a stairwell
    whose side edge, running across the view at 60 deg or more, is a longer drop-off than
    the nosings: the flight is found among the rest (seed 4 frame 142 shows 12 steps, the
    first 9 of them counted), its heading the truth's."""
    sim, report = detect_rendered(seed, index)
    assert report.label == sim.truth.label == "down"
    assert report.stairs.num_steps == steps
    assert report.stairs.first_step.heading_deg == pytest.approx(
        sim.truth.stairs.first_step.heading_deg, abs=3.0)
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.01)


@pytest.mark.parametrize("seed,index,preset,steps", [(4, 382, "mixed", 5),
                                                     (77, 67, "obstacles", 3)])
def test_two_far_risers_followed_on_to_a_third_are_a_flight(seed, index, preset, steps):
    """Far flights up (4.9 and 3.7 m; the second behind a person) seen by their risers
    alone, whose bands chain only two risers at one regular run: followed on over the
    grid (_extend) to a third and more, they are flights of all their steps."""
    truth, found = detect_riser_flight(seed, index, preset)
    assert found.num_steps == steps
    assert found.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.015)
    assert found.first_step.distance_m == pytest.approx(truth.first_step.distance_m, abs=0.1)


def test_two_far_risers_alone_within_the_building_code_are_a_flight():
    """Benchmark frame 293 (seed 2026): a flight of two steps up 3.9 m before a camera
    0.40 m high, seen by its two risers alone (its treads lie at grazing incidence). Two
    risers of a rise and run within the building code, seen from near their height, are
    a flight: both steps, the rise within 1 cm, the first step within 5 cm."""
    sim, report = detect_rendered(2026, 293)
    assert report.label == sim.truth.label == "up"
    assert report.extra["hypothesis"] == "risers"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps == 2
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.01)
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)


def test_two_risers_seen_steeply_are_no_flight():
    """Benchmark frame 145 (seed 2026) at 424x240: a bookshelf 2.7 m before a camera 1.15 m
    high makes two "risers" one plausible run apart. Seen 16 deg below the eye, a real
    flight's treads would show as levels: two risers alone there are no stairs."""
    sim, report = detect_rendered(2026, 145, camera="d435-424x240")
    assert sim.truth.label == "none"
    assert report.label == "none"
    assert "below the eye" in report.extra["reason"]


def test_descending_flight_is_followed_past_its_landing_onto_weak_nosings():
    """Benchmark frame 131 (seed 2026): 0.36 m before a flight down from a camera 1.46 m
    high, two steps, a 1.4 m landing, three more. Past the landing, the first nosing is
    well seen, the next in 5 points only: where the flight runs on at its first run, it
    counts (four edges, each within 6 cm of the truth's; the fifth is not seen)."""
    sim, report = detect_rendered(2026, 131)
    assert_edges(sim, report, "down", 4, 0.06)


def test_descending_flight_is_followed_on_from_a_nosing_a_landing_beyond():
    """Benchmark frame 215 (seed 2026): 0.48 m before a flight down (camera 1.06 m high),
    two steps, a 1.36 m landing, eight more. The nosings' comb holds the landing's edge
    (well seen) but not the weak nosings past it: followed on from that edge, the flight
    counts five steps (was two), each within 6 cm of the truth's."""
    sim, report = detect_rendered(2026, 215)
    assert_edges(sim, report, "down", 5, 0.06)
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.01)
    assert report.stairs.tread_depth_m == pytest.approx(sim.truth.stairs.tread_depth_m,
                                                        abs=0.015)


def test_floor_at_the_foot_of_a_flight_down_is_no_further_step():
    """Benchmark frame 40 (seed 2026): eleven steps down from 0.56 m, the floor at the
    foot ending 0.2 m past the last nosing (a wall). Followed on, that strip of floor
    passed for one more tread (12 steps); a nosing drops onto something a rise lower, and
    the points beyond this one do not: 11 steps, each within 3 cm of the truth's."""
    sim, report = detect_rendered(2026, 40)
    assert sim.truth.stairs.num_steps == 11
    assert_edges(sim, report, "down", 11, 0.03)


def test_long_flight_down_is_followed_over_its_thin_lower_treads():
    """Benchmark frame 192 (seed 2026): fourteen steps down from 0.73 m (camera 0.82 m
    high). The lower treads are slivers behind the nosings; followed on, each in a few
    points (4, not 8: the floor at the foot is told apart by its missing drop), the flight
    counts all fourteen (was 12), the first eight edges within 3 cm of the truth's."""
    sim, report = detect_rendered(2026, 192)
    assert sim.truth.stairs.num_steps == 14
    assert_edges(sim, report, "down", 14, 0.03, first=8)


def test_far_tread_strips_may_end_beyond_their_nosing_by_the_range_noise():
    """Benchmark frame 292 (seed 2026): twelve steps down from 1.37 m (camera 1.07 m
    high), the last nosings 3.8-4.4 m away. There each tread's strip reaches beyond its
    nosing by the range noise (its far end is its points' 95th percentile): within that
    of the prediction too, the flight counts all twelve (was 11), the first seven edges
    within 3 cm of the truth's (the farther ones lie 4-31 cm beyond theirs: each strip's
    offset carries on to the next one's prediction)."""
    sim, report = detect_rendered(2026, 292)
    assert sim.truth.stairs.num_steps == 12
    assert_edges(sim, report, "down", 12, 0.03, first=7)


def test_jumps_past_a_single_step_down_onto_its_own_lower_floor_are_no_nosing():
    """Benchmark frame 124 (seed 2026): a single step down 0.96 m before a camera 0.31 m
    high, the lower floor between walls beyond. Jumps farther along that lower floor,
    landing no lower, made a second nosing (2 steps); a nosing needs jumps that drop by
    a rise."""
    sim, report = detect_rendered(2026, 124)
    assert report.label == sim.truth.label == "down"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps == 1
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)


@pytest.mark.parametrize("index", [170, 264, 414])
def test_lone_drop_off_is_not_taken_for_a_kerb_by_its_flying_pixels(index):
    """Benchmark frames (seed 2026) 0.8-1.9 m before a flight down whose lower treads hide
    under the floor's edge: the rays over it land far below, and the few flying pixels in
    the jump that agree on a shallow drop must not make it a kerb."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "down"
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)


@pytest.mark.parametrize("index", [151, 246])
def test_spiral_flight_with_narrow_treads_in_view_is_up(index):
    """Benchmark frames (seed 2026) 0.8-2.3 m before spiral flights up: where the camera
    sees them, their treads narrow below a straight flight's (0.12-0.15 m between edge
    lines), and they are still stairs, at the right distance."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps >= 3
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.1)


def test_risers_of_a_low_camera_are_found_beside_a_wall_at_a_riser_distance():
    """Benchmark frame 406 (seed 2026): a camera 0.4 m high, 0.8 m before an L-shaped flight
    up, sees risers and hardly any floor; the upper flight's side wall, one riser's
    distance away, fills every height band and outnumbers the second riser. The flight is
    up, at the right distance and rise."""
    sim, report = detect_rendered(2026, 406)
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps >= 3
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.015)


@pytest.mark.parametrize("index", [199, 378, 458])
def test_far_risers_are_found_past_the_walls_around_them(index):
    """Benchmark frames (seed 2026) of flights up 2.6-4.9 m away from cameras 0.4-0.6 m
    high, seen by their risers alone: the walls behind and beside the flight fill every
    height band and the far floor's noise the lowest, so the risers' bands made no flight
    (none before). Left out where they stand taller than risers, they do."""
    truth, found = detect_riser_flight(2026, index)
    assert 3 <= found.num_steps <= truth.num_steps
    assert found.first_step.distance_m == pytest.approx(truth.first_step.distance_m, abs=0.08)
    assert found.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.01)
    assert found.first_step.heading_deg == pytest.approx(truth.first_step.heading_deg, abs=3.0)


@pytest.mark.parametrize("index", [490, 554])
def test_far_risers_are_found_along_a_searched_heading(index):
    """Benchmark frames (seed 2026) of flights up 4.7 and 5.9 m away from cameras 0.65-0.72
    m high, seen by their risers alone. There each riser is a short, noisy streak, and the
    height slices' lines missed the heading by up to 20 deg (frame 490): the bands smeared
    into no flight (none before). Along the heading whose bands make the best flight, they
    are the flight: every step, its rise."""
    truth, found = detect_riser_flight(2026, index)
    assert found.num_steps == truth.num_steps
    assert found.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.012)
    assert found.first_step.distance_m == pytest.approx(truth.first_step.distance_m, abs=0.3)
    assert found.first_step.heading_deg == pytest.approx(truth.first_step.heading_deg, abs=8.0)


@pytest.mark.parametrize("index", [17, 161])
def test_flight_seen_as_one_level_and_risers_above_is_a_flight_of_risers(index):
    """Benchmark frames (seed 2026) of flights up from low cameras: three 19 cm steps
    1.1 m ahead of a camera 0.32 m high (frame 17), ten 11 cm steps 2 m ahead of one
    0.68 m high (frame 161). The first tread (or two levels a double rise apart) made a
    flight of levels with one edge, which kept the risers' search from running: one step
    (at twice the rise, in frame 161). A flight of levels with one edge no longer does; the
    risers give the whole flight."""
    truth, found = detect_riser_flight(2026, index)
    assert found.num_steps == truth.num_steps
    assert found.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.01)
    assert found.tread_depth_m == pytest.approx(truth.tread_depth_m, abs=0.02)
    assert found.first_step.distance_m == pytest.approx(truth.first_step.distance_m, abs=0.05)


@pytest.mark.parametrize("seed,index", [(2026, 397), (4, 62)])
def test_single_step_up_onto_a_few_points_seen_from_above_is_no_step(seed, index):
    """A low box 1.25 m before a camera 1.30 m high (benchmark frame 397) and a striped wall
    (seed 4, frame 62) were single steps up (confidence 0.84 and 0.96): the levels they
    lead up to hold 79 and 117 grid points, seen from 1.16 and 0.93 m above. A real
    step's upper level seen from above (a landing, a platform) holds thousands."""
    sim, report = detect_rendered(seed, index)
    assert sim.truth.label == "none"
    assert report.label == "none"
    assert "a single step up onto a level of" in report.extra["reason"]


@pytest.mark.parametrize("seed,index,preset", [(4, 164, "mixed"), (77, 85, "obstacles")])
def test_single_step_onto_a_landing_and_a_low_cameras_first_tread_stay_steps(seed, index,
                                                                            preset):
    """A single step up onto a landing 0.92 m ahead (seed 4, frame 164: its upper level
    holds about 9,500 grid points) and a flight's first tread seen from a camera 0.31 m
    above it, behind obstacles (obstacles frame 85: 49 points, a sliver at grazing view)
    are still steps up."""
    sim, report = detect_rendered(seed, index, preset)
    assert report.label == sim.truth.label == "up"
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.01)


@pytest.mark.parametrize("seed,index,preset", [(2026, 566, "mixed"), (77, 82, "obstacles")])
def test_risers_outnumbering_a_share_of_the_noise_in_their_bands_are_a_flight(seed, index,
                                                                              preset):
    """An L-shaped flight 3.9 m ahead with a pot on it, seen by its risers (benchmark frame
    566), and one 1.3 m ahead behind a person and a pot (obstacles frame 82): the floor's
    noise in the lowest band
    and the range noise spread their bands, whose points outside the risers outnumbered
    twice those on them. A share of 0.3 of them is enough (the rise is still chosen by
    the stricter score); the flight is up at the true rise and run."""
    sim, report = detect_rendered(seed, index, preset)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "up"
    assert report.stairs.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.01)
    assert report.stairs.tread_depth_m == pytest.approx(truth.tread_depth_m, abs=0.03)
    assert report.stairs.first_step.distance_m == pytest.approx(truth.first_step.distance_m,
                                                                abs=0.15)


@pytest.mark.parametrize("index", [278, 503])
def test_far_risers_heading_is_refitted_to_the_risers_found(index):
    """Benchmark frames (seed 2026), flights up 5.5-5.8 m away: the heading search over
    height slices is 8 deg off (frame 278) or chains only three risers (503); refitted
    to the risers it found, the heading is within 3 deg and five or more risers follow."""
    sim, report = detect_rendered(2026, index)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "up"
    assert report.stairs.first_step.heading_deg == pytest.approx(
        truth.first_step.heading_deg, abs=3.0)
    assert 5 <= report.stairs.num_steps <= truth.num_steps
    assert report.stairs.first_step.distance_m == pytest.approx(truth.first_step.distance_m,
                                                                abs=0.15)


@pytest.mark.parametrize("index", [119, 536])
def test_far_risers_are_followed_though_noise_spreads_the_next_one_into_them(index):
    """Benchmark frames (seed 2026), flights up 3.8 and 5.6 m away (a flared one, one with
    a landing): range noise spreads each next riser, one run on, into the last one's
    distance, which passed for a wall standing on past its top and ended the flight after
    two and three of its six and five steps. Every step is counted now."""
    sim, report = detect_rendered(2026, index)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == truth.num_steps
    assert report.stairs.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.01)
    assert report.stairs.tread_depth_m == pytest.approx(truth.tread_depth_m, abs=0.03)


@pytest.mark.parametrize("index", [94, 244])
def test_far_risers_bands_follow_the_risers_found_not_the_fitted_rise(index):
    """Benchmark frames (seed 2026), flights up 2.0 and 3.7 m away with 11 and 13 steps in
    view, seen as the floor and one tread: the depth warp puts the tread 0.5-1.3 cm too
    high over the floor, and bands stacked at that rise drifted off the far risers (9 and
    8 steps counted). Each band now starts where the riser before it was measured to
    end; every step is counted, at its distance (within 5 cm and 2 % of it: the range
    noise at 7 m is about 20 cm)."""
    sim, report = detect_rendered(2026, index)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == truth.num_steps
    for found, true in zip(report.stairs.steps, truth.steps):
        assert found.edge_distance_m == pytest.approx(true.edge_distance_m,
                                                      abs=0.05 + 0.02 * true.edge_distance_m)


@pytest.mark.parametrize("index", [408, 101])
def test_ascending_flight_is_followed_across_its_landing(index):
    """Benchmark frames (seed 2026) of flights up with a landing, 1.0 m (levels) and 5.7 m
    (risers alone) away: the risers beyond the landing are found and counted, and the
    tread depth stays the steps' own."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps
    assert report.stairs.tread_depth_m == pytest.approx(sim.truth.stairs.tread_depth_m,
                                                        abs=0.02)


def test_landing_noise_in_the_riser_band_short_of_the_riser_is_passed_over():
    """Benchmark frame 416 (seed 2026): two steps up 3.4 m away, a 1.2 m landing, eleven
    more. Range noise of the landing reaches into the next riser's band short of it, where
    points above make it a wall: the next band beyond is the riser, and the flight goes
    on (9 of 13 steps, was 2; the four beyond 6.7 m are not followed), each edge within
    6 cm of the truth's (beyond 5 m 1.2 % of its range: 7.7 cm at 6.4 m)."""
    sim, report = detect_rendered(2026, 416)
    assert_edges(sim, report, "up", 9, 0.06, per_m=0.012)


@pytest.mark.parametrize("index, at_least", [(53, 6), (94, 9)])
def test_far_flight_is_followed_where_range_noise_spreads_the_next_riser(index, at_least):
    """Benchmark frames (seed 2026), flights up 3.8-4.6 m away (6 and 11 steps seen): range
    noise spreads each riser's points into the band above it within the search window;
    those are the next riser's, one run on, not a wall's at this one's distance, so the
    flight is followed on (2 and 5 steps before)."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "up"
    assert at_least <= report.stairs.num_steps <= sim.truth.stairs.num_steps
    assert report.stairs.tread_depth_m == pytest.approx(sim.truth.stairs.tread_depth_m,
                                                        abs=0.02)


@pytest.mark.parametrize("index, first_leg", [(70, 6), (349, 4), (317, 2), (214, 4),
                                              (494, 2)])
def test_second_leg_of_an_l_shaped_flight_is_counted(index, first_leg, validator):
    """Benchmark frames (seed 2026) of L-shaped flights, down (0.5-1 m away) and up (0.5-2.3
    m), whose second leg turns by 90 deg at a landing: its edges run away from the camera
    and are found along the image rows (up, by its treads, or by its risers alone where
    the treads lie above eye height: frames 214 and 494); they count as steps, each at its
    own distance (the truth's, within 6 cm), and the leg's heading is reported. In frame
    494 a wall beside the first leg faces the way the turned risers do; it stands many
    rises tall and is left out (it hid the leg before: 2 of 4 steps)."""
    sim, report = detect_rendered(2026, index)
    truth = sim.truth.stairs
    validator.validate(report.to_dict())
    assert report.label == sim.truth.label
    turned = [e for e in sim.truth.extra["truth"]["edges"] if e["visible"]][first_leg:]
    leg = report.extra["turned_leg"]
    assert leg["heading_deg"] == pytest.approx(
        (turned[0]["heading_deg"] + 90.0) % 180.0 - 90.0, abs=6.0)
    assert report.stairs.steps[first_leg].edge_distance_m == pytest.approx(
        turned[0]["edge_distance_m"], abs=0.06)
    # Down, the whole second leg in view; up, its treads above eye height show risers
    # only, and the leg is followed by them as far as they are resolved.
    assert truth.num_steps - 2 * (sim.truth.label == "up") <= report.stairs.num_steps
    assert report.stairs.num_steps <= truth.num_steps


@pytest.mark.parametrize("index, steps", [(569, 9), (526, 6), (195, 5)])
def test_levels_above_the_camera_carry_the_rise_but_place_no_edges(index, steps):
    """Benchmark frames (seed 2026), flights up 0.5-0.9 m before cameras 0.38-0.86 m high:
    the treads above eye height are unseen, but their nosings' undersides are levels one
    rise apart, which the stairs graph follows. Their starts are no edges (4, 4 and 4 steps
    counted before, edges up to 17 cm off); the risers' bands place the edges there: every
    step of the first leg counted, each edge within 5 cm."""
    sim, report = detect_rendered(2026, index)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "up"
    assert steps <= report.stairs.num_steps <= truth.num_steps
    for found, true in zip(report.stairs.steps[:steps], truth.steps[:steps]):
        assert found.edge_distance_m == pytest.approx(true.edge_distance_m, abs=0.05)


@pytest.mark.parametrize("index", [246, 274, 52, 81])
def test_winding_flight_is_counted_edge_by_edge(index, validator):
    """Benchmark frames (seed 2026) of spiral flights up, 0.8-0.9 m away, turning 17-23 deg
    per step: each edge is its own radial line, found above eye height by its riser on the
    line turned once more about the axis where the edge lines meet (frame 52: two steps).
    Where the first tread fills the bottom of the view (frames 52 and 81), the first edge
    is placed unseen on the line turned back one step; frame 52's is hidden from the
    camera, which the truth does not count, but its first step is that edge. Every step up
    to the last one seen is counted (3, 2, 6 and none of 5, 5, 7 and 5 before; frame 52's 6
    by chance, its treads off by half), each at its own line's distance (the truth's within
    5 cm but one, within 13 cm), the tread on the walking line within 2 cm (frame 81's
    within 3.5 cm), the turn reported, and each edge's segment drawn on its edge line.
    (Those segments had been mirrored through the axis.)"""
    sim, report = detect_rendered(2026, index)
    validator.validate(report.to_dict())
    truth = sim.truth.stairs
    edges = sim.truth.extra["truth"]["edges"]
    shown = [e for e in edges if e["index"] <= max(e["index"] for e in edges if e["visible"])]
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == len(shown)
    assert report.stairs.tread_depth_m == pytest.approx(truth.tread_depth_m,
                                                        abs=0.035 if index == 81 else 0.02)
    errors = np.array([abs(found.edge_distance_m - true["edge_distance_m"])
                       for found, true in zip(report.stairs.steps, shown)])
    assert np.sort(errors)[-2] < 0.05 and errors.max() < 0.13
    assert report.stairs.first_step.distance_m == pytest.approx(truth.first_step.distance_m,
                                                                abs=0.05)
    turn = np.mean(np.diff([e["heading_deg"] for e in shown]))
    assert report.extra["winding"]["turn_deg_per_step"] == pytest.approx(turn, abs=4.0)
    # Each edge's segment lies on its true edge line (within 5 cm), between its ends.
    for segment, true in zip(report.extra["edges_floor_m"], shown):
        a, b = np.array(true["edge_line_m"])[:, :2]
        mid = np.mean(np.array(segment)[:, :2], axis=0) - a
        along = (b - a) / np.linalg.norm(b - a)
        assert abs(along[0] * mid[1] - along[1] * mid[0]) < 0.05
        assert 0.0 < (mid @ along) / np.linalg.norm(b - a) < 1.0


def test_straight_flight_with_noisy_edge_lines_is_not_winding():
    """Benchmark frame 350 (seed 2026): a straight flight up 1.5 m away whose second and
    third edges' own lines, of 11 and 14 points, turn by 36 deg each; the straight flight
    followed on holds all ten steps, more than such a winding one, and is kept."""
    sim, report = detect_rendered(2026, 350)
    assert report.label == "up" and "winding" not in report.extra
    assert report.stairs.num_steps == sim.truth.stairs.num_steps == 10


def test_straight_flight_in_noise_has_no_turned_leg():
    """Benchmark frame 292 (seed 2026) with twice the sensor noise: a straight flight down
    whose far treads' noise lined up across it at 57 deg; no second leg is made of it."""
    sim, report = detect_rendered(2026, 292, sensor="d435-noisy")
    assert report.label == "down"
    assert "turned_leg" not in report.extra
    assert report.stairs.num_steps <= sim.truth.stairs.num_steps


@pytest.mark.parametrize("index", [183, 478])
def test_riser_running_out_of_the_image_is_not_counted(index):
    """Benchmark frames (seed 2026), flights up 1.5 and 3 m away whose next riser runs out
    of the top of the image: its nosing is unseen, so the truth does not count it, and
    neither does the report (one step too many before)."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps


@pytest.mark.parametrize("index", [126, 369, 547])
def test_lower_nosings_are_found_where_the_treads_beyond_close_in(index):
    """Benchmark frames (seed 2026) of flights down 0.8-1.0 m away (flared, straight,
    spiral; 6, 10 and 5 steps): down the flight less and less of each lower tread hides
    behind the nosing before it, so its jump falls short of a tenth of the range; where
    it stands out of the noise it counts, and every step is found (1, 7 and 1 before)."""
    sim, report = detect_rendered(2026, index)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "down"
    assert report.stairs.num_steps == truth.num_steps
    assert report.stairs.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.012)


def test_grazing_floor_beyond_a_far_kerb_makes_no_nosings():
    """Benchmark frame 129 (seed 2026): a kerb down 4.2 m away; the lower floor beyond
    it, seen at a grazing angle, advances by 0.2-0.5 m from row to row with the noise
    (a looser rule for short jumps, four sigmas at any range, made a second nosing of
    it): it stays a kerb."""
    sim, report = detect_rendered(2026, 129)
    assert sim.truth.extra["truth"]["family"] == "kerb"
    assert report.label == "none"


def _assert_far_drop_off(index: int) -> None:
    """Benchmark frame ``index`` (seed 2026) is down, one step near its distance (the
    frayed end is seen short of it), dropping at least the rise; the drop-off's seen
    length is given, not as the stair's width."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "down"
    assert report.stairs.num_steps == 1
    assert report.stairs.width_m is None and report.extra["drop_width_m"] >= 0.1
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.25)
    assert report.extra["drop_at_least_m"] >= sim.truth.stairs.riser_height_m


@pytest.mark.parametrize("index", [331, 541])
def test_far_drop_off_is_found_where_grazing_dropouts_fray_the_floor(index):
    """Benchmark frames (seed 2026): drop-offs 4.1 and 5.4 m away, seen from 0.66 and
    1.5 m high. Grazing dropouts fray the floor's end, so few of the jumps on the edge
    line land anywhere; the other jumps off the floor's edge land far below ("no step
    edges" before)."""
    _assert_far_drop_off(index)


@pytest.mark.parametrize("index", [77, 217])
def test_far_drop_off_seen_in_few_columns_is_a_hazard(index):
    """Benchmark frames (seed 2026): drop-offs 5.3 and 4.8 m away, whose jumps land far
    below, but on only 4-7 image columns of the floor's frayed end (a single step needed
    8: "no step hazard" before). A drop-off deeper than a step needs as many columns as
    any edge."""
    _assert_far_drop_off(index)


@pytest.mark.parametrize("index, tolerance_m", [(474, 0.03), (581, 0.05)])
def test_holes_in_the_floor_do_not_pull_the_drop_off_nearer(index, tolerance_m):
    """Benchmark frames (seed 2026): drop-offs 2.4 and 2.9 m away. Holes in the floor
    (dropouts) make jumps that land on the floor again, short of its edge; the edge is
    where the jumps land a step or more below (5.3 and 10 cm short before)."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "down"
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=tolerance_m)


@pytest.mark.parametrize("seed, index", [(2026, 350), (4, 97)])
def test_open_risers_are_followed_by_their_treads(seed, index):
    """Frames of the benchmark (seed 2026) and training (seed 4) sets: flights up with
    open risers, 10 and 15 steps from 1.5 and 3.2 m away. Between the treads is air, so
    the riser bands are empty; each next tread, beginning at its edge, carries the
    flight on (4 and 6 steps before): to its last edge, or to the one before where that
    lies 7.9 m away, every edge within 9 cm of the true one, 1.4 % of its range beyond
    6.4 m (there an edge is the median of 10-16 points, each with 15-25 cm of range
    noise). Each such edge is its tread's nearest tenth of points, which the range noise
    pulls nearer: frame 350's edges lie 2 cm short at 1.5 m, 8-8.5 cm at 4.5 m."""
    sim, report = detect_rendered(seed, index)
    assert sim.truth.extra["truth"]["build"]["closed_risers"] is False
    assert report.label == sim.truth.label == "up"
    true_edges = [step.edge_distance_m for step in sim.truth.stairs.steps]
    found = [step.edge_distance_m for step in report.stairs.steps]
    assert len(true_edges) - (1 if true_edges[-1] > 7.5 else 0) <= len(found) <= len(true_edges)
    for edge, true in zip(found, true_edges):
        assert edge == pytest.approx(true, abs=max(0.09, 0.014 * true))
    assert report.stairs.tread_depth_m == pytest.approx(sim.truth.stairs.tread_depth_m,
                                                        abs=0.015)


def test_an_open_riser_tread_end_is_taken_a_run_on():
    """Benchmark frame 412 (seed 2026): 6 steps up with open risers from a camera 1.5 m
    high. Through the gap under the third tread's nosing the tread beyond shows, so its
    level's end lies twice in the points, 2.32 m and 2.52 m away, the farther more densely.
    The one a run on from the two edges before is the edge: every step counted (3 before,
    its third edge taken at the fourth's place), each within 6 cm."""
    sim, report = detect_rendered(2026, 412)
    assert sim.truth.extra["truth"]["build"]["closed_risers"] is False
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps == 6
    for found, true in zip(report.stairs.steps, sim.truth.stairs.steps):
        assert found.edge_distance_m == pytest.approx(true.edge_distance_m, abs=0.06)


@pytest.mark.parametrize("index", [151, 160, 251])
def test_imu_gravity_off_by_a_degree_is_corrected_by_the_floor(index):
    """Benchmark scenes (seed 2026) rendered with exact depth, whose IMU gravity is 0.6,
    0.9 and 1.55 deg off. Without noise to blur it, a level tilted by that splits in the
    height histogram and the pooled tilt fit corrects only part of it; the floor's own
    plane corrects the rest (all three were "none" before). The tilt correction matches
    the IMU's error, and the flight is exact: each edge within 5 cm, every step counted
    but the last of frame 151's spiral (its ninth edge, 1.3 m away above eye height, is
    not found; before the winding model, nine steps were counted at edges up to 45 cm
    off)."""
    sim = generate.render_frame(2026, index, "mixed", sensor="ideal")
    true_up = -np.asarray(sim.truth.extra["truth"]["gravity_true"])
    imu_up = -np.asarray(sim.frame.gravity) / np.linalg.norm(sim.frame.gravity)
    imu_error_deg = np.degrees(np.arccos(np.clip(true_up @ imu_up, -1.0, 1.0)))
    assert imu_error_deg > 0.5
    report = GeometricDetector().detect(sim.frame)
    assert report.label == sim.truth.label == "up"
    assert report.extra["tilt_correction_deg"] == pytest.approx(imu_error_deg, abs=0.1)
    truth = sim.truth.stairs
    assert truth.num_steps - (index == 151) <= report.stairs.num_steps <= truth.num_steps
    for found, true in zip(report.stairs.steps, truth.steps):
        assert found.edge_distance_m == pytest.approx(true.edge_distance_m, abs=0.05)
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.005)


def test_far_floor_lifted_by_tilt_does_not_pass_for_a_ramp():
    """Benchmark scene 130 (seed 2026) with exact depth: a flight up 0.32 m ahead of a
    camera 0.53 m high, its IMU 0.5 deg off. Exact depth reaches the floor 8 m away and more,
    where the tilt lifts it to the first tread's height; those floor-to-tread transitions
    made the ramp test (a long run between the floor and the next level) reject the
    flight, and it was reported down. Only transitions within reach count."""
    sim, report = detect_rendered(2026, 130, sensor="ideal")
    assert report.label == sim.truth.label == "up"
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.03)
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.008)


def test_drop_off_stands_alone_where_the_nosings_beyond_make_no_flight():
    """Benchmark frame 225 (seed 2026): a camera 0.45 m high, 1.1 m before the first of
    five 0.20 m drops; the lower treads are out of sight and what the comb finds beyond
    the drop is no plausible flight. The drop-off alone is the hazard: down, at its
    distance, with its rise or a depth it drops at least (at most the flight's 1.0 m)."""
    sim, report = detect_rendered(2026, 225)
    assert report.label == sim.truth.label == "down"
    assert report.stairs.num_steps == 1
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)
    rise = sim.truth.stairs.riser_height_m
    if report.stairs.riser_height_m is None:
        assert rise <= report.extra["drop_at_least_m"] <= 5 * rise
    else:
        assert report.stairs.riser_height_m == pytest.approx(rise, abs=0.015)


@pytest.mark.parametrize("index", [47, 128])
def test_edge_found_on_the_next_edges_line_is_placed_from_the_others(index):
    """Benchmark frames (seed 2026) 0.3-0.9 m before flights up with landings, where the
    points of one edge pile up on the next edge's line: that edge is placed from the
    others, and the flight is counted in full from its first step, each edge within 5 cm.
    Frame 47's last level lies above eye height: its edge comes from the riser bands
    (before, a step was placed on the landing and one beyond it missed, the count right
    by chance), which also take the top riser, whose nosing the image cuts off just
    above the core of its band (none of its core's points lie in the top rows, where a
    riser running out of the image is told): one step too many."""
    sim, report = detect_rendered(2026, index)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == truth.num_steps + (index == 47)
    for found, true in zip(report.stairs.steps, truth.steps):
        assert found.edge_distance_m == pytest.approx(true.edge_distance_m, abs=0.05)


@pytest.mark.parametrize("index", [194, 579])
def test_first_tread_filling_the_view_with_the_floor_beside_it(index):
    """Benchmark frames (seed 2026): cameras 0.4 and 0.85 m high right before narrow
    flights up (first risers 0.5 and 0.8 m away). The first tread fills the bottom of the
    view and the floor shows only beside and beyond it: the flight starts one step below
    that tread, the camera height is measured from the floor."""
    sim, report = detect_rendered(2026, index)
    assert report.label == sim.truth.label == "up"
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)
    assert report.camera_height_m == pytest.approx(sim.truth.camera_height_m, abs=0.03)
    assert report.stairs.num_steps == sim.truth.stairs.num_steps


@pytest.mark.parametrize("index", [75, 465])
def test_weak_nosing_beyond_a_lone_drop_off_is_no_second_step(index):
    """Benchmark frames (seed 2026) 2.1-2.3 m before a flight down of which only the floor's
    drop-off is in view: a handful of points beyond it (a landing's far end) agree on a
    second nosing half a metre on. The report is the drop-off alone, with no tread
    depth made up from the false run."""
    sim, report = detect_rendered(2026, index)
    assert sim.truth.stairs.num_steps == 1
    assert report.label == "down"
    assert report.stairs.num_steps == 1
    assert report.stairs.tread_depth_m is None
    assert report.stairs.first_step.distance_m == pytest.approx(
        sim.truth.stairs.first_step.distance_m, abs=0.05)


@pytest.mark.parametrize("closed_risers", [True, False])
def test_standing_right_before_a_flight_is_up_from_the_real_floor(closed_risers):
    """A first step 0.3 m ahead: its tread fills the bottom of the view and passes for the
    floor, and through open risers that tread seems to drop back to the floor (a step
    down). The flight is up, and the camera height is measured from the real floor."""
    for seed in range(3):
        frame, truth = render_flight("up", D435Sensor(serial=seed), seed=seed, distance_m=0.3,
                                     height_m=1.15, num_steps=8, pitch_deg=45.0,
                                     closed_risers=closed_risers)
        report = GeometricDetector().detect(frame)
        assert report.label == "up"
        assert report.camera_height_m == pytest.approx(truth.camera_height_m, abs=0.03)


@pytest.mark.parametrize("direction,landing_after,height_m,pitch_deg",
                         [("up", 3, 1.1, 20.0), ("down", 5, 1.5, 30.0)])
def test_flight_with_a_landing_is_counted_past_it(direction, landing_after, height_m, pitch_deg):
    """A landing is one long run between regular ones: the edges beyond it count, and the
    tread depth is the steps' own, not stretched by the landing."""
    counted = 0
    for seed in range(3):
        frame, truth = render_flight(direction, D435Sensor(serial=seed), seed=seed,
                                     num_steps=7, distance_m=1.2, heading_deg=5.0,
                                     height_m=height_m, pitch_deg=pitch_deg, kind="landing",
                                     landing_after=landing_after, landing_depth_m=1.0)
        report = GeometricDetector().detect(frame)
        assert report.label == direction
        s = report.stairs
        assert s.num_steps <= truth.stairs.num_steps
        assert s.tread_depth_m == pytest.approx(truth.stairs.tread_depth_m, abs=0.015)
        counted += s.num_steps == truth.stairs.num_steps
        if s.num_steps == truth.stairs.num_steps:
            landing = [st.run_m for st in s.steps if st.run_m and st.run_m > 0.6]
            assert landing == [pytest.approx(1.0, abs=0.05)]
    assert counted >= 2


@pytest.mark.parametrize("distance_m", [1.5, 3.5])
def test_single_step_down_is_a_hazard(distance_m):
    """One 0.18 m drop: the floor's edge is the only nosing; its rise comes from the
    points beyond it."""
    frame, truth = render_flight("down", D435Sensor(serial=4), num_steps=1, riser_m=0.18,
                                 distance_m=distance_m)
    assert truth.label == "down" and truth.stairs.num_steps == 1
    report = GeometricDetector().detect(frame)
    assert report.label == "down"
    assert report.stairs.num_steps == 1
    assert report.stairs.riser_height_m == pytest.approx(0.18, abs=0.03)
    assert report.stairs.first_step.distance_m == pytest.approx(
        truth.stairs.first_step.distance_m, abs=0.08)


def test_far_flight_from_a_low_camera_is_seen_by_its_risers():
    """4.5 m away from a camera 0.45 m high, the treads are unseen or slivers: the flight
    is found from its risers alone, in at least three of four noisy renderings, and
    every one found has the right geometry."""
    found, riser_errors = 0, []
    for serial in (1, 2, 3, 7):
        frame, truth = render_flight("up", D435Sensor(serial=serial), distance_m=4.5,
                                     height_m=0.45, num_steps=8, riser_m=0.19, tread_m=0.26,
                                     heading_deg=5.0, seed=serial)
        report = GeometricDetector().detect(frame)
        assert report.label in ("up", "none")
        if report.label == "none":
            continue
        found += 1
        s, t = report.stairs, truth.stairs
        assert report.extra["hypothesis"] == "risers"
        riser_errors.append(abs(s.riser_height_m - t.riser_height_m))
        assert 0.0 < s.riser_height_std_m < 0.01
        assert s.tread_depth_m == pytest.approx(t.tread_depth_m, abs=0.04)
        assert s.first_step.distance_m == pytest.approx(t.first_step.distance_m, abs=0.08)
        assert s.first_step.heading_deg == pytest.approx(t.first_step.heading_deg, abs=3.0)
        assert 3 <= s.num_steps <= t.num_steps
    assert found >= 3
    # Each riser within 1.5 cm (three risers seen at 4.5 m), within 0.8 cm on average.
    assert max(riser_errors) <= 0.015 and np.mean(riser_errors) <= 0.008


def test_far_drop_off_is_down_even_when_its_rise_is_unseen():
    """4 m from a descending flight, only the floor's edge is seen; the rays over it land
    far below. Each rendering is reported down at the right distance (within 0.1 m: the
    range noise there is 6 cm a pixel); a riser is given only where the frame shows one,
    else how deep the drop is at least."""
    for serial in (1, 2, 3, 7):
        frame, truth = render_flight("down", D435Sensor(serial=serial), distance_m=4.0,
                                     height_m=1.0, num_steps=8, riser_m=0.18, tread_m=0.28,
                                     heading_deg=5.0, seed=serial)
        assert truth.label == "down" and truth.stairs.num_steps == 1
        report = GeometricDetector().detect(frame)
        assert report.label == "down", serial
        s = report.stairs
        assert s.num_steps == 1
        assert s.first_step.distance_m == pytest.approx(truth.stairs.first_step.distance_m,
                                                        abs=0.1)
        if s.riser_height_m is None:
            assert report.extra["drop_at_least_m"] > GeometricDetector().max_rise_m
            assert s.steps == [] and s.first_step.rise_m is None


def test_a_drop_off_without_a_riser_follows_the_schema(validator):
    """The SPEC leaves the riser and the steps optional: a drop-off of unseen rise omits
    them rather than writing nulls."""
    frame, _ = render_flight("down", D435Sensor(serial=1), distance_m=4.0, height_m=1.0,
                             num_steps=8, riser_m=0.18, tread_m=0.28, heading_deg=5.0, seed=1)
    report = GeometricDetector().detect(frame)
    assert report.label == "down" and report.stairs.riser_height_m is None
    stairs = report.to_dict()["stairs"]
    assert "riser_height_m" not in stairs and "rise_m" not in stairs["first_step"]
    validator.validate(report.to_dict())


def test_kerbs_are_not_followed_into_flights():
    """Forty rendered kerbs (5-12 cm): none is a stair. An edge too low to be a hazard
    alone is not followed beyond itself on guesswork (two of these once were)."""
    detector = GeometricDetector()
    for index in range(40):
        sim = generate.render_frame(12, index, "negatives", family="kerb")
        assert sim.truth.label == "none"
        assert detector.detect(sim.frame).label == "none", index


@pytest.mark.parametrize("family", ["floor", "kerb", "ramp", "bench", "table", "bookshelf",
                                    "striped_wall", "corridor"])
def test_hard_negatives_are_none(family):
    detector = GeometricDetector()
    for index in range(3):
        sim = generate.render_frame(11, index, "negatives", family=family)
        assert sim.truth.label == "none"
        report = detector.detect(sim.frame)
        assert report.label == "none", (family, index, report.stairs)


@pytest.mark.parametrize("index,family", [(21, "bookshelf"), (38, "bench"), (57, "bookshelf"),
                                          (41, "furniture")])
def test_seats_and_shelves_in_doubled_noise_are_none(index, family):
    """A bench seat or a shelf two riser heights up, with one more level above, passes for
    a flight whose first tread is unseen; with twice the D435 noise (0.16 px) these did.
    A chair 0.75 m ahead made two edges 0.24-0.32 m wide, a flight up 0.23 m a step."""
    rng = np.random.default_rng([11, index])
    scene = generate.sample_scene(rng, family, generate.PRESETS["mixed"])
    pose = generate.sample_pose(rng, scene)
    sensor = D435Sensor(serial=index, subpixel_rms_px=0.16, warp_rms_px=0.08)
    sim = generate._render_frame(scene, Renderer(scene), pose, CAM, sensor, rng, 0.3, "t",
                                 index, 0.0)
    assert sim.truth.label == "none"
    report = GeometricDetector().detect(sim.frame)
    assert report.label == "none", report.stairs


@pytest.mark.parametrize("seed,index", [(2026, 367), (4, 552), (4, 622), (2026, 247),
                                        (2026, 76)])
def test_ramps_are_no_steps(seed, index):
    """Ramps of the benchmark and training sets that passed for steps. Up: the floor and
    the platform above are levels a step apart, but a slope, not a riser, joins them.
    Down (247), seen obliquely: row-averaged points smeared a second nosing. Down (76),
    from a camera 0.39 m high: the ramp falls more steeply than the rays, its top is a
    lone drop-off beside the platform's longer sides."""
    sim = generate.render_frame(seed, index, "mixed")
    assert sim.truth.extra["truth"]["family"] == "ramp" and sim.truth.label == "none"
    report = GeometricDetector().detect(sim.frame)
    assert report.label == "none", report.stairs


def test_far_ramp_is_no_flight_of_risers():
    """A negatives frame (seed 99, frame 25): a ramp 3.3-4.2 m ahead of a camera 0.97 m
    high. The noise leaves a few of its points too steep to be flat, evenly up the slope,
    so that their height bands step one run further each like risers (a flight up at
    0.999). At a riser's distance in its band nearly every point of real risers is steep
    (69 % or more on bench600's flights found by their risers), of this ramp 20 %."""
    sim = generate.render_frame(99, 25, "negatives")
    assert sim.truth.extra["truth"]["family"] == "ramp" and sim.truth.label == "none"
    report = GeometricDetector().detect(sim.frame)
    assert report.label == "none", report.stairs


def test_far_ramp_is_no_flight_of_levels():
    """A negatives frame (seed 123, frame 273): a ramp 3.6-5.2 m ahead of a camera 1.1 m
    high, flat to the detector all through, whose noisy heights make levels a step apart
    with edges one run apart (four edges up at 0.996). Between real treads risers stand:
    31 % or more of the points at a flight's edges, in the core of the band up to the
    next level, are steep on bench600, train6, the doubled-noise and obstacles sets; on
    this ramp 19 %."""
    sim = generate.render_frame(123, 273, "negatives")
    assert sim.truth.extra["truth"]["family"] == "ramp" and sim.truth.label == "none"
    report = GeometricDetector().detect(sim.frame)
    assert report.label == "none", report.stairs


def test_riser_steep_share_tells_risers_from_a_slope():
    """Floor-frame grids: three vertical risers 0.17 m tall, 0.3 m apart, 3 m away, all
    their points steep; a 10 deg slope over the same heights with every fifth point steep.
    The risers' share is 1, the slope's 0.2; None where no riser has enough points."""
    from stairsense.methods.geometric import _riser_steep_share

    z = np.linspace(0.0, 0.51, 60)[:, None] * np.ones((1, 40))
    lateral = np.linspace(-0.5, 0.5, 40)[None, :] * np.ones((60, 1))
    risers_x = 3.0 + 0.3 * np.floor(z / 0.17)
    slope_x = 3.0 + z / np.tan(np.radians(10.0))
    travel = np.array([1.0, 0.0])
    modes = 3.0 + 0.3 * np.arange(3)
    risers = np.stack([risers_x, lateral, z], axis=-1)
    assert _riser_steep_share(risers, np.ones(z.shape, bool), 0.0, travel, 0.17, modes,
                              0.05) == 1.0
    slope = np.stack([slope_x, lateral, z], axis=-1)
    every_fifth = (np.arange(z.size) % 5 == 0).reshape(z.shape)
    slope_modes = 3.0 + 0.17 * (np.arange(3) + 0.5) / np.tan(np.radians(10.0))
    assert _riser_steep_share(slope, every_fifth, 0.0, travel, 0.17, slope_modes,
                              0.05) == pytest.approx(0.2, abs=0.05)
    # Nothing where the risers would stand (open risers): no share, not a zero one.
    assert _riser_steep_share(risers, np.ones(z.shape, bool), 0.0, travel, 0.17,
                              modes + 5.0, 0.05) is None
    assert _riser_steep_share(risers, np.ones(z.shape, bool), 0.0, travel, 0.17, modes,
                              0.05, min_points=10_000) is None


def test_box_top_seen_over_its_front_is_not_the_floor():
    """A negatives frame (seed 99, frame 121): two boxes 1.05 m tall fill the bottom of the
    view of a camera 1.27 m high, their tops met first in most image columns; taken for
    the floor (a camera 0.22 m high), the real floor beyond made a drop-off. Only columns
    where a level is met before the boxes' fronts vote: the floor, and no stairs."""
    sim = generate.render_frame(99, 121, "negatives")
    assert sim.truth.label == "none"
    report = GeometricDetector().detect(sim.frame)
    assert report.label == "none", report.stairs
    assert report.camera_height_m == pytest.approx(sim.truth.camera_height_m, abs=0.03)


def _plane_depth(normal_cam, offset_m, intrinsics=CAM) -> np.ndarray:
    """z-depth of the plane n . p = offset seen by the camera (NaN where not in front)."""
    u = (np.arange(intrinsics.width) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(intrinsics.height) - intrinsics.cy) / intrinsics.fy
    rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], 1.0), axis=-1)
    with np.errstate(divide="ignore"):
        z = offset_m / (rays @ np.asarray(normal_cam, float))
    return np.where((z > 0.1) & (z < 10), z, np.nan).astype(np.float32)


@pytest.mark.parametrize("case", ["all_invalid", "tiny", "wall", "ceiling", "floor_only"])
def test_bad_frames_give_none_with_a_reason(case):
    gravity = rotation_from_pitch_roll(20.0).T @ [0, 0, -1.0]
    if case == "all_invalid":
        frame = Frame(depth_m=np.full(CAM.shape, np.nan, np.float32), intrinsics=CAM)
    elif case == "tiny":
        small = CameraIntrinsics(16, 12, 10.0, 10.0, 7.5, 5.5)
        frame = Frame(depth_m=np.ones((12, 16), np.float32), intrinsics=small)
    elif case == "wall":  # a wall 1.5 m ahead fills the view, no IMU
        frame = Frame(depth_m=_plane_depth([0, 0, 1], 1.5), intrinsics=CAM)
    elif case == "ceiling":  # looking up at a ceiling, IMU says so
        up_tilted = rotation_from_pitch_roll(-60.0).T @ [0, 0, 1.0]
        frame = Frame(depth_m=_plane_depth(up_tilted, 1.2), intrinsics=CAM,
                      gravity=-up_tilted)
    else:
        floor_normal = -(np.asarray(gravity))  # floor 1.2 m below, camera pitched 20 deg
        frame = Frame(depth_m=_plane_depth(-floor_normal, 1.2), intrinsics=CAM, gravity=gravity)
    report = GeometricDetector().detect(frame)
    assert report.label == "none"
    assert report.stairs is None
    assert report.extra["reason"]
    if case == "floor_only":
        assert report.camera_height_m == pytest.approx(1.2, abs=0.01)


SHIAOMING = "realdata/Shiaoming__stair-perception/samples"
SHIAOMING_CAMERA = CameraIntrinsics(512, 424, 365.3, 365.3, 254.7, 208.6, 0.001)


@pytest.mark.parametrize("sample", ["0000", "0001"])
def test_real_kinect_stairs_are_up(shared_dir, sample):
    """Zhao et al.'s mock-up staircase: SOURCE.md measures risers of about 0.07-0.11 m,
    treads 0.27-0.28 m and, in 0001, the floor 0.58 m below the camera."""
    path = shared_dir / SHIAOMING / f"{sample}_depth.png"
    frame = Frame(depth_m=read_depth(path, SHIAOMING_CAMERA), intrinsics=SHIAOMING_CAMERA)
    report = GeometricDetector().detect(frame)
    assert report.label == "up"
    assert 0.07 <= report.stairs.riser_height_m <= 0.11
    if sample == "0001":
        assert report.stairs.tread_depth_m == pytest.approx(0.275, abs=0.02)
        assert report.camera_height_m == pytest.approx(0.58, abs=0.03)


def test_real_stone_staircase_is_detected(shared_dir):
    for path in sorted(glob.glob(str(shared_dir / "realdata/moatazelmasry2__stair_perception"
                                     / "pcds/*.pcd"))):
        report = get_detector("geometric").detect(load_frame(path))
        assert report.label in ("up", "down"), path
        assert 0.10 <= report.stairs.riser_height_m <= 0.22


def test_real_pcl_scenes_are_none(shared_dir):
    paths = sorted(glob.glob(str(shared_dir / "realdata/PointCloudLibrary__pcl/test/**/*.pcd"),
                             recursive=True))
    assert len(paths) == 7
    detector = GeometricDetector()
    for path in paths:
        report = detector.detect(load_frame(path))
        assert report.label == "none", path
    people = detector.detect(load_frame(shared_dir / "realdata/PointCloudLibrary__pcl/test"
                                        / "five_people.pcd"))
    assert people.camera_height_m == pytest.approx(1.27, abs=0.05)  # PCL's floor plane


@pytest.mark.parametrize("direction", ["up", "down"])
def test_unorganized_cloud_gives_the_same_flight(direction):
    """The same frame as a shuffled, unorganized camera-frame cloud (PCD / PLY style)."""
    frame, truth = render_flight(direction, D435Sensor(serial=5))
    points = depth_to_points(frame.depth_m, frame.intrinsics).reshape(-1, 3)
    points = points[np.isfinite(points[:, 2])]
    points = points[np.random.default_rng(0).permutation(len(points))]
    cloud = Frame(points_m=points, gravity=frame.gravity, source="cloud")
    report = GeometricDetector().detect(cloud)
    assert report.label == direction
    assert report.stairs.riser_height_m == pytest.approx(truth.stairs.riser_height_m, abs=0.012)
    assert report.stairs.first_step.distance_m == pytest.approx(
        truth.stairs.first_step.distance_m, abs=0.05)
    assert report.camera_height_m == pytest.approx(truth.camera_height_m, abs=0.03)


def test_cloud_behind_the_camera_is_none():
    points = np.random.default_rng(1).normal(size=(500, 3)).astype(np.float32)
    points[:, 2] = -np.abs(points[:, 2]) - 1.0
    report = GeometricDetector().detect(Frame(points_m=points))
    assert report.label == "none" and "points in front" in report.extra["reason"]


def test_camera_looking_straight_down_is_none_not_a_crash():
    gravity = np.array([0.0, 0.0, 1.0])  # optical axis along gravity
    depth = np.full(CAM.shape, 1.2, np.float32)
    report = GeometricDetector().detect(Frame(depth_m=depth, intrinsics=CAM, gravity=gravity))
    assert report.label == "none" and "straight up or down" in report.extra["reason"]


@pytest.mark.parametrize("n", [1, 2, 7, 50, 1001])
def test_quantiles_match_numpy_percentile(n):
    """The partial-sort quantiles the detector uses interpolate as ``np.percentile``."""
    from stairsense.methods.geometric import _quantiles

    x = np.random.default_rng(n).normal(size=n)
    fractions = (0.0, 0.02, 0.5, 0.95, 0.98, 1.0)
    assert _quantiles(x, fractions) == pytest.approx(
        np.percentile(x, [100 * f for f in fractions]), abs=1e-12)
    assert np.isnan(_quantiles(np.zeros(0), (0.5,))[0])


def test_plane_slopes_ignore_what_lies_off_the_floor():
    """A floor tilted 1 deg (slopes 0.015, -0.009), its range noise growing with distance,
    and a mat 4.5-6 cm thick over its far end, within the 6 cm of the floor's level that
    are fitted: one fit tilts towards the mat, the refits keep to the floor."""
    from stairsense.methods.geometric import _plane_slopes
    rng = np.random.default_rng(5)
    xy = rng.uniform([0.5, -2.0], [5.0, 2.0], (3000, 2))
    z = (-1.2 + 0.015 * xy[:, 0] - 0.009 * xy[:, 1]
         + rng.normal(0.0, 1.0, 3000) * 0.002 * xy[:, 0])
    mat = xy[:, 0] > 4.3
    z[mat] += rng.uniform(0.045, 0.06, mat.sum())
    p = np.column_stack([xy, z])
    assert _plane_slopes(p, 0.02, rounds=1)[0] > 0.02
    a, b = _plane_slopes(p, 0.02)
    assert a == pytest.approx(0.015, abs=0.0015) and b == pytest.approx(-0.009, abs=0.001)
    assert _plane_slopes(np.column_stack([xy[:, 0], xy[:, 0], z]), 0.02) == (0.0, 0.0)


def test_tall_columns_are_walls_and_posts_not_risers():
    """Three risers 0.17 m tall, 0.3 m apart, a wall 2 m tall beyond them and a post
    beside them, as floor-frame points: only the wall's and the post's are tall."""
    rng = np.random.default_rng(5)
    risers = [np.column_stack([np.full(400, 2.0 + 0.3 * k) + rng.normal(0, 0.02, 400),
                               rng.uniform(-0.5, 0.5, 400),
                               rng.uniform(0.17 * k, 0.17 * (k + 1), 400)]) for k in range(3)]
    wall = np.column_stack([np.full(2000, 3.2), rng.uniform(-0.5, 0.5, 2000),
                            rng.uniform(0.0, 2.0, 2000)])
    post = np.column_stack([np.full(200, 2.3), np.full(200, 0.8), rng.uniform(0, 1.0, 200)])
    p = np.concatenate([*risers, wall, post])
    from stairsense.methods.geometric import _tall_columns

    tall = _tall_columns(p, 0.1, 0.6)
    assert not tall[:1200].any()
    assert tall[1200:].all()
    assert _tall_columns(p[:0], 0.1, 0.6).shape == (0,)
    # The same scene again 2 km away (cells spread sparsely), and in float32.
    far = np.concatenate([p, p + [2000.0, 0.0, 0.0]])
    np.testing.assert_array_equal(_tall_columns(far, 0.1, 0.6), np.concatenate([tall, tall]))
    np.testing.assert_array_equal(_tall_columns(p.astype(np.float32), 0.1, 0.6), tall)


def test_best_comb_finds_the_regular_edges_among_clutter():
    """Groups of points along a direction: edge j at 1.2 - 0.3 j (a comb going down) in
    each, plus clutter spread over 3 m; the comb is found with its sign, and a comb of a
    wrong run fills fewer groups."""
    from stairsense.methods.geometric import _best_comb

    rng = np.random.default_rng(3)
    groups = [np.concatenate([1.2 - 0.3 * j + rng.normal(0.0, 0.01, 20),
                              rng.uniform(-1.5, 1.5, 15)]) for j in range(4)]
    s0, run = _best_comb(groups, [0.3], 0.04, 8)
    assert s0 == pytest.approx(1.2, abs=0.02)
    assert run == pytest.approx(-0.3)
    s0, run = _best_comb(groups, list(np.arange(0.15, 0.56, 0.02)), 0.04, 8)
    assert s0 == pytest.approx(1.2, abs=0.02) and run == pytest.approx(-0.3, abs=0.011)
    assert _best_comb([rng.uniform(0, 3, 5)], [0.3], 0.04, 8) is None


def test_column_transitions_walk_up_each_column():
    """A 7 x 3 grid of level indices (-1: on no level), row 0 the top of the image: walking
    up each column, a transition is the last point of one level and the first of the next,
    which must hold for two points in a row; points on no level in between are skipped. A
    lone point of another level is walked off (back onto a level that holds), not into."""
    from stairsense.methods.geometric import _column_transitions

    level_of = np.array([[5, 2, -1],
                         [5, 2, -1],
                         [-1, 2, 0],
                         [1, 3, 0],
                         [1, 2, -1],
                         [0, 2, 0],
                         [0, 2, 0]], dtype=np.int32)
    found = sorted(map(tuple, _column_transitions(level_of).tolist()))
    # (row, col, level from, level to, row to)
    assert found == [(3, 0, 1, 5, 1), (3, 1, 3, 2, 2), (5, 0, 0, 1, 4)]
    assert _column_transitions(np.full((4, 3), -1, np.int32)).shape == (0, 5)
    assert _column_transitions(np.zeros((4, 3), np.int32)).shape == (0, 5)


def test_low_power_424x240_bench_seat_filling_the_view_is_no_flight():
    """Benchmark scene 138 (seed 2026) in the 424x240 mode: a bench 0.88 m before a camera
    1.14 m high, its seat filling the bottom of the view and taken for the floor. Noise on
    the seat's front made a sparse level a step lower, running into the seat in 4 image
    columns, which passed for the real floor under a first tread (a flight up of three,
    at 0.99): a real floor runs into the tread in ``min_extension_points`` columns."""
    sim, report = detect_rendered(2026, 138, camera="d435-424x240")
    assert sim.truth.label == "none"
    assert report.label == "none", report.stairs


def test_stray_levels_half_way_between_treads_do_not_halve_the_rise():
    """Levels of a flight up (20 cm risers) and two strays half-way between its upper
    treads (55 and 82 points against the 369-3844 of the treads beside them): half the
    rise fills more steps, but the chain of the whole rise, which leaves out only the
    strays, stands. A flight down whose lower floor holds most points keeps its every
    level (the tread left out by twice the rise holds 1182 points)."""
    def support(i, j):  # every step seen in 50 columns
        return 50

    up = _regular_chain(np.array([0.0, 0.183, 0.385, 0.49, 0.589, 0.692]),
                        np.array([10000, 3844, 1724, 55, 369, 82]), 0, 1, 0.07, 0.24,
                        support, 4)
    assert up == [(0, 0), (1, 1), (2, 2), (4, 3)]
    down = _regular_chain(np.array([-0.456, -0.338, -0.228, -0.115, 0.0]),
                          np.array([16818, 629, 655, 1182, 21460]), 4, -1, 0.07, 0.24,
                          support, 4)
    assert down == [(4, 0), (3, 1), (2, 2), (1, 3), (0, 4)]
    sim, report = detect_rendered(2026, 194, camera="d435-424x240")
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == sim.truth.stairs.num_steps == 4
    assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                         abs=0.012)


@pytest.mark.parametrize("seed,index,label", [(2026, 280, "up"), (2026, 57, "up"),
                                               (77, 13, "none"), (77, 108, "none")])
def test_low_power_424x240_flat_test_spans_as_many_image_rows_as_at_848x480(seed, index,
                                                                            label):
    """424x240 frames (the D435's low-power mode: one image row per grid row, twice the
    range noise per pixel of 848x480). Two flights up, 1.07 m (a landing, 11 cm risers)
    and 2.25 m away (a spiral), were "none": with row differences over two image rows,
    their treads' advance was lost in the noise; over four, as at 848x480, they are found,
    the first step within 3 cm and the riser within 1.2 cm. Furniture 3.1 m away and a
    bookshelf 2.9 m away were a step up; they are none."""
    sim, report = detect_rendered(seed, index, camera="d435-424x240")
    assert sim.truth.label == report.label == label
    if label == "up":
        assert report.stairs.first_step.distance_m == pytest.approx(
            sim.truth.stairs.first_step.distance_m, abs=0.03)
        assert report.stairs.riser_height_m == pytest.approx(sim.truth.stairs.riser_height_m,
                                                             abs=0.012)


def test_low_power_424x240_bench_seat_over_the_floor_is_no_flight_with_a_tread_unseen():
    """Benchmark scene 167 (seed 2026) in the 424x240 mode: a bench 2.9 m before a camera
    1.17 m high. Its seat, 0.42 m up, and its back, a rise higher, passed for the second
    and third treads of a flight whose first tread was unseen (up 4, at 1.0). A first tread
    unseen lies between the floor's end and the next level's start, a run deep; the seat
    starts where the floor ends (it overhangs it): no flight."""
    sim, report = detect_rendered(2026, 167, camera="d435-424x240")
    assert sim.truth.label == "none" and sim.truth.extra["truth"]["family"] == "bench"
    assert report.label == "none", report.stairs


@pytest.mark.parametrize("index", [127, 144])
def test_low_power_424x240_ramp_start_is_no_step_down(index):
    """Benchmark scenes 127 and 144 (seed 2026) in the 424x240 mode: ramps falling away
    2.5-2.8 m before the camera. Their height bands make a level 13-19 cm below the floor,
    which passed for one step down (at 0.84 and 0.96). A step down seen from above hides
    the lower tread behind its nosing, so the range jumps along its edge (27-75 jumps on
    the single steps down found so, in 14-19 columns); where a ramp starts, the surface
    runs on: 7 and 9 jumps, no step."""
    sim, report = detect_rendered(2026, index, camera="d435-424x240")
    assert sim.truth.label == "none" and sim.truth.extra["truth"]["family"] == "ramp"
    assert report.label == "none", report.stairs


def test_low_power_424x240_frames_are_detected():
    """Benchmark scene 97 (seed 2026) from the D435's 424x240 mode (848x480 binned: twice
    the range noise at one range), a flight up 1.2 m away: the grid is the same size, and
    the flight is found whole, its riser within 1 cm and its first step within 5 cm."""
    sim, report = detect_rendered(2026, 97, camera="d435-424x240")
    assert sim.frame.depth_m.shape == (240, 424)
    truth = sim.truth.stairs
    assert report.label == sim.truth.label == "up"
    assert report.stairs.num_steps == truth.num_steps
    assert report.stairs.riser_height_m == pytest.approx(truth.riser_height_m, abs=0.01)
    assert report.stairs.first_step.distance_m == pytest.approx(
        truth.first_step.distance_m, abs=0.05)


def test_flight_width_leaves_out_an_edge_widened_alone_and_a_drop_off():
    """The widest edge, but for one more than twice the others' median (a wall beside one
    riser) among three or more; descending, the floor's drop-off is not the flight's."""
    assert _flight_width_m([6.3, 1.71, 1.58, 1.44], "up") == 1.71
    assert _flight_width_m([1.2, 0.9, 1.1], "up") == 1.2  # partly out of view: the widest
    assert _flight_width_m([0.6, 4.2], "up") == 4.2  # two edges: no median to judge by
    assert _flight_width_m([9.0, 1.2, 1.1], "down") == 1.2
    assert _flight_width_m([9.0], "down") == 9.0


def test_an_edge_that_falls_along_a_ramp_is_no_drop_off():
    """Negatives frame 259 (seed 99): the camera stands on a walkway 0.51 m high whose ramp
    falls away at 4.9 deg, obliquely (heading -30 deg). Where the walkway meets the ramp
    the range jumps, but the edge's height falls along it by 4 deg: no floor's drop-off,
    which is level (it passed for two steps down)."""
    sim, report = detect_rendered(99, 259, "negatives")
    assert sim.truth.extra["truth"]["family"] == "ramp"
    assert report.label == "none"
