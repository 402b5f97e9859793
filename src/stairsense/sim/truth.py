"""Ground truth of a rendered frame: labels, the true stair report, boxes and edges.

Label image values (uint8): 0 nothing hit, 1 floor (any walkable surface that is not a step
ahead: the floor the camera stands on, landings behind, ramps, kerb tops), 2 wall,
3 obstacle (people, pots), 4 debris (stains, spills), 5 other (furniture, stair sides,
railings, risers behind the camera), ``100 + k`` tread k and ``180 + k`` riser k, where k
counts step edges in the direction of travel from the camera (k = 1 is the first step edge
ahead; tread k is the surface after edge k; for down stairs the floor the camera stands on
is label 1 and the lower floor is tread N only where it is part of the flight).

Truth report (SPEC fields, in the camera's floor frame), with these definitions:
- the floor is the surface straight below the optical centre; ``camera_height_m`` above it;
- edges ahead: the flight's step edges not yet climbed (up) or descended (down);
- an edge is *visible* when at least 10 cm of its nosing line is seen unoccluded (the ideal
  depth at the projected point matches within 2 cm + 1 % of z);
- ``num_steps``: visible edges ahead; ``steps``: those edges, in travel order;
- edge distances: up, to the foot line of the riser; down, to the nosing line where the
  floor drops away; both the perpendicular distance in the floor plane;
- the label is the flight's direction when at least two edges are visible, or one edge
  that rises or drops at least ``SINGLE_STEP_HAZARD_M`` (higher than any kerb), or one
  edge of a flight that goes on beyond it (two or more edges ahead: a floor ending in a
  flight down is no kerb, whatever its riser); else none.
"""

from __future__ import annotations

import cv2
import numpy as np

from stairsense.geometry import project_points
from stairsense.sim.mesh import KIND_ID
from stairsense.sim.render import CameraPose, Renderer, RenderResult
from stairsense.sim.scenes import Scene
from stairsense.types import CameraIntrinsics, FirstStep, StairModel, StairReport, Step

LABEL_NONE, LABEL_FLOOR, LABEL_WALL, LABEL_OBSTACLE, LABEL_DEBRIS, LABEL_OTHER = range(6)
LABEL_TREAD_BASE, LABEL_RISER_BASE = 100, 180
MAX_LABELLED_STEP = 70
SINGLE_STEP_HAZARD_M = 0.12
LABEL_LEGEND = {"0": "nothing", "1": "floor", "2": "wall", "3": "obstacle", "4": "debris",
                "5": "other", "101..170": "tread k (100 + k)", "181..250": "riser k (180 + k)"}

_KIND_LABEL = {"floor": LABEL_FLOOR, "wall": LABEL_WALL, "obstacle": LABEL_OBSTACLE,
               "debris": LABEL_DEBRIS, "other": LABEL_OTHER}
_LEVEL_TOLERANCE_M = 0.03


def edges_ahead(scene: Scene, floor_z_m: float) -> np.ndarray:
    """Ascent indices (1-based) of the flight's edges ahead of a camera whose floor is at
    ``floor_z_m``, in travel order; empty without a flight."""
    if scene.flight is None:
        return np.zeros(0, dtype=int)
    levels = scene.flight.levels_m
    i = np.arange(1, len(levels))
    if scene.direction == "up":
        return i[levels[:-1] >= floor_z_m - _LEVEL_TOLERANCE_M]
    return i[levels[1:] <= floor_z_m + _LEVEL_TOLERANCE_M][::-1]


