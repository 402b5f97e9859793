"""Procedural scenes: staircases of every common build, and scenes that only look like stairs.

World frame: z up, metres, the ground floor at z = 0. A scene builder places its geometry
relative to a camera standing at the world origin looking along +x (yaw 0); the renderer
may then move the camera (sequences). Staircases record their step edges as a
:class:`Flight` so that the truth can be computed for any camera pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import pairwise

import numpy as np

from stairsense.sim import materials as mat
from stairsense.sim.materials import MaterialSet
from stairsense.sim.mesh import (
    SceneMesh,
    aabb,
    box,
    cylinder,
    prism,
    rotation_y,
    rotation_z,
    sphere,
    triangle_normals,
)

GROUND_HALF_EXTENT_M = 40.0


@dataclass
class Flight:
    """Step edges of one staircase in ascent order (edge i at the top of riser i), world frame.

    - ``nosing_m``: (N, 2, 3) end points of each nosing line (the tread's front corner);
    - ``foot_m``: (N, 2, 3) end points of each riser's foot line;
    - ``levels_m``: (N + 1,) surface heights, ``levels_m[0]`` the floor below riser 1;
    - ``ascent_dir``: (N, 2) unit horizontal direction of ascent at each edge;
    - ``runs_m``: (N,) tread depth after edge i in ascent order (NaN: a landing turn or the
      top landing, which are not treads).
    """

    nosing_m: np.ndarray
    foot_m: np.ndarray
    levels_m: np.ndarray
    ascent_dir: np.ndarray
    runs_m: np.ndarray
    width_m: float
    riser_design_m: float
    tread_design_m: float
    build: dict = field(default_factory=dict)

    @property
    def num_risers(self) -> int:
        return len(self.levels_m) - 1


@dataclass
class Scene:
    """Geometry, materials and meta data of one scene; the camera starts at the origin."""

    family: str
    mesh: SceneMesh
    materials: MaterialSet
    flight: Flight | None = None
    direction: str | None = None          # travel direction over the flight: up / down
    camera_floor_z_m: float = 0.0         # height of the surface the camera stands on
    objects: dict = field(default_factory=dict)   # instance id -> class name
    params: dict = field(default_factory=dict)


class _Frame2D:
    """Rigid placement of a local (x ascent, y left) frame in the world's xy plane."""

    def __init__(self, origin_xy, angle_rad: float):
        self.origin = np.asarray(origin_xy, dtype=np.float64)
        self.rotation = rotation_z(angle_rad)

    def points(self, local_xyz) -> np.ndarray:
        p = np.asarray(local_xyz, dtype=np.float64) @ self.rotation.T
        p[..., :2] += self.origin
        return p

    def direction(self, local_xy) -> np.ndarray:
        return self.rotation[:2, :2] @ np.asarray(local_xy, dtype=np.float64)


def _tag_faces(vertices, triangles, top: str, front: str, other: str, front_dir_xy) -> np.ndarray:
    """Per-triangle kinds: up-facing -> ``top``, facing ``front_dir_xy`` -> ``front``."""
    n = triangle_normals(vertices, triangles)
    front_dir = np.array([front_dir_xy[0], front_dir_xy[1], 0.0])
    return np.where(n[:, 2] > 0.9, top, np.where(n @ front_dir > 0.9, front, other))


@dataclass
class StepStyle:
    """How a staircase is built and dressed."""

    nosing_m: float = 0.0
    closed_risers: bool = True
    tread_thickness_m: float = 0.04
    tread_material: int = 0
    riser_material: int = 0
    side_material: int = 0
    nosing_strip_material: int | None = None


def _add_step(mesh: SceneMesh, frame: _Frame2D, index: int, x0: float, x1: float,
              half_width: float, z_base: float, z_top: float, style: StepStyle) -> None:
    """One step of a straight run in its local frame: riser face at x0, tread up to x1."""
    back = np.array([-1.0, 0.0])
    front_dir = frame.direction(back)
    if style.closed_risers:
        v, t = aabb((x0, -half_width, z_base), (x1, half_width, z_top))
    else:
        v, t = aabb((x0 - style.nosing_m, -half_width, z_top - style.tread_thickness_m),
                    (x1, half_width, z_top))
    v = frame.points(v)
    kinds = _tag_faces(v, t, "tread", "riser", "other", front_dir)
    materials = np.where(kinds == "tread", style.tread_material,
                         np.where(kinds == "riser", style.riser_material, style.side_material))
    mesh.add(v, t, kinds, materials, step=index)
    if style.closed_risers and style.nosing_m > 0:
        v, t = aabb((x0 - style.nosing_m, -half_width, z_top - 0.035), (x0, half_width, z_top))
        v = frame.points(v)
        kinds = np.where(_tag_faces(v, t, "tread", "riser", "riser", front_dir) == "tread",
                         "tread", "riser")
        mesh.add(v, t, kinds, np.where(kinds == "tread", style.tread_material,
                                       style.riser_material), step=index)
    if style.nosing_strip_material is not None:
        xs = x0 - style.nosing_m
        v, t = aabb((xs, -half_width, z_top), (xs + 0.045, half_width, z_top + 0.0015))
        mesh.add(frame.points(v), t, "tread", style.nosing_strip_material, step=index)


def straight_run(mesh: SceneMesh, frame: _Frame2D, first_index: int, levels: np.ndarray,
                 tread_m: float, width_m: float, last_depth_m: float, z_ground: float,
                 style: StepStyle) -> tuple[np.ndarray, np.ndarray]:
    """Risers ``first_index ..`` of a straight run; ``levels`` (n + 1,) from its base level.

    Riser k (k = 1..n of the run) stands at local x = (k - 1) * tread; the last step's
    tread (a landing or the top floor) is ``last_depth_m`` deep. Returns the nosing and
    foot lines (n, 2, 3) in the world.
    """
    n = len(levels) - 1
    hw = 0.5 * width_m
    nosing, foot = [], []
    for k in range(1, n + 1):
        x0 = (k - 1) * tread_m
        x1 = x0 + (tread_m if k < n else last_depth_m)
        step_style = style if k < n else replace(style, closed_risers=True)
        _add_step(mesh, frame, first_index + k - 1, x0, x1, hw, z_ground, levels[k], step_style)
        xn = x0 - style.nosing_m
        nosing.append(frame.points([[xn, -hw, levels[k]], [xn, hw, levels[k]]]))
        foot.append(frame.points([[x0, -hw, levels[k - 1]], [x0, hw, levels[k - 1]]]))
    if not style.closed_risers and n > 1:
        _stringers(mesh, frame, levels, tread_m, hw, style.side_material)
    return np.array(nosing), np.array(foot)


def _stringers(mesh, frame, levels, tread_m, half_width, material):
    """Two inclined beams carrying the treads of an open-riser run."""
    run = (len(levels) - 2) * tread_m
    rise = levels[-2] - levels[0]
    slope = np.arctan2(rise, run)
    length = np.hypot(run, rise) + 0.3
    for side in (-1.0, 1.0):
        centre = [0.5 * run, side * (half_width + 0.03), levels[0] + 0.5 * rise - 0.1]
        v, t = box((length, 0.05, 0.22), centre, rotation_y(-slope))
        mesh.add(frame.points(v), t, "other", material)


def _walls_or_rails(mesh, frame, sides: str, x0, x1, half_width, top_z, material, metal,
                    which=(-1.0, 1.0)):
    """Side walls (floor to ``top_z`` + 2.6 m) or railings along local x in [x0, x1], on the
    ``which`` sides (-1 right, +1 left)."""
    if sides == "walls":
        for side in which:
            y = side * (half_width + 0.06)
            v, t = aabb((x0, y - 0.05, -0.05), (x1, y + 0.05, top_z + 2.6))
            mesh.add(frame.points(v), t, "wall", material)
    elif sides == "railings":
        for side in which:
            y = side * (half_width - 0.04)
            for x in np.arange(x0 + 0.1, x1, 0.9):
                v, t = cylinder(0.02, -0.05, 0.95, segments=8)
                v[:, :2] += (x, y)
                mesh.add(frame.points(v), t, "other", metal)


def _ground(mesh: SceneMesh, material: int, z: float = 0.0) -> None:
    e = GROUND_HALF_EXTENT_M
    v, t = aabb((-e, -e, z - 0.1), (e, e, z))
    mesh.add(v, t, "floor", material)


def _riser_heights(rng, n: int, riser: float, variation_m: float) -> np.ndarray:
    rises = np.full(n, riser)
    if variation_m > 0:
        rises = rises + rng.uniform(-variation_m, variation_m, n)
    return np.clip(rises, 0.05, 0.26)


@dataclass
class StairParams:
    """Parameters of a staircase; dimensions in metres."""

    kind: str = "straight"            # straight | landing | l_shaped | spiral | flared
    direction: str = "up"
    num_steps: int = 8
    riser_m: float = 0.17
    tread_m: float = 0.28
    width_m: float = 1.2
    nosing_m: float = 0.02
    closed_risers: bool = True
    sides: str = "walls"              # walls | railings | none
    riser_variation_m: float = 0.0
    distance_m: float = 2.0
    heading_deg: float = 0.0
    lateral_m: float = 0.0
    landing_after: int = 4
    landing_depth_m: float = 1.2
    turn_left: bool = True
    inner_radius_m: float = 0.3
    flare_m: float = 0.25
    top_depth_m: float | None = None  # depth of the top floor of an ascending flight


def sample_stair_params(rng: np.random.Generator, kind: str, direction: str) -> StairParams:
    """Random stairs inside the ranges the issues name (riser 0.10-0.22 m, tread 0.20-0.40 m,
    width 0.6-2.5 m, 1-16 steps, nosing 0-4 cm, distance 0.3-6 m)."""
    n_max = {"straight": 16, "landing": 16, "l_shaped": 14, "spiral": 14, "flared": 12}[kind]
    n_min = {"straight": 1, "landing": 4, "l_shaped": 4, "spiral": 4, "flared": 2}[kind]
    riser = rng.uniform(0.10, 0.22)
    # Tread from the comfort rule 2R + T in about 0.55-0.70 m, within the building range.
    tread = float(np.clip(rng.uniform(0.55, 0.70) - 2 * riser, 0.20, 0.40))
    if rng.random() < 0.15:
        tread = rng.uniform(0.20, 0.40)
    n = int(rng.integers(n_min, n_max + 1)) if rng.random() < 0.8 else int(rng.integers(
        max(n_min, 2), 7))
    distance = rng.uniform(0.3, 6.0) if rng.random() < 0.85 else rng.uniform(0.3, 1.2)
    heading = rng.uniform(-35.0, 35.0) if rng.random() < 0.6 else rng.uniform(-8, 8)
    bearing = rng.normal(0.0, 8.0)
    return StairParams(
        kind=kind, direction=direction, num_steps=n, riser_m=riser, tread_m=tread,
        width_m=rng.uniform(0.6, 2.5) if kind != "spiral" else rng.uniform(0.7, 1.4),
        nosing_m=rng.choice([0.0, rng.uniform(0.005, 0.04)]),
        closed_risers=bool(rng.random() < 0.8),
        sides=str(rng.choice(["walls", "railings", "none"], p=[0.45, 0.3, 0.25])),
        riser_variation_m=rng.uniform(0.005, 0.02) if rng.random() < 0.1 else 0.0,
        distance_m=distance, heading_deg=heading,
        lateral_m=distance * np.tan(np.radians(np.clip(bearing - heading, -50, 50))),
        landing_after=int(rng.integers(2, max(3, n - 1))),
        landing_depth_m=rng.uniform(0.9, 1.6),
        turn_left=bool(rng.random() < 0.5),
        inner_radius_m=rng.uniform(0.1, 0.6),
        flare_m=rng.uniform(0.1, 0.4),
    )


def _structural_style(rng, materials: MaterialSet, p: StairParams) -> StepStyle:
    tread = materials.random(mat.STRUCTURAL)
    riser = tread if rng.random() < 0.5 else materials.random(mat.STRUCTURAL)
    strip = None
    if rng.random() < 0.35:
        strip = materials.add(str(rng.choice(["nosing_yellow", "nosing_white", "nosing_black"])))
    return StepStyle(nosing_m=p.nosing_m if p.closed_risers else max(p.nosing_m, 0.02),
                     closed_risers=p.closed_risers, tread_material=tread, riser_material=riser,
                     side_material=materials.random({"paint": mat.paint,
                                                     "concrete": mat.concrete}),
                     nosing_strip_material=strip)


def build_stairs(rng: np.random.Generator, p: StairParams) -> Scene:
    """A staircase placed so that the camera at the origin (on the floor below it) sees edge 1
    of its travel (the first riser's foot going up, the top nosing going down)
    ``distance_m`` ahead along ``heading_deg``, shifted sideways by ``lateral_m``."""
    mesh, materials = SceneMesh(), MaterialSet(rng)
    style = _structural_style(rng, materials, p)
    wall_material = materials.random(mat.WALLS)
    metal = materials.add("metal")
    _ground(mesh, materials.random(mat.STRUCTURAL))
    rises = _riser_heights(rng, p.num_steps, p.riser_m, p.riser_variation_m)
    levels = np.concatenate([[0.0], np.cumsum(rises)])
    down = p.direction == "down"
    if p.kind == "spiral":
        flight = _spiral(mesh, p, levels, style)
    else:
        top_depth = p.tread_m if down else (p.top_depth_m or rng.uniform(1.0, 4.0))
        flight = _straight_family(mesh, p, levels, style, top_depth, wall_material, metal)
    if down:
        _top_floor(mesh, flight, p, style.tread_material)

    # Rotate and shift the flight so that travel over the anchor edge points along the
    # heading and the anchor edge's midpoint lies distance_m ahead (plus lateral_m aside).
    heading = np.radians(p.heading_deg)
    travel = np.array([np.cos(heading), np.sin(heading)])
    side = np.array([-travel[1], travel[0]])
    anchor_line = flight.nosing_m[-1] if down else flight.foot_m[0]
    anchor_dir = -flight.ascent_dir[-1] if down else flight.ascent_dir[0]
    rot = rotation_z(heading - np.arctan2(anchor_dir[1], anchor_dir[0]))
    shift = (p.distance_m * travel + p.lateral_m * side
             - rot[:2, :2] @ anchor_line.mean(axis=0)[:2])
    _transform_mesh(mesh, rot, shift, skip_first=True)
    flight = _transform_flight(flight, rot, shift)
    flight.build = {"kind": p.kind, "closed_risers": p.closed_risers, "nosing_m": style.nosing_m,
                    "sides": p.sides, "riser_variation_m": p.riser_variation_m}
    family = "single_step" if p.kind == "straight" and p.num_steps == 1 else p.kind
    params = {**p.__dict__, "num_steps": int(p.num_steps)}
    return Scene(family=family, mesh=mesh, materials=materials, flight=flight,
                 direction=p.direction, camera_floor_z_m=float(levels[-1]) if down else 0.0,
                 params=params)


def _top_floor(mesh: SceneMesh, flight: Flight, p: StairParams, material: int) -> None:
    """The upper floor a descending camera stands on: a slab behind the top edge, and for
    straight flights the floor around the stair opening."""
    top = flight.levels_m[-1]
    nose = flight.nosing_m[-1]
    ascent = np.append(flight.ascent_dir[-1], 0.0)
    centre = nose.mean(axis=0)
    frame = _Frame2D(centre[:2], np.arctan2(ascent[1], ascent[0]))
    half = 0.5 * p.width_m + p.distance_m + 3.0
    back = p.distance_m + 3.0
    v, t = aabb((p.nosing_m, -half, top - 0.2), (back, half, top))
    mesh.add(frame.points(v), t, _tag_faces(frame.points(v), t, "floor", "other", "other",
                                            (0.0, 0.0)), material)
    if p.kind in ("straight", "flared", "landing"):
        length = float(np.dot(nose.mean(axis=0)[:2] - flight.foot_m[0].mean(axis=0)[:2],
                              flight.ascent_dir[-1])) + 1.5
        for sign in (-1.0, 1.0):
            inner = 0.5 * p.width_m + 0.12
            v, t = aabb((-length, inner if sign > 0 else -half, top - 0.2),
                        (p.nosing_m, half if sign > 0 else -inner, top))
            mesh.add(frame.points(v), t, _tag_faces(frame.points(v), t, "floor", "other",
                                                    "other", (0.0, 0.0)), material)


def _straight_family(mesh, p: StairParams, levels, style, top_depth, wall_material, metal):
    """Straight flights, with a landing, L-shaped, or with a flared first step, built with
    the first riser's foot at the origin and ascent along +x."""
    n, tread, hw = p.num_steps, p.tread_m, 0.5 * p.width_m
    first = _Frame2D((0.0, 0.0), 0.0)
    runs = np.full(n, tread, dtype=float)
    bottom = -0.5 if p.direction == "up" else -1.5
    if p.kind in ("landing", "l_shaped") and 1 <= p.landing_after < n:
        k = p.landing_after
        landing = p.width_m if p.kind == "l_shaped" else p.landing_depth_m
        x_land = (k - 1) * tread
        nose1, foot1 = straight_run(mesh, first, 1, levels[: k + 1], tread, p.width_m,
                                    landing, 0.0, style)
        if p.kind == "landing":
            second = _Frame2D((x_land + landing, 0.0), 0.0)
            runs[k - 1] = landing
            _walls_or_rails(mesh, first, p.sides, bottom, x_land + landing, hw, levels[k],
                            wall_material, metal)
        else:
            turn = 1.0 if p.turn_left else -1.0
            second = _Frame2D((x_land + 0.5 * landing, turn * hw), turn * np.pi / 2)
            runs[k - 1] = np.nan
            _walls_or_rails(mesh, first, p.sides, bottom, x_land + landing, hw, levels[k],
                            wall_material, metal, which=(-turn,))
            _walls_or_rails(mesh, first, p.sides, bottom, x_land, hw, levels[k],
                            wall_material, metal, which=(turn,))
        nose2, foot2 = straight_run(mesh, second, k + 1, levels[k:], tread, p.width_m,
                                    top_depth, 0.0, style)
        _walls_or_rails(mesh, second, p.sides, 0.0, (n - k - 1) * tread + top_depth, hw,
                        levels[-1], wall_material, metal)
        nosing, foot = np.concatenate([nose1, nose2]), np.concatenate([foot1, foot2])
        dirs = np.array([first.direction((1, 0))] * k + [second.direction((1, 0))] * (n - k))
    else:
        nosing, foot = straight_run(mesh, first, 1, levels, tread, p.width_m, top_depth,
                                    0.0, style)
        dirs = np.tile(first.direction((1, 0)), (n, 1))
        _walls_or_rails(mesh, first, p.sides, bottom, (n - 1) * tread + top_depth, hw,
                        levels[-1], wall_material, metal)
        if p.kind == "flared":
            _flare(mesh, p, levels[1], style)
    runs[-1] = np.nan
    return Flight(nosing_m=nosing, foot_m=foot, levels_m=levels, ascent_dir=dirs, runs_m=runs,
                  width_m=p.width_m, riser_design_m=float(np.mean(np.diff(levels))),
                  tread_design_m=tread)


def _flare(mesh: SceneMesh, p: StairParams, z_top: float, style: StepStyle) -> None:
    """A first step wider than the flight with rounded front ends (a bullnose step)."""
    hw, r = 0.5 * p.width_m, min(p.flare_m, p.tread_m)
    left = [(r + r * np.cos(a), hw + r * np.sin(a)) for a in np.linspace(0.5 * np.pi, np.pi, 7)]
    right = [(r + r * np.cos(a), -hw + r * np.sin(a))
             for a in np.linspace(np.pi, 1.5 * np.pi, 7)]
    poly = np.array([(p.tread_m, -hw - r), (p.tread_m, hw + r)] + left + right)
    v, t = prism(poly, 0.0, z_top)
    kinds = _tag_faces(v, t, "tread", "riser", "riser", (-1.0, 0.0))
    mesh.add(v, t, kinds, np.where(kinds == "tread", style.tread_material, style.riser_material),
             step=1)


def _spiral(mesh, p: StairParams, levels, style: StepStyle) -> Flight:
    """Helical stairs about a central column; treads are wedges, ``tread_m`` deep on the
    walking line (the middle of the width). Built with riser 1 on the +y axis side."""
    r_in, n = p.inner_radius_m, p.num_steps
    r_out = r_in + p.width_m
    r_walk = 0.5 * (r_in + r_out)
    alpha = p.tread_m / r_walk
    nosing, dirs = [], []
    for i in range(1, n + 1):
        a0 = (i - 1) * alpha - np.pi / 2
        a1 = a0 + (alpha if i < n else max(alpha, np.pi / 2))
        edges = np.linspace(a0, a1, int(np.ceil((a1 - a0) / np.radians(12))) + 1)
        riser_normal = np.array([np.sin(a0), -np.cos(a0)])
        for b0, b1 in pairwise(edges):
            quad = np.array([[r_in * np.cos(b0), r_in * np.sin(b0)],
                             [r_out * np.cos(b0), r_out * np.sin(b0)],
                             [r_out * np.cos(b1), r_out * np.sin(b1)],
                             [r_in * np.cos(b1), r_in * np.sin(b1)]])
            v, t = prism(quad, 0.0, levels[i])
            kinds = _tag_faces(v, t, "tread", "riser", "other", riser_normal)
            mesh.add(v, t, kinds, np.where(kinds == "tread", style.tread_material,
                     np.where(kinds == "riser", style.riser_material, style.side_material)),
                     step=i)
        line = np.array([[r_in * np.cos(a0), r_in * np.sin(a0), levels[i]],
                         [r_out * np.cos(a0), r_out * np.sin(a0), levels[i]]])
        nosing.append(line)
        dirs.append(-riser_normal)
    foot = np.array(nosing)
    foot[:, :, 2] = levels[:-1, None]
    v, t = cylinder(r_in, 0.0, levels[-1] + 2.5, segments=16)
    mesh.add(v, t, "other", style.side_material)
    runs = np.full(n, p.tread_m)
    runs[-1] = np.nan
    return Flight(nosing_m=np.array(nosing), foot_m=foot, levels_m=levels,
                  ascent_dir=np.array(dirs), runs_m=runs, width_m=p.width_m,
                  riser_design_m=float(np.mean(np.diff(levels))), tread_design_m=p.tread_m)


def _transform_mesh(mesh: SceneMesh, rotation: np.ndarray, shift_xy, skip_first: bool) -> None:
    """Rotate about z and shift every part (but the ground, the first part) in place."""
    for i, v in enumerate(mesh.vertices):
        if skip_first and i == 0:
            continue
        v = v @ rotation.T
        v[:, :2] += shift_xy
        mesh.vertices[i] = v


def _transform_flight(f: Flight, rotation: np.ndarray, shift_xy) -> Flight:
    def pts(a):
        out = a @ rotation.T
        out[..., :2] += shift_xy
        return out
    return Flight(nosing_m=pts(f.nosing_m), foot_m=pts(f.foot_m), levels_m=f.levels_m,
                  ascent_dir=f.ascent_dir @ rotation[:2, :2].T, runs_m=f.runs_m,
                  width_m=f.width_m, riser_design_m=f.riser_design_m,
                  tread_design_m=f.tread_design_m, build=f.build)


# ----------------------------------------------------------------------------- objects

def add_person(mesh: SceneMesh, materials: MaterialSet, rng, xy, z_floor: float,
               facing_rad: float) -> int:
    """A standing or walking person of boxes (legs, torso, arms) and a head sphere."""
    inst = mesh.new_instance()
    height = rng.uniform(1.5, 1.9)
    rot = rotation_z(facing_rad)
    clothes = materials.add(str(rng.choice(["cloth_dark", "cloth_blue", "cloth_red"])))
    skin = materials.add("skin")
    leg_len, torso_len = 0.47 * height, 0.3 * height
    stride = rng.uniform(-0.35, 0.35)
    parts = []
    for side, swing in ((-1, stride), (1, -stride)):
        centre = np.array([0.5 * leg_len * np.sin(swing), side * 0.1, 0.5 * leg_len])
        parts.append((box((0.14, 0.14, leg_len), centre, rotation_y(swing)), clothes))
    parts.append((box((0.25, 0.42, torso_len), (0, 0, leg_len + 0.5 * torso_len)), clothes))
    for side in (-1, 1):
        parts.append((box((0.1, 0.1, 0.6 * torso_len * 1.9),
                          (0, side * 0.27, leg_len + 0.45 * torso_len), rotation_y(-stride)),
                      clothes))
    head_r = 0.11 * height / 1.75
    parts.append((sphere((head_r * 0.85, head_r * 0.8, head_r),
                         (0, 0, leg_len + torso_len + head_r + 0.04)), skin))
    for (v, t), material in parts:
        v = v @ rot.T + np.array([xy[0], xy[1], z_floor])
        mesh.add(v, t, "obstacle", material, instance=inst)
    return inst


def add_pot_plant(mesh: SceneMesh, materials: MaterialSet, rng, xy, z_floor: float) -> int:
    """A flower pot (tapered cylinder) with a foliage ball."""
    inst = mesh.new_instance()
    r = rng.uniform(0.1, 0.25)
    h = rng.uniform(0.2, 0.5)
    v, t = cylinder(r * 0.75, z_floor, z_floor + h, center_xy=xy, top_radius=r)
    mesh.add(v, t, "obstacle", materials.add("terracotta"), instance=inst)
    v, t = sphere(r * rng.uniform(1.0, 1.8), (xy[0], xy[1], z_floor + h + r))
    mesh.add(v, t, "obstacle", materials.add("foliage"), instance=inst)
    return inst


def add_debris(mesh: SceneMesh, materials: MaterialSet, rng, xy, z_surface: float,
               kind: str) -> int:
    """A flat decal 1 mm above a surface: a ``stain`` or a liquid ``spill`` (no depth)."""
    inst = mesh.new_instance()
    k = int(rng.integers(6, 11))
    a = np.sort(rng.uniform(0, 2 * np.pi, k))
    radius = rng.uniform(0.05, 0.2) * rng.uniform(0.7, 1.3, k)
    poly = np.column_stack([np.cos(a), np.sin(a)]) * radius[:, None]
    from scipy.spatial import ConvexHull
    poly = poly[ConvexHull(poly).vertices]
    v, t = prism(poly + np.asarray(xy), z_surface, z_surface + 0.001)
    mesh.add(v, t, "debris", materials.add(kind), instance=inst)
    return inst


# ----------------------------------------------------------------------------- negatives

def build_negative(rng: np.random.Generator, family: str) -> Scene:
    """A scene without stairs of one of the hard-negative families."""
    mesh, materials = SceneMesh(), MaterialSet(rng)
    floor_material = materials.random(mat.STRUCTURAL)
    wall_material = materials.random(mat.WALLS)
    _ground(mesh, floor_material)
    camera_floor = 0.0
    d = rng.uniform(0.8, 5.0)
    heading = np.radians(rng.uniform(-30, 30))
    frame = _Frame2D((d * np.cos(heading), d * np.sin(heading)), heading)
    params: dict = {"distance_m": d}
    if family == "floor":
        if rng.random() < 0.5:
            _far_wall(mesh, frame, rng.uniform(2, 8), wall_material)
    elif family == "corridor":
        width = rng.uniform(1.2, 3.0)
        corridor = _Frame2D((0.0, rng.uniform(-0.3, 0.3)), np.radians(rng.uniform(-10, 10)))
        for side in (-1, 1):
            v, t = aabb((-5, side * width / 2 - 0.05, 0), (30, side * width / 2 + 0.05, 2.6))
            mesh.add(corridor.points(v), t, "wall", wall_material)
        v, t = aabb((-5, -width / 2, 2.6), (30, width / 2, 2.7))
        mesh.add(corridor.points(v), t, "other", wall_material)
        _far_wall(mesh, corridor, rng.uniform(4, 20), materials.random(mat.WALLS))
        params["width_m"] = width
    elif family == "ramp":
        slope = np.radians(rng.uniform(3, 12))
        length, width = rng.uniform(2, 6), rng.uniform(1.0, 3.0)
        rise = length * np.tan(slope)
        if rng.random() < 0.5:
            poly_xz = [(0, 0), (length, rise), (length + 3, rise), (length + 3, 0)]
            params["direction"] = "up"
        else:
            poly_xz = [(-30, 0), (0, 0), (length, -rise), (-30, -rise)]
            params["direction"] = "down"
            camera_floor = rise
        v, t = _prism_xz(poly_xz, -width / 2, width / 2)
        if params["direction"] == "down":
            v[:, 2] += rise
        mesh.add(frame.points(v), t, np.where(triangle_normals(v, t)[:, 2] > 0.5, "floor",
                                              "other"), floor_material)
        params.update(slope_deg=float(np.degrees(slope)), rise_m=float(rise))
    elif family == "kerb":
        h = rng.uniform(0.05, 0.12)
        v, t = aabb((0, -8, 0), (10, 8, h)) if rng.random() < 0.5 else aabb((-30, -8, 0),
                                                                           (0, 8, h))
        down = v[:, 0].min() < -1
        mesh.add(frame.points(v), t, _tag_faces(frame.points(v), t, "floor", "other", "other",
                                                frame.direction((-1, 0))),
                 materials.random(mat.STRUCTURAL))
        camera_floor = h if down else 0.0
        params.update(height_m=float(h), direction="down" if down else "up")
    elif family == "furniture":
        for _ in range(int(rng.integers(1, 5))):
            size = rng.uniform([0.3, 0.3, 0.3], [1.2, 1.0, 1.2])
            c = (rng.uniform(1.0, 5.0), rng.uniform(-2.0, 2.0), 0.5 * size[2])
            v, t = box(size, c, rotation_z(rng.uniform(0, np.pi)))
            mesh.add(v, t, "other", materials.random(mat.STRUCTURAL))
    elif family == "table":
        _table(mesh, frame, rng, materials.random(mat.STRUCTURAL))
    elif family == "bench":
        length, depth, h = rng.uniform(1.0, 2.5), rng.uniform(0.3, 0.45), rng.uniform(0.4, 0.5)
        m = materials.random(mat.STRUCTURAL)
        v, t = aabb((0, -length / 2, h - 0.05), (depth, length / 2, h))
        mesh.add(frame.points(v), t, "other", m)
        for y in (-length / 2 + 0.1, length / 2 - 0.1):
            v, t = aabb((0.05, y - 0.03, 0), (depth - 0.05, y + 0.03, h - 0.05))
            mesh.add(frame.points(v), t, "other", m)
        if rng.random() < 0.5:
            v, t = aabb((depth - 0.05, -length / 2, h), (depth, length / 2, h + 0.45))
            mesh.add(frame.points(v), t, "other", m)
    elif family == "bookshelf":
        _bookshelf(mesh, frame, rng, materials)
    elif family == "striped_wall":
        wall = materials.add(str(rng.choice(["stripes", "tile"])), mat.WALLS)
        _far_wall(mesh, frame, 0.0, wall, width=rng.uniform(3, 8))
    else:
        raise ValueError(f"unknown scene family {family!r}")
    params["heading_deg"] = float(np.degrees(heading))
    return Scene(family=family, mesh=mesh, materials=materials, camera_floor_z_m=camera_floor,
                 params=params)


def _prism_xz(poly_xz, y0: float, y1: float):
    """Prism over a convex polygon in the xz plane, extruded along y, outward triangles."""
    poly = np.asarray(poly_xz, dtype=np.float64)
    x, z = poly[:, 0], poly[:, 1]
    if np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1)) < 0:  # make it counter-clockwise
        poly = poly[::-1]
    v, t = prism(poly, y0, y1)
    # Swapping the y and z axes mirrors the prism: reverse the winding to keep it outward.
    return v[:, [0, 2, 1]], t[:, ::-1]


