"""The simulator against analytic geometry and the sensor model against its own formula."""

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("open3d", reason="the simulator needs the sim extra (Open3D)")

from stairsense.geometry import project_points, rotation_from_pitch_roll
from stairsense.sim import scenes
from stairsense.sim.generate import CAMERA_PRESETS
from stairsense.sim.materials import MaterialSet
from stairsense.sim.mesh import SceneMesh, aabb
from stairsense.sim.render import CameraPose, Lighting, Renderer
from stairsense.sim.sensor import D435Sensor, IdealSensor
from stairsense.sim.truth import LABEL_RISER_BASE, LABEL_TREAD_BASE, frame_truth

CAM = CAMERA_PRESETS["d435-640x480"]
LIGHT = Lighting(direction=np.array([0.3, 0.2, 0.93]))


def _scene(*boxes, material="concrete"):
    """A scene of axis-aligned boxes ((lo, hi, kind) triples) and nothing else."""
    rng = np.random.default_rng(0)
    mesh, materials = SceneMesh(), MaterialSet(rng)
    m = materials.add(material)
    for lo, hi, kind in boxes:
        v, t = aabb(lo, hi)
        mesh.add(v, t, kind, m)
    return scenes.Scene(family="test", mesh=mesh, materials=materials)


IDEAL = IdealSensor()


def _render(scene, pose, sensor=IDEAL, seed=0, camera=CAM):
    rng = np.random.default_rng(seed)
    result = Renderer(scene).render(pose, camera, LIGHT, rng)
    return result, sensor.apply(result.depth_ideal_m, camera, result.surface, rng)


def test_floor_plane_depth_matches_ray_plane_intersection():
    height, pitch, roll = 1.1, 30.0, 4.0
    scene = _scene(((-50, -50, -0.1), (50, 50, 0.0), "floor"))
    pose = CameraPose(np.array([0.0, 0.0, height]), 0.0, pitch, roll)
    _, depth = _render(scene, pose)
    rot = rotation_from_pitch_roll(pitch, roll)
    u, v = np.meshgrid(np.arange(CAM.width), np.arange(CAM.height))
    rays = np.stack([(u - CAM.cx) / CAM.fx, (v - CAM.cy) / CAM.fy, np.ones(u.shape)], -1)
    down = rays @ rot.T
    expected = np.where(down[..., 2] < -1e-3, height / np.maximum(-down[..., 2], 1e-9), np.nan)
    near = expected < 40.0  # the ground is a 100 m square
    assert near.sum() > 0.4 * near.size
    assert np.nanmax(np.abs(depth[near] - expected[near])) < 1e-4
    assert np.all(np.isnan(depth[np.isnan(expected)]))


def test_frontal_wall_noise_matches_model_within_ten_percent():
    sensor = D435Sensor(warp_rms_px=0.0, base_dropout=0.0, serial=3)
    for z in (1.0, 2.5):
        scene = _scene(((z, -20, -20), (z + 0.2, 20, 20), "wall"))
        pose = CameraPose(np.array([0.0, 0.0, 0.0]), 0.0, 0.0, 0.0)
        _, depth = _render(scene, pose, sensor=sensor, seed=7)
        patch = depth[100:380, 100:540]
        err = patch[np.isfinite(patch)] - z
        measured = float(err.std())
        model = float(sensor.sigma_z(z, CAM.fx))
        assert abs(measured / model - 1.0) < 0.10, (z, measured, model)
        assert abs(float(err.mean())) < 0.2 * model


def test_warp_is_a_smooth_per_unit_bias():
    a = D435Sensor(serial=1).warp_field((480, 640))
    b = D435Sensor(serial=1).warp_field((480, 640))
    c = D435Sensor(serial=2).warp_field((480, 640))
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert 0.005 < a.std() < 0.1
    assert np.abs(np.diff(a, axis=1)).max() < 0.01  # smooth: well under the noise per pixel


def test_stereo_shadow_band_left_of_foreground():
    z_fg, z_bg = 1.0, 3.0
    sensor = D435Sensor(base_dropout=0.0, flying_pixel_prob=0.0, fattening_prob=0.0)
    scene = _scene(((z_bg, -20, -20), (z_bg + 0.1, 20, 20), "wall"),
                   ((z_fg, -0.2, -0.3), (z_fg + 0.2, 0.2, 0.3), "obstacle"))
    pose = CameraPose(np.array([0.0, 0.0, 0.0]))
    result, depth = _render(scene, pose, sensor=sensor)
    row = CAM.height // 2
    fg = np.flatnonzero(np.abs(result.depth_ideal_m[row] - z_fg) < 0.01)
    left_edge, right_edge = fg.min(), fg.max()
    band = CAM.fx * sensor.baseline_m * (1 / z_fg - 1 / z_bg)
    invalid_left = np.isnan(depth[row, : left_edge]).sum()
    assert abs(invalid_left - band) <= 2, (invalid_left, band)
    assert np.isnan(depth[row, right_edge + 2: right_edge + 40]).sum() == 0