def label_image(scene: Scene, render: RenderResult, ahead: np.ndarray) -> np.ndarray:
    """(H, W) uint8 label image (module docstring) from the render's kind / step tags."""
    kind, step = render.kind, render.step.astype(np.int32)
    labels = np.zeros(kind.shape, dtype=np.uint8)
    for name, value in _KIND_LABEL.items():
        labels[kind == KIND_ID[name]] = value
    tread, riser = kind == KIND_ID["tread"], kind == KIND_ID["riser"]
    if len(ahead) == 0:
        labels[tread] = LABEL_FLOOR
        labels[riser] = LABEL_OTHER
        return labels
    a0 = int(ahead[0])
    if scene.direction == "up":
        j_tread = step - a0 + 1
        j_riser = step - a0 + 1
    else:
        j_tread = a0 - step
        j_riser = a0 - step + 1
    j_tread = np.minimum(j_tread, MAX_LABELLED_STEP)
    j_riser = np.minimum(j_riser, MAX_LABELLED_STEP)
    labels[tread] = np.where(j_tread[tread] >= 1, LABEL_TREAD_BASE + j_tread[tread], LABEL_FLOOR)
    labels[riser] = np.where(j_riser[riser] >= 1, LABEL_RISER_BASE + j_riser[riser], LABEL_OTHER)
    return labels


def _visible_length_m(segment_world: np.ndarray, pose: CameraPose, intrinsics: CameraIntrinsics,
                      depth_ideal: np.ndarray, spacing_m: float = 0.02) -> tuple[float, int]:
    """Length of a 3-D segment seen unoccluded, and the number of distinct pixels it covers.

    A sample point counts as seen when a pixel within one of its projection has ideal depth
    within 2 cm + 1 % of the point's own z-depth.
    """
    a, b = segment_world
    length = float(np.linalg.norm(b - a))
    n = max(2, int(np.ceil(length / spacing_m)) + 1)
    samples = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    cam = (samples - np.asarray(pose.position_m)) @ pose.world_from_camera()
    uv = project_points(cam, intrinsics)
    h, w = depth_ideal.shape
    ok = np.isfinite(uv).all(axis=1)
    u = np.round(np.where(ok, uv[:, 0], -10)).astype(np.int64)
    v = np.round(np.where(ok, uv[:, 1], -10)).astype(np.int64)
    ok &= (u >= 1) & (u < w - 1) & (v >= 1) & (v < h - 1)
    seen = np.zeros(n, dtype=bool)
    tol = 0.02 + 0.01 * cam[:, 2]
    for du in (-1, 0, 1):
        for dv in (-1, 0, 1):
            z = depth_ideal[np.clip(v + dv, 0, h - 1), np.clip(u + du, 0, w - 1)]
            seen |= ok & (np.abs(z - cam[:, 2]) < tol)
    pixels = len(set(zip(u[seen].tolist(), v[seen].tolist())))
    return length * max(int(seen.sum()) - 1, 0) / (n - 1), pixels


def _line_distance_2d(segment: np.ndarray) -> float:
    """Perpendicular distance from the floor-frame origin to the line through a segment."""
    a, b = segment[0, :2], segment[1, :2]
    d = b - a
    return float(abs(d[0] * a[1] - d[1] * a[0]) / np.linalg.norm(d))


def _heading_deg(direction_xy: np.ndarray) -> float:
    """Signed angle (deg) from the floor x axis to a horizontal direction, counter-clockwise."""
    return float(np.degrees(np.arctan2(direction_xy[1], direction_xy[0])))


def image_boxes(scene: Scene, render: RenderResult, labels: np.ndarray,
                min_pixels: int = 20) -> list[dict]:
    """2-D boxes ``[u0, v0, u1, v1]`` (pixels, inclusive) of the staircase and every object."""
    def box(mask: np.ndarray, cls: str) -> None:
        count = cv2.countNonZero(mask)
        if count >= min_pixels:
            u, v, w, h = cv2.boundingRect(mask)
            boxes.append({"class": cls, "box": [u, v, u + w - 1, v + h - 1], "pixels": count})

    boxes: list[dict] = []
    box((labels >= LABEL_TREAD_BASE).view(np.uint8), "stairs")
    for inst, cls in sorted(scene.objects.items()):
        box((render.instance == inst).view(np.uint8), cls)
    return boxes