def _far_wall(mesh, frame: _Frame2D, x: float, material: int, width: float = 30.0):
    v, t = aabb((x, -width / 2, 0.0), (x + 0.1, width / 2, 3.0))
    mesh.add(frame.points(v), t, "wall", material)


def _table(mesh, frame, rng, material):
    length, depth, h = rng.uniform(0.6, 1.6), rng.uniform(0.6, 1.0), rng.uniform(0.7, 0.78)
    v, t = aabb((0, -length / 2, h - 0.03), (depth, length / 2, h))
    mesh.add(frame.points(v), t, "other", material)
    for x in (0.05, depth - 0.05):
        for y in (-length / 2 + 0.05, length / 2 - 0.05):
            v, t = aabb((x - 0.025, y - 0.025, 0), (x + 0.025, y + 0.025, h - 0.03))
            mesh.add(frame.points(v), t, "other", material)


def _bookshelf(mesh, frame, rng, materials):
    """A shelf unit facing the camera: parallel shelves at a regular spacing, with books."""
    width, depth, height = rng.uniform(0.8, 2.0), rng.uniform(0.25, 0.4), rng.uniform(1.2, 2.1)
    spacing = rng.uniform(0.25, 0.4)
    m = materials.random(mat.STRUCTURAL)
    v, t = aabb((depth, -width / 2, 0), (depth + 0.02, width / 2, height))
    mesh.add(frame.points(v), t, "other", m)
    for y in (-width / 2, width / 2 - 0.02):
        v, t = aabb((0, y, 0), (depth, y + 0.02, height))
        mesh.add(frame.points(v), t, "other", m)
    books = [materials.random(mat.OBJECTS) for _ in range(3)]
    for z in np.arange(0.05, height, spacing):
        v, t = aabb((0, -width / 2, z), (depth, width / 2, z + 0.02))
        mesh.add(frame.points(v), t, "other", m)
        y = -width / 2 + 0.03
        while y < width / 2 - 0.08 and rng.random() < 0.92:
            bw, bh = rng.uniform(0.02, 0.06), rng.uniform(0.6, 0.95) * (spacing - 0.03)
            v, t = aabb((rng.uniform(0.0, 0.08), y, z + 0.02), (depth - 0.02, y + bw, z + 0.02 + bh))
            mesh.add(frame.points(v), t, "other", books[int(rng.integers(3))])
            y += bw + rng.uniform(0.0, 0.01)