def test_min_range_and_wet_spill_give_no_depth():
    sensor = D435Sensor(base_dropout=0.0)
    near = 0.5 * sensor.min_z_m(CAM.fx)
    scene = _scene(((near, -5, -5), (near + 0.05, 5, 5), "wall"))
    _, depth = _render(scene, CameraPose(np.zeros(3)), sensor=sensor)
    assert np.isnan(depth).all()
    rng = np.random.default_rng(0)
    mesh, materials = SceneMesh(), MaterialSet(rng)
    v, t = aabb((-5, -5, -0.1), (5, 5, 0.0))
    mesh.add(v, t, "floor", materials.add("concrete"))
    scene = scenes.Scene(family="test", mesh=mesh, materials=materials)
    inst = scenes.add_debris(mesh, materials, rng, (1.5, 0.0), 0.0, "spill")
    result, depth = _render(scene, CameraPose(np.array([0, 0, 1.0]), 0, 40, 0), sensor=sensor)
    spill = result.instance == inst
    assert spill.sum() > 200
    assert np.isnan(depth[spill]).all()
    assert np.isfinite(depth[~spill & np.isfinite(result.depth_ideal_m)]).mean() > 0.95


def _stairs(direction, **kw):
    p = replace(scenes.StairParams(kind="straight", direction=direction, num_steps=6,
                                   riser_m=0.17, tread_m=0.29, width_m=1.2, nosing_m=0.0,
                                   sides="none", distance_m=1.5, heading_deg=10.0,
                                   lateral_m=0.1), **kw)
    return scenes.build_stairs(np.random.default_rng(1), p)


@pytest.mark.parametrize("direction", ["up", "down"])
def test_truth_matches_construction(direction):
    scene = _stairs(direction)
    floor = scene.camera_floor_z_m
    pose = CameraPose(np.array([0.0, 0.0, floor + 1.0]), 0.0, 35.0, 0.0)
    result, _ = _render(scene, pose)
    labels, report, extra = frame_truth(scene, Renderer(scene), pose, CAM, result)
    assert report.label == direction
    s = report.stairs
    assert s.riser_height_m == pytest.approx(0.17, abs=1e-6)
    assert s.tread_depth_m == pytest.approx(0.29, abs=1e-6)
    assert s.first_step.distance_m == pytest.approx(1.5, abs=1e-6)
    assert s.first_step.heading_deg == pytest.approx(10.0, abs=1e-6)
    assert s.first_step.rise_m == pytest.approx(0.17 if direction == "up" else -0.17)
    assert report.camera_height_m == pytest.approx(1.0, abs=1e-4)
    assert 2 <= s.num_steps <= 6 and extra["steps_ahead"] == 6
    # Edge distances grow by one tread per step along the heading.
    d = [st.edge_distance_m for st in s.steps]
    assert np.allclose(np.diff(d), 0.29, atol=1e-6)
    assert set(np.unique(labels)) >= {LABEL_TREAD_BASE + 1}


@pytest.mark.parametrize("num_steps,label", [(1, "none"), (5, "down")])
def test_one_visible_low_edge_is_a_hazard_only_where_the_flight_goes_on(num_steps, label):
    """From a low camera 3 m away only the first nosing of a descending flight with 11 cm
    risers shows. Alone (a kerb-height step) it is no hazard; as the top of five steps,
    the floor ends in a flight down."""
    scene = _stairs("down", riser_m=0.11, tread_m=0.40, num_steps=num_steps, distance_m=3.0,
                    heading_deg=0.0, lateral_m=0.0)
    pose = CameraPose(np.array([0.0, 0.0, scene.camera_floor_z_m + 0.4]), 0.0, 8.0, 0.0)
    result, _ = _render(scene, pose)
    _, report, extra = frame_truth(scene, Renderer(scene), pose, CAM, result)
    assert extra["steps_visible"] == 1 and extra["steps_ahead"] == num_steps
    assert report.label == label
    if label == "down":
        assert report.stairs.num_steps == 1
        assert report.stairs.riser_height_m == pytest.approx(0.11, abs=1e-6)


def test_label_image_edges_lie_on_truth_nosing_lines():
    """Projected nosing lines separate tread k (above, farther) from riser k (below)."""
    scene = _stairs("up", heading_deg=0.0, lateral_m=0.0)
    pose = CameraPose(np.array([0.0, 0.0, 1.2]), 0.0, 30.0, 0.0)
    result, _ = _render(scene, pose)
    labels, _, extra = frame_truth(scene, Renderer(scene), pose, CAM, result)
    rot = rotation_from_pitch_roll(30.0, 0.0)
    checked = 0
    for edge in extra["edges"]:
        if not edge["visible"]:
            continue
        a, b = np.array(edge["nosing_m"])
        pts = a + np.linspace(0.1, 0.9, 20)[:, None] * (b - a)
        cam = (pts - [0.0, 0.0, 1.2]) @ rot
        uv = np.round(project_points(cam, CAM)).astype(int)
        k = edge["index"]
        for u, v in uv:
            if 3 <= v < CAM.height - 3 and 0 <= u < CAM.width:
                assert labels[v - 3, u] == LABEL_TREAD_BASE + k
                assert labels[v + 3, u] == LABEL_RISER_BASE + k
                checked += 1
    assert checked >= 60