def frame_truth(scene: Scene, renderer: Renderer, pose: CameraPose, intrinsics: CameraIntrinsics,
                render: RenderResult) -> tuple[np.ndarray, StairReport, dict]:
    """Labels (H, W) uint8, the true SPEC report and the extra truth of one rendered frame."""
    position = np.asarray(pose.position_m, dtype=float)
    floor_z = renderer.cast_down(position[:2], position[2])
    camera_height = float(position[2] - floor_z)
    ahead = edges_ahead(scene, floor_z)
    labels = label_image(scene, render, ahead)

    yaw = np.radians(pose.yaw_deg)
    to_floor = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]])

    def floor_pts(p):
        q = np.array(p, dtype=float)
        q[..., :2] = (q[..., :2] - position[:2]) @ to_floor.T
        q[..., 2] -= floor_z
        return q

    edges, visible_steps = [], []
    flight = scene.flight
    for j, i in enumerate(ahead, start=1):
        up = scene.direction == "up"
        rise = float(flight.levels_m[i] - flight.levels_m[i - 1]) * (1 if up else -1)
        if up:
            run = flight.runs_m[i - 1]
        else:
            run = flight.runs_m[i - 2] if i >= 2 else np.nan
        nosing = floor_pts(flight.nosing_m[i - 1])
        line = floor_pts(flight.foot_m[i - 1]) if up else nosing
        direction = (flight.ascent_dir[i - 1] if up else -flight.ascent_dir[i - 1]) @ to_floor.T
        length, pixels = _visible_length_m(flight.nosing_m[i - 1], pose, intrinsics,
                                           render.depth_ideal_m)
        visible = length >= 0.1 and pixels >= 8
        edge = {"index": j, "ascent_index": int(i), "rise_m": rise,
                "run_m": None if np.isnan(run) else float(run),
                "edge_distance_m": _line_distance_2d(line), "heading_deg": _heading_deg(direction),
                "nosing_m": nosing.round(5).tolist(), "edge_line_m": line.round(5).tolist(),
                "visible": bool(visible), "visible_length_m": round(length, 3)}
        edges.append(edge)
        if visible:
            visible_steps.append(edge)

    stairs, label = None, "none"
    n_visible = len(visible_steps)
    if n_visible >= 2 or (n_visible == 1 and (abs(visible_steps[0]["rise_m"]) >= SINGLE_STEP_HAZARD_M
                                              or len(ahead) >= 2)):
        label = scene.direction
        basis = visible_steps
        runs = [e["run_m"] for e in basis if e["run_m"] is not None]
        first = edges[0]
        stairs = StairModel(
            direction=label, num_steps=n_visible,
            riser_height_m=float(np.mean([abs(e["rise_m"]) for e in basis])),
            riser_height_std_m=0.0,
            tread_depth_m=float(np.median(runs)) if runs else None,
            tread_depth_std_m=0.0 if runs else None,
            width_m=float(flight.width_m),
            first_step=FirstStep(distance_m=first["edge_distance_m"],
                                 heading_deg=first["heading_deg"], rise_m=first["rise_m"]),
            steps=[Step(index=e["index"], rise_m=e["rise_m"], run_m=e["run_m"],
                        edge_distance_m=e["edge_distance_m"]) for e in visible_steps])
    report = StairReport(label=label, method="truth", stairs=stairs, confidence=1.0,
                         camera_height_m=camera_height)
    extra = {
        "family": scene.family,
        "flight_direction": scene.direction,
        "steps_total": int(flight.num_risers) if flight is not None else 0,
        "steps_ahead": len(ahead),
        "steps_visible": n_visible,
        "riser_design_m": None if flight is None else flight.riser_design_m,
        "tread_design_m": None if flight is None else flight.tread_design_m,
        "build": {} if flight is None else flight.build,
        "edges": edges,
        "boxes": image_boxes(scene, render, labels),
        "camera": {"height_m": camera_height, "pitch_down_deg": pose.pitch_down_deg,
                   "roll_deg": pose.roll_deg, "yaw_deg": pose.yaw_deg,
                   "position_world_m": position.round(5).tolist(),
                   "floor_z_world_m": floor_z},
        "label_legend": LABEL_LEGEND,
        "scene_params": _jsonable(scene.params),
    }
    return labels, report, extra


def _jsonable(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, (np.floating, float)):
            out[k] = round(float(v), 5)
        elif isinstance(v, (np.integer, int, bool, np.bool_)):
            out[k] = v.item() if hasattr(v, "item") else v
        else:
            out[k] = v
    return out
