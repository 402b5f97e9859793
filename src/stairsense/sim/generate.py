"""Sampling whole frames (scene, objects, camera rig, sensor) and sequences, deterministically.

A frame is fully determined by ``(seed, index, preset)``: its random generator is
``numpy.random.default_rng([seed, index])`` (a sequence uses ``[seed, 0]`` for its scene
and ``[seed, index]`` for per-frame noise).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from stairsense.geometry import rotation_from_pitch_roll
from stairsense.sim import scenes
from stairsense.sim.lidar import LIDARS, lidar_pose, scan_frame
from stairsense.sim.render import CameraPose, Lighting, Renderer
from stairsense.sim.scenes import Scene
from stairsense.sim.sensor import D435Sensor, IdealSensor
from stairsense.sim.truth import frame_truth
from stairsense.types import CameraIntrinsics, Frame, StairReport

# RealSense D435 / D435i depth-stream intrinsics at four common modes: typical factory
# calibrations (the depth module's ~87 x 58 deg field of view at 16:9, cropped at 4:3);
# 424x240, the low-power mode, is 848x480 binned (twice the range noise at one range).
CAMERA_PRESETS = {
    "d435-424x240": CameraIntrinsics(424, 240, 212.5, 212.5, 211.5, 119.5),
    "d435-640x480": CameraIntrinsics(640, 480, 385.0, 385.0, 319.5, 239.5),
    "d435-848x480": CameraIntrinsics(848, 480, 425.0, 425.0, 423.5, 239.5),
    "d435-1280x720": CameraIntrinsics(1280, 720, 640.0, 640.0, 639.5, 359.5),
}

STAIR_KINDS = ("straight", "landing", "l_shaped", "spiral", "flared")
NEGATIVE_FAMILIES = ("floor", "corridor", "ramp", "kerb", "furniture", "table", "bench",
                     "bookshelf", "striped_wall")
# d435-noisy: a D435 in poor conditions (dim light, little texture), twice the subpixel
# noise and the calibration warp; for testing and calibrating robustness.
SENSORS = {"d435": D435Sensor, "ideal": IdealSensor,
           "d435-noisy": partial(D435Sensor, subpixel_rms_px=0.16, warp_rms_px=0.08,
                                 name="d435-noisy")}
IMU_TILT_SIGMA_DEG = 0.6     # D435i accelerometer at rest after factory calibration
WALK_IMU_TILT_SIGMA_DEG = 1.5  # gravity estimate while walking (body acceleration)


@dataclass(frozen=True)
class Preset:
    """A dataset recipe: which scene families, cameras and extras, in what proportions."""

    name: str
    families: dict
    cameras: dict = field(default_factory=lambda: {"d435-640x480": 0.4, "d435-848x480": 0.45,
                                                   "d435-1280x720": 0.15})
    gravity_prob: float = 0.75
    obstacle_prob: float = 0.25
    debris_prob: float = 0.25
    sequence: str | None = None
    description: str = ""


def _stairs(weight_up: float, weight_down: float) -> dict:
    shares = {"straight": 0.45, "landing": 0.15, "l_shaped": 0.15, "spiral": 0.1, "flared": 0.15}
    out = {}
    for kind, share in shares.items():
        out[f"{kind}:up"] = share * weight_up
        out[f"{kind}:down"] = share * weight_down
    return out


_NEGATIVES = {f: 1.0 / len(NEGATIVE_FAMILIES) for f in NEGATIVE_FAMILIES}

PRESETS = {p.name: p for p in [
    Preset("mixed", {**_stairs(0.3, 0.3), **{k: 0.4 * v for k, v in _NEGATIVES.items()}},
           description="every stair build up and down (60 %) and every hard negative (40 %)"),
    Preset("stairs", _stairs(0.5, 0.5), description="stairs only, up and down"),
    Preset("up", _stairs(1.0, 0.0), description="ascending stairs only"),
    Preset("down", _stairs(0.0, 1.0), description="descending stairs only"),
    Preset("negatives", _NEGATIVES, description="scenes without stairs only"),
    Preset("obstacles", _stairs(0.5, 0.5), obstacle_prob=1.0, debris_prob=0.6,
           description="stairs with people, pots and debris on them"),
    Preset("walk-up", {"straight:up": 1.0}, cameras={"d435-848x480": 1.0}, gravity_prob=1.0,
           obstacle_prob=0.0, debris_prob=0.0, sequence="up",
           description="a 30 fps walk towards and up a staircase (one scene per seed)"),
    Preset("walk-down", {"straight:down": 1.0}, cameras={"d435-848x480": 1.0},
           gravity_prob=1.0, obstacle_prob=0.0, debris_prob=0.0, sequence="down",
           description="a 30 fps walk towards and down a staircase (one scene per seed)"),
]}


@dataclass
class SimFrame:
    """A rendered frame with its truth: the SPEC report, extra truth and the label image."""

    frame: Frame
    truth: StairReport
    labels: np.ndarray


def _choice(rng: np.random.Generator, weights: dict) -> str:
    names = sorted(weights)
    p = np.array([weights[n] for n in names], dtype=float)
    return names[int(rng.choice(len(names), p=p / p.sum()))]


def unit_intrinsics(rng: np.random.Generator, preset: str) -> CameraIntrinsics:
    """A unit's calibration: the preset with focal length within 1 % and principal point
    within 4 px, as factory calibrations of D435 units spread."""
    base = CAMERA_PRESETS[preset]
    f = base.fx * (1.0 + rng.uniform(-0.01, 0.01))
    return replace(base, fx=f, fy=f * (1.0 + rng.uniform(-0.002, 0.002)),
                   cx=base.cx + rng.uniform(-4, 4), cy=base.cy + rng.uniform(-4, 4))


def measured_gravity(rng: np.random.Generator, true_gravity: np.ndarray,
                     sigma_deg: float) -> np.ndarray:
    """True gravity tilted by an IMU error of ``sigma_deg`` per axis."""
    err = np.radians(rng.normal(0.0, sigma_deg, 2))
    axis = np.cross(true_gravity, [1.0, 0.0, 0.0])
    axis2 = np.cross(true_gravity, axis)
    g = true_gravity + err[0] * axis / np.linalg.norm(axis) + err[1] * axis2 / np.linalg.norm(
        axis2)
    return g / np.linalg.norm(g)


def sample_scene(rng: np.random.Generator, family: str, preset: Preset) -> Scene:
    """A scene of ``family`` (``kind:direction`` for stairs), dressed with objects."""
    if ":" not in family:
        return scenes.build_negative(rng, family)
    kind, direction = family.split(":")
    params = scenes.sample_stair_params(rng, kind, direction)
    if preset.sequence:
        params = replace(params, distance_m=rng.uniform(3.0, 5.0), heading_deg=rng.uniform(-5, 5),
                         lateral_m=rng.uniform(-0.1, 0.1), sides="walls",
                         num_steps=int(rng.integers(4, 13)), top_depth_m=12.0)
    scene = scenes.build_stairs(rng, params)
    if rng.random() < preset.obstacle_prob:
        _add_obstacles(rng, scene)
    if rng.random() < preset.debris_prob:
        _add_debris(rng, scene)
    return scene


def _tread_spots(scene: Scene) -> list[tuple[np.ndarray, float, np.ndarray]]:
    """(centre xy, height, edge direction xy) of each tread of the flight, bottom first,
    and of the floor just before the first riser."""
    f = scene.flight
    spots = []
    for i in range(f.num_risers):
        a, b = f.nosing_m[i][:, :2]
        run = f.runs_m[i] if np.isfinite(f.runs_m[i]) else f.tread_design_m
        centre = 0.5 * (a + b) + f.ascent_dir[i] * 0.5 * run
        spots.append((centre, float(f.levels_m[i + 1]), (b - a) / np.linalg.norm(b - a)))
    a, b = f.foot_m[0][:, :2]
    spots.insert(0, (0.5 * (a + b) - f.ascent_dir[0] * 0.4, float(f.levels_m[0]),
                     (b - a) / np.linalg.norm(b - a)))
    return spots


def _add_obstacles(rng: np.random.Generator, scene: Scene) -> None:
    """A person or a pot plant (sometimes both) on the flight, off-centre, none within
    0.6 m of the camera."""
    spots = _tread_spots(scene)
    near = spots[: min(len(spots), 6)]
    for cls in rng.choice(["person", "pot"], size=int(rng.integers(1, 3))):
        centre, z, along = near[int(rng.integers(len(near)))]
        offset = rng.uniform(-0.35, 0.35) * scene.flight.width_m
        xy = centre + along * offset
        if np.hypot(*xy) < 0.6:
            continue  # not where the camera (at the world origin) stands
        if cls == "person":
            inst = scenes.add_person(scene.mesh, scene.materials, rng, xy, z,
                                     rng.uniform(0, 2 * np.pi))
        else:
            inst = scenes.add_pot_plant(scene.mesh, scene.materials, rng, xy, z)
        scene.objects[inst] = str(cls)


def _add_debris(rng: np.random.Generator, scene: Scene) -> None:
    spots = _tread_spots(scene)[1:]
    for _ in range(int(rng.integers(1, 4))):
        centre, z, along = spots[int(rng.integers(len(spots)))]
        xy = centre + along * rng.uniform(-0.35, 0.35) * scene.flight.width_m
        kind = str(rng.choice(["stain", "spill"]))
        inst = scenes.add_debris(scene.mesh, scene.materials, rng, xy, z, kind)
        scene.objects[inst] = kind


def sample_pose(rng: np.random.Generator, scene: Scene) -> CameraPose:
    """Camera rig: height 0.3-1.6 m over its floor (robot to head), pitched towards the
    stairs (or 0-60 deg down elsewhere), a little roll."""
    height = rng.uniform(0.3, 1.6)
    if scene.flight is not None:
        p = scene.params
        shown = min(p["num_steps"], 4)
        ahead = p["distance_m"] + 0.5 * shown * p["tread_m"]
        dz = 0.5 * shown * p["riser_m"] * (1 if scene.direction == "up" else -1)
        pitch = np.degrees(np.arctan2(height - dz, ahead)) + rng.normal(0.0, 7.0)
    else:
        pitch = rng.normal(25.0, 12.0)
    return CameraPose(position_m=np.array([0.0, 0.0, scene.camera_floor_z_m + height]),
                      yaw_deg=0.0, pitch_down_deg=float(np.clip(pitch, -10.0, 75.0)),
                      roll_deg=float(np.clip(rng.normal(0.0, 3.0), -10.0, 10.0)))


def _render_frame(scene: Scene, renderer: Renderer, pose: CameraPose,
                  intrinsics: CameraIntrinsics, sensor, rng: np.random.Generator,
                  gravity_sigma_deg: float | None, source: str, index: int,
                  timestamp_s: float) -> SimFrame:
    lighting = Lighting.sample(rng)
    render = renderer.render(pose, intrinsics, lighting, rng)
    depth = sensor.apply(render.depth_ideal_m, intrinsics, render.surface, rng)
    labels, report, extra = frame_truth(scene, renderer, pose, intrinsics, render)
    true_gravity = rotation_from_pitch_roll(pose.pitch_down_deg, pose.roll_deg).T @ [0, 0, -1.0]
    measured = None
    if gravity_sigma_deg is not None:
        measured = measured_gravity(rng, true_gravity, gravity_sigma_deg)
    camera = intrinsics.with_gravity(None if measured is None else measured.round(6))
    extra.update(gravity_true=true_gravity.round(6).tolist(),
                 gravity_measured=None if measured is None else measured.round(6).tolist(),
                 sensor=getattr(sensor, "name", "ideal"),
                 lighting={"ambient": round(lighting.ambient, 3),
                           "intensity": round(lighting.intensity, 3)})
    report.source = source
    report.frame = index
    report.extra = {"truth": extra}
    frame = Frame(depth_m=depth, intrinsics=camera, color=render.color, timestamp_s=timestamp_s,
                  source=source, index=index)
    return SimFrame(frame=frame, truth=report, labels=labels)


def make_sensor(name: str, serial: int):
    if name not in SENSORS:
        raise ValueError(f"unknown sensor {name!r}; choose from {', '.join(SENSORS)}")
    return SENSORS[name]() if name == "ideal" else SENSORS[name](serial=serial)


def render_frame(seed: int, index: int, preset: str = "mixed", camera: str | None = None,
                 sensor: str = "d435", family: str | None = None) -> SimFrame:
    """One independent frame of a single-frame preset; deterministic for (seed, index). A
    LiDAR ``sensor`` (:data:`~stairsense.sim.lidar.LIDARS`) scans the scene from the
    camera's place, level (:func:`~stairsense.sim.lidar.scan_frame`): an unorganized
    frame, with no camera."""
    p = PRESETS[preset]
    rng = np.random.default_rng([seed, index])
    fam = family or _choice(rng, p.families)
    scene, renderer, pose = _scene_and_pose(rng, fam, p)
    source = f"{preset}_{index:05d}"
    if sensor in LIDARS:
        return SimFrame(*scan_frame(scene, renderer, lidar_pose(rng, pose), LIDARS[sensor],
                                    rng, source, index))
    intrinsics = unit_intrinsics(rng, camera or _choice(rng, p.cameras))
    gravity_sigma = IMU_TILT_SIGMA_DEG if rng.random() < p.gravity_prob else None
    sensor_model = make_sensor(sensor, serial=int(rng.integers(1 << 30)))
    return _render_frame(scene, renderer, pose, intrinsics, sensor_model, rng,
                         gravity_sigma, source, index, 0.0)


def _scene_and_pose(rng: np.random.Generator, fam: str, p: Preset):
    """A scene of family ``fam``, its renderer and a camera pose not inside it."""
    for _ in range(100):
        scene = sample_scene(rng, fam, p)
        pose = sample_pose(rng, scene)
        renderer = Renderer(scene)
        # A curved flight can sweep over the spot the camera stands on: draw again.
        below = renderer.cast_down(pose.position_m[:2], float(pose.position_m[2]))
        if not below > scene.camera_floor_z_m + 0.01:
            break
    else:
        raise RuntimeError(f"family {fam!r}: every scene drawn covers the camera's spot")
    return scene, renderer, pose


def walk_path(scene: Scene, t_s: np.ndarray, rng: np.random.Generator,
              height_m: float, speed_mps: float, pitch_deg: float) -> list[CameraPose]:
    """Camera poses of a person walking along the flight's travel direction at
    ``speed_mps``, starting at the origin: the body rises or falls smoothly with the steps
    (interpolating between tread centres) and bobs at the step frequency."""
    f = scene.flight
    d, tread = scene.params["distance_m"], scene.params["tread_m"]
    heading = np.radians(scene.params["heading_deg"])
    n = f.num_risers
    # Floor height against distance walked: level k reached over tread k's centre.
    levels = f.levels_m if scene.direction == "up" else f.levels_m[::-1]
    marks = d + tread * (np.arange(n + 1) - 0.5)
    s = speed_mps * t_s
    floor = np.interp(s, marks, levels)
    step_hz = speed_mps / rng.uniform(0.65, 0.75)
    phase = 2 * np.pi * step_hz * t_s
    bob = rng.uniform(0.015, 0.03) * np.sin(phase)
    sway = rng.uniform(0.005, 0.015) * np.sin(0.5 * phase)
    travel = np.array([np.cos(heading), np.sin(heading)])
    side = np.array([-travel[1], travel[0]])
    poses = []
    for k in range(len(t_s)):
        xy = travel * s[k] + side * sway[k]
        poses.append(CameraPose(
            position_m=np.array([xy[0], xy[1], floor[k] + height_m + bob[k]]),
            yaw_deg=float(np.degrees(heading) + 1.5 * np.sin(0.5 * phase[k] + 0.3)),
            pitch_down_deg=float(pitch_deg + 2.0 * np.sin(phase[k] + 1.0)),
            roll_deg=float(1.5 * np.sin(0.5 * phase[k]))))
    return poses


def render_sequence(seed: int, n: int, preset: str = "walk-up", sensor: str = "d435",
                    camera: str | None = None, fps: float = 30.0):
    """Yield ``n`` SimFrames of a walk over one staircase (the preset names the direction)."""
    p = PRESETS[preset]
    if p.sequence is None:
        raise ValueError(f"preset {preset!r} is not a sequence preset")
    rng = np.random.default_rng([seed, 0])
    scene = sample_scene(rng, _choice(rng, p.families), p)
    intrinsics = unit_intrinsics(rng, camera or _choice(rng, p.cameras))
    height = rng.uniform(0.9, 1.5)
    poses = walk_path(scene, np.arange(n) / fps, rng, height, rng.uniform(1.0, 1.4),
                      rng.uniform(20.0, 35.0))
    sensor_model = make_sensor(sensor, serial=int(rng.integers(1 << 30)))
    renderer = Renderer(scene)
    for k, pose in enumerate(poses):
        frame_rng = np.random.default_rng([seed, k + 1])
        yield _render_frame(scene, renderer, pose, intrinsics, sensor_model, frame_rng,
                            WALK_IMU_TILT_SIGMA_DEG, f"{preset}_{k:05d}", k, k / fps)


def check_preset(preset: str, camera: str | None = None, sensor: str = "d435") -> None:
    """ValueError unless ``preset``, ``camera`` (None: the preset's mix) and ``sensor`` are
    known and go together (a LiDAR scans single frames and has no camera)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose from {', '.join(PRESETS)}")
    if camera is not None and camera not in CAMERA_PRESETS:
        raise ValueError(f"unknown camera {camera!r}; choose from {', '.join(CAMERA_PRESETS)}")
    if sensor not in SENSORS and sensor not in LIDARS:
        raise ValueError(f"unknown sensor {sensor!r}; choose from "
                         f"{', '.join([*SENSORS, *LIDARS])}")
    if sensor in LIDARS and (camera is not None or PRESETS[preset].sequence):
        raise ValueError(f"the LiDAR {sensor} scans single frames, with no camera: "
                         f"no walk preset, no --camera")


def iter_frames(seed: int, n: int, preset: str = "mixed", camera: str | None = None,
                sensor: str = "d435"):
    """Yield the ``n`` SimFrames of a preset: independent frames, or one sequence."""
    check_preset(preset, camera, sensor)
    if PRESETS[preset].sequence:
        yield from render_sequence(seed, n, preset, sensor=sensor, camera=camera)
    else:
        for i in range(n):
            yield render_frame(seed, i, preset, camera=camera, sensor=sensor)