def test_obstacle_occludes_edges_and_gets_a_box():
    scene = _stairs("up", heading_deg=0.0, lateral_m=0.0)
    rng = np.random.default_rng(2)
    inst = scenes.add_person(scene.mesh, scene.materials, rng, (1.2, 0.0), 0.0, 0.0)
    scene.objects[inst] = "person"
    pose = CameraPose(np.array([0.0, 0.0, 1.0]), 0.0, 25.0, 0.0)
    result, _ = _render(scene, pose)
    _, _, extra = frame_truth(scene, Renderer(scene), pose, CAM, result)
    person = [b for b in extra["boxes"] if b["class"] == "person"]
    assert len(person) == 1 and person[0]["pixels"] > 1000
    u0, _, u1, _ = person[0]["box"]
    assert u0 < CAM.width / 2 < u1
    assert all(e["visible_length_m"] < 1.2 for e in extra["edges"][:3])


def test_meshes_have_outward_normals():
    """Every closed part's triangles face away from its centre (lighting and labels rely on
    it): boxes, prisms of both windings, cylinders, spheres and the xz-plane prisms."""
    from stairsense.sim.mesh import box, cylinder, sphere, triangle_normals

    parts = [box((1, 2, 3), (1, 1, 1)), cylinder(0.3, 0, 1, (2, 0)), sphere(0.5, (0, 0, 2)),
             scenes._prism_xz([(0, 0), (2, 0.3), (3, 0.3), (3, 0)], -1, 1),
             scenes._prism_xz([(0, 0), (3, 0), (3, 0.3), (2, 0.3)], -1, 1)]
    for v, t in parts:
        n = triangle_normals(v, t)
        outward = (v[t].mean(axis=1) - v.mean(axis=0))
        assert np.all(np.einsum("ij,ij->i", n, outward) > 0)


def _cast_both(scene, pose, camera):
    """The renderer's sparse cast and a cast through every pixel: (depth, triangle) each."""
    from stairsense.geometry import normalized_coordinates

    renderer = Renderer(scene)
    x, y = normalized_coordinates(camera)
    world_from_camera = pose.world_from_camera()
    rotation, origin = world_from_camera.astype(np.float32), pose.position_m.astype(np.float32)
    sparse = renderer._cast_sparse(rotation, origin, x, y, world_from_camera, camera)
    every = renderer._cast(np.arange(camera.width * camera.height), rotation, origin, x, y)
    return renderer, sparse, every


@pytest.mark.parametrize("case", ["thin", "obstacles", "railings"])
def test_sparse_cast_hits_what_casting_every_pixel_hits(case):
    """Pixels filled in between cast grid pixels hit what their own rays hit, even objects
    thinner than the grid's spacing: a 4 mm rod and an 8 mm cube 3 m off (under a pixel),
    people and pots, railing bars. Where the triangles differ, they are coplanar (a tie)."""
    from stairsense.sim import generate

    camera = CAM
    if case == "thin":
        scene = _scene(((-5, -5, -0.1), (5, 5, 0.0), "floor"), ((3.2, -3, 0), (3.3, 3, 2.5), "wall"),
                       ((3.0, -1.0, 1.000), (3.004, 1.0, 1.004), "other"),
                       ((3.0, 0.3, 0.80), (3.008, 0.308, 0.808), "other"),
                       ((2.9, -1.2, 0.7), (2.904, -1.196, 1.3), "other"))
        pose = CameraPose(np.array([0.0, 0.0, 1.0]), 0.0, 5.0, 1.0)
    else:
        preset = generate.PRESETS["obstacles" if case == "obstacles" else "stairs"]
        rng = np.random.default_rng([5, 1 if case == "obstacles" else 8])
        family = "straight:up" if case == "obstacles" else "landing:up"
        scene = generate.sample_scene(rng, family, preset)
        pose = generate.sample_pose(rng, scene)
        camera = CAMERA_PRESETS["d435-848x480"]
    renderer, (t_sparse, prim_sparse), (t_every, prim_every) = _cast_both(scene, pose, camera)
    hit = np.isfinite(t_every)
    assert np.array_equal(np.isfinite(t_sparse), hit)
    np.testing.assert_allclose(t_sparse[hit], t_every[hit], rtol=1e-5)
    differ = prim_sparse != prim_every
    planes = renderer._planes
    assert np.allclose(planes[prim_sparse[differ]], planes[prim_every[differ]], atol=1e-5)
    if case == "thin":  # the rod, the cube and the bar are all seen, and only by few pixels
        seen = np.bincount(prim_every[hit], minlength=len(planes))
        assert all(0 < seen[12 * k: 12 * k + 12].sum() < 2000 for k in (2, 3, 4))
