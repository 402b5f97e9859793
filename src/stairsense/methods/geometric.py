"""The flagship geometric stair detector: levels, step edges and a global flight fit.

From one depth frame (SPEC floor frame throughout; heights relative to the camera until the
floor is found):

1. **Grid.** The depth image is thinned to about 240 x 212 points (rows kept denser than
   columns: step edges run along image rows) and turned into camera-frame points.
2. **Gravity.** From the camera JSON's IMU vector when given; otherwise the largest family
   of parallel surface normals that an upright camera could call "up", unless it would
   pitch the camera steeply down and a perpendicular family with a quarter of its votes
   keeps it near level (:func:`stairsense.geometry.gravity.estimate_up`). Either is
   refined below.
3. **Surfaces.** Points go to the floor frame and are averaged along image rows (never across
   them, so treads and risers do not mix). A point is *flat* where its surface, followed down
   the image column, rises less than ``flat_slope_deg`` (plus the D435 height noise there)
   and advances more than ``flat_min_advance_sigmas`` times the range noise (far off, noise
   alone makes a wall advance like a floor), *vertical* where it advances less than
   ``vertical_slope_deg`` from the vertical.
4. **Levels.** The heights of flat points (unaveraged) form peaks: treads, landings,
   floors. A pooled tilt fit (one slope for all levels, a height per level) removes the
   IMU's tilt error. The floor is the level met first, lowest in the image, in most image
   columns, 0.15-2.2 m below the camera (or, for an ascending flight, the level below it
   that runs into it: a first tread can fill the bottom of the view; where instead that
   tread runs into a level one rise below, the floor showing beside and beyond a narrow
   flight, a second hypothesis starts the flight one step lower); the camera height is
   measured from it.
5. **Levels hypothesis.** The stairs graph is the regular rise R that explains most levels
   as the floor plus k R (:func:`_regular_chain`). Walking up each image column, the end of
   a level of the flight, where a level beyond it begins, marks a point of the next step
   edge (through open risers, the nearer start of the upper level does; ascending, not
   where the level beyond lies above eye height, less ``EYE_LEVEL_M``: seen from below it
   is a nosing's underside, at eye level edge-on; such levels carry the rise on, and
   the risers place those edges, :meth:`_extend`). The edge lines
   share one direction (Hough search and pooled principal axis), which gives the heading;
   riser points, where seen, fix each foot line; an edge too thin to see (or found on the
   next edge's line) is placed from the others, in flights with at least
   ``min_seen_edges_to_fill`` edges seen; the flight is followed past its last level one
   run at a time (:meth:`_extend`: each step seen in ``min_followed_points`` grid points,
   a riser or, with fewer, an open riser's tread; ascending, also across one landing, to
   the nearest riser band beyond it that makes an edge; a riser running out of the top of
   the image is not counted).
   Ascending, a level must run straight into the next one up (a riser between): where the
   next level begins more than ``max_riser_advance_m`` farther on, a slope joins them (a
   ramp) and the flight ends there.
6. **Nosings hypothesis** (descending). Every nosing is an occluding edge where the range
   jumps away; the near sides of the jumps pile up at 0, -R, -2R, ... below the floor,
   found by a comb over R (:func:`_nosing_comb`), the floor's drop-off the nearest line,
   each edge where its surface ends (half a grid row past the last point on it). Within
   3 m the drop-off must lie level along its length (:func:`_level_edge`: where a walkway
   meets a ramp that falls away obliquely, the range jumps along an edge that falls with
   the ramp). A lone
   drop-off takes its rise from what its jumps land on; where they land deeper than a step
   (from afar the rays over the edge miss the lower treads) it is reported as a drop-off
   with no riser, no width (``extra["drop_width_m"]``: the drop-off edge's seen length,
   which runs on past the flight around a stairwell) and ``extra["drop_at_least_m"]``.
   The flight is followed past its last
   nosing as in 5 (each strip must end in a drop: where points lie beyond it but hardly
   any a rise lower, it is the floor at the flight's foot). A nosing beyond the
   first seen in fewer than ``min_extension_points`` points ends the hypothesis there
   (often a landing's far end or a turned flight), with the whole flight as its
   fallback; the other way round where the whole flight crosses a landing onto a
   well-seen nosing and runs on at its first run. A flight whose last nosing, well seen,
   lies a landing on is followed on from that nosing, where that counts more steps than
   the flight before the landing with its turned leg. Where no hypothesis makes a
   plausible flight, the first nosing (the floor's drop-off, the surest) is judged alone
   as a single step.
   Descending flights are judged by this hypothesis where it makes a plausible flight.
7. **Risers hypothesis** (ascending, where neither above makes one, or the levels make a
   single edge up: from a low camera the first tread is a level, the steps above eye
   height are not): far away or from a low camera only the risers show. Cut the non-flat
   points into height bands [k R, (k + 1) R] above the floor; for the right R each band
   piles up at one distance, one run further per band (:meth:`_riser_flights`; a wall
   fills the band above as well, a riser does not); at least three risers, or two
   beyond ``two_riser_min_distance_m``; then followed as in 5. Two risers alone are
   weaker evidence: their rise and run must meet the building code (``code_rise_m``,
   ``code_min_run_m``, ``code_step_rule_m``), and the top of the second must lie under
   ``two_riser_max_depression_deg`` below the camera's eye (seen more steeply, a flight's
   treads show as levels: two risers seen so alone are a shelf's or a seat's).
   The bands lie along the heading of lines through 8 cm height slices; far off, also
   along the heading nearby whose bands make the best flight, where that follows four
   risers or more (the longer flight wins).
8. **Turned legs** (L-shaped flights). Past a landing, the second leg turns by about
   90 deg: its edges run away from the camera, along the image columns, where column
   walks cross none. Walking along the image rows instead: descending, its nosings are
   drops by a rise onto something farther (:func:`_sideways_drops`, from flat points:
   posts drop at every height), one rise after another below the first leg's last
   (:meth:`_turned_leg_down`); ascending, its treads are levels one rise after another
   above the landing, each running into the next, or above eye height its risers fill
   the height bands one rise apart (:meth:`_turned_leg_up`). Their edges, beyond the
   first leg's last, must be parallel lines crossing it at 70-110 deg, one run apart (the
   first leg's, where it has one: :func:`_best_comb`), each a line rather than a surface
   full of drops, at least two, then followed on like the first leg. They count as steps
   (``extra["turned_leg"]``: how many, and the leg's heading); the flight's model stays
   the first leg's.
   **Winding flights** (spirals): each edge between levels is its own line, turned from
   the one before by the same 8-50 deg (:meth:`_winding`); where the lines meet is the
   stair's axis, and above the levels seen the flight goes on by its risers on the
   radial line turned once more (:meth:`_winding_risers`). Where that holds more edges
   than the straight flight followed on, each step is reported at its own line's
   distance, the tread is the walking line's (the middle of the seen width times the
   turn) and ``extra["winding"]`` gives the turn per step and the axis; where the first
   tread fills the view, the first edge is placed, unseen, on the line turned back one
   step (:meth:`_from_floor_around`).
9. **Flight fit.** Rise and run are least-squares slopes of level height and edge distance
   against the step index, with standard errors from the residuals and per-level scatter.
   A landing (one run longer than ``max_run_m``, up to ``max_landing_m``, with regular
   runs before and after it) is one more unknown offset of the edges after it, not a
   longer run; the edges past it count.
   The flight is accepted when rises are regular and rise, run and 2R + T are plausible
   (``step_rule_range_m``: building codes ask 0.55-0.70 m; the range covers every riser
   0.10-0.22 m with every tread 0.20-0.40 m, and old, outdoor and mock-up stairs; runs
   from ``min_run_m``, or ``min_winder_run_m`` with three edges or more: winders and
   spiral treads narrow towards their inner side). A
   single edge counts only as a hazard of at least ``single_step_min_rise_m``, above kerb
   height (the simulator's truth uses the same rule at 0.12 m), at least
   ``single_step_min_width_m`` wide (a step across a way, not a box on a table), seen in
   ``single_step_min_points`` columns, at most ``single_step_max_rise_m`` high, facing the
   camera within ``single_step_max_heading_deg`` and within ``single_step_max_distance_m``
   (ascending, descending; farther, one edge alone is too often a shadow or a stripe),
   ascending onto a level of at least ``single_step_min_level_points`` grid points unless
   the camera is less than ``single_step_grazing_m`` above it (a box's edge, a shelf or
   a wall's band seen from above makes a level of few points; a real tread is a sliver
   only to a camera just above it); a
   drop-off deeper than a step (what it lands on is direct evidence) up to
   ``max_distance_m``, seen in ``min_edge_points`` columns (far off, grazing dropouts
   leave few jumps on the floor's edge). Two edges up count only where seen at least
   ``min_two_edge_width_m`` wide (a chair's seat and back are narrower).
   Flights crossing the view at more than ``max_heading_deg``
   are not reported (noise bands of ramps and walls seen obliquely are the usual cause).
   A descending hypothesis whose first edge lies more than 0.3 m nearer than the chosen
   one's wins (the floor around a stairwell can end again farther on). Where two
   hypotheses fit the same flight (first edge, heading and run agree), the chosen one
   takes the edges the other found beyond its last (``extra["steps_from"]``).

Unorganized camera-frame point clouds (PCD / PLY) are first organized: a spinning LiDAR's
into its rings and firings (:func:`stairsense.geometry.organized.ring_grid`), whose rows
stand for the image's, its range noise ``lidar_range_sigma_m`` everywhere; any other
cloud into a depth image by a virtual pinhole camera fitted to it
(:func:`stairsense.geometry.organized.range_image`).
Frames the method cannot use (too few valid points, no floor, no plausible flight) give
``none`` with a reason in ``extra["reason"]``.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, replace

import cv2
import numpy as np
from scipy.special import expit

from stairsense.geometry.frames import floor_from_camera_rotation
from stairsense.geometry.gravity import frame_up
from stairsense.geometry.organized import (
    clear_copied_depth,
    frame_depth_image,
    grid_points,
    grid_steps,
    ring_grid,
    row_differences,
    smooth_along_rows,
)
from stairsense.geometry.pointcloud import voxel_downsample
from stairsense.geometry.stereo import stereo_depth_sigma_m
from stairsense.methods.base import StageClock, none_report
from stairsense.types import FirstStep, Frame, StairModel, StairReport, Step

FLOOR_TILT_MIN_DEG = 0.25  # the floor's own plane corrects the pooled tilt from here
EYE_LEVEL_M = 0.03  # levels this close below the camera, or above it, give no edges up
LEVEL_BIN_M = 0.01
SIDEWAYS_DROP_M = 0.05  # least drop over an edge that runs away from the camera
# The part of a riser's height band its points are taken from (nosings and treads lie
# in the rest).
RISER_CORE = (0.15, 0.85)
HALF_RISE_SHARE = 0.3  # see _regular_chain
FLAT_SPAN_PX = 4  # image rows a flat test's row difference spans at least (see detect)
LOOSE_JUMP_RANGE_M = 3.0  # nosing jumps short of 10 % of the range count up to here
LEVEL_EDGE_SLOPE = float(np.tan(np.radians(2.0)))  # see _level_edge
# Non-flat points in one floor cell spanning more height than three risers (with noise)
# belong to a wall, a post or a person, not to a riser.
TALL_CELL_M = 0.1
TALL_SPAN_M = 0.6
# A level met above this share of an image column's rows of other surfaces is seen over
# something (a table's front), not stood on.
FLOOR_SEEN_OVER = 0.05
# Most points where a riser stands must be steep (not flat): see _riser_steep_share.
MIN_RISER_STEEP_SHARE = 0.5
# Beyond this median range (m) of the riser candidates, headings up to
# RISER_HEADING_SPAN_DEG off the slices' lines are searched too (see _riser_flights).
RISER_HEADING_SEARCH_M = 3.0
RISER_HEADING_SPAN_DEG = 24
RISER_HEADING_COARSE_DEG = 8
RISER_HEADING_FINE_DEG = 4
# A flight along a searched heading, the best of many tried, needs more risers than one
# along the slices' heading: with patchier range noise (0.1 px disparity ripples) three
# risers' bands along some heading came of a far floor and of furniture.
RISER_SEARCHED_MIN_STEPS = 4
RISER_OUTLIER_SHARE = 0.3  # see _best_riser_bands
MAX_UNSEEN_FIRST_EDGES = 4  # see _fill_edges and _regular_chain
# Between levels the treads show, far fewer riser points need be steep (see _risers_stand).
MIN_LEVEL_RISER_STEEP_SHARE = 0.25


@dataclass
class Level:
    """A horizontal surface: ``height_m`` (relative to the camera, floor frame), the
    standard error of that height, and how many grid points lie on it."""

    height_m: float
    height_se_m: float
    count: int


@dataclass
class Edge:
    """One step edge of the flight, in the floor frame: ``distance_m`` along the travel
    direction, its standard error, the lateral extent seen and how many points show it
    (0: placed from the other edges). Rises come from the levels, not from edges."""

    distance_m: float
    distance_se_m: float
    lateral_m: tuple[float, float]
    points: int


class GeometricDetector:
    """Stairs from levels and step edges of one organized depth frame (module docstring)."""

    name = "geometric"

    def __init__(self, grid_rows: int = 240, grid_cols: int = 212, smooth_px: int = 5,
                 flat_slope_deg: float = 14.0, flat_noise_sigmas: float = 1.5,
                 flat_min_advance_sigmas: float = 0.7,
                 vertical_slope_deg: float = 30.0,
                 level_tolerance_m: float = 0.035, min_level_points: int = 25,
                 min_edge_points: int = 4, min_seen_edges_to_fill: int = 3,
                 min_rise_m: float = 0.07, max_rise_m: float = 0.24,
                 min_run_m: float = 0.15, min_winder_run_m: float = 0.12,
                 max_run_m: float = 0.55,
                 max_riser_advance_m: float = 0.3,
                 single_step_min_rise_m: float = 0.125, single_step_min_width_m: float = 0.5,
                 single_step_max_rise_m: float = 0.23, single_step_max_heading_deg: float = 45.0,
                 single_step_max_distance_m=(3.0, 5.0), single_step_min_points: int = 8,
                 single_step_min_level_points: int = 250, single_step_grazing_m: float = 0.5,
                 min_two_edge_width_m: float = 0.35, image_top_share: float = 0.2,
                 max_heading_deg: float = 60.0,
                 max_distance_m: float = 6.5, max_landing_m: float = 2.5,
                 two_riser_min_distance_m: float = 2.0,
                 two_riser_max_depression_deg: float = 12.0, code_rise_m=(0.10, 0.22),
                 code_min_run_m: float = 0.20, code_step_rule_m=(0.54, 0.70),
                 search_run_min_rise_m: float = 0.10,
                 step_rule_range_m=(0.38, 0.90), min_extension_points: int = 8,
                 min_followed_points: int = 4,
                 camera_height_range_m=(0.15, 2.2), confidence_scale: float = 1.137,
                 confidence_offset: float = 1.544, rise_std_scale: float = 1.8,
                 rise_std_per_m: float = 0.0012, run_std_scale: float = 1.6,
                 run_std_floor_m: float = 0.0055, lidar_range_sigma_m: float = 0.02):
        self.grid_rows = grid_rows
        self.grid_cols = grid_cols
        self.smooth_px = smooth_px
        self.flat_slope_deg = flat_slope_deg
        self.flat_noise_sigmas = flat_noise_sigmas
        self.flat_min_advance_sigmas = flat_min_advance_sigmas
        self.vertical_slope_deg = vertical_slope_deg
        self.level_tolerance_m = level_tolerance_m
        self.min_level_points = min_level_points
        self.min_edge_points = min_edge_points
        self.min_seen_edges_to_fill = min_seen_edges_to_fill
        self.min_rise_m = min_rise_m
        self.max_rise_m = max_rise_m
        self.min_run_m = min_run_m
        self.min_winder_run_m = min_winder_run_m
        self.max_run_m = max_run_m
        self.max_riser_advance_m = max_riser_advance_m
        self.single_step_min_rise_m = single_step_min_rise_m
        self.single_step_min_width_m = single_step_min_width_m
        self.single_step_max_rise_m = single_step_max_rise_m
        self.single_step_max_heading_deg = single_step_max_heading_deg
        self.single_step_max_distance_m = tuple(single_step_max_distance_m)
        self.single_step_min_points = single_step_min_points
        self.single_step_min_level_points = single_step_min_level_points
        self.single_step_grazing_m = single_step_grazing_m
        self.min_two_edge_width_m = min_two_edge_width_m
        self.image_top_share = image_top_share
        self.max_heading_deg = max_heading_deg
        self.max_distance_m = max_distance_m
        self.max_landing_m = max_landing_m
        self.two_riser_min_distance_m = two_riser_min_distance_m
        self.two_riser_max_depression_deg = two_riser_max_depression_deg
        self.code_rise_m = tuple(code_rise_m)
        self.code_min_run_m = code_min_run_m
        self.code_step_rule_m = tuple(code_step_rule_m)
        self.rise_std_scale = rise_std_scale
        self.rise_std_per_m = rise_std_per_m
        self.run_std_scale = run_std_scale
        self.run_std_floor_m = run_std_floor_m
        self.search_run_min_rise_m = search_run_min_rise_m
        self.step_rule_range_m = tuple(step_rule_range_m)
        self.min_extension_points = min_extension_points
        self.min_followed_points = min_followed_points
        self.camera_height_range_m = tuple(camera_height_range_m)
        self.confidence_scale = confidence_scale
        self.confidence_offset = confidence_offset
        self.lidar_range_sigma_m = lidar_range_sigma_m

    # ------------------------------------------------------------------ the pipeline
    def detect(self, frame: Frame) -> StairReport:
        clock = StageClock()
        lap = clock.lap

        def none(reason: str, camera_height=None) -> StairReport:
            return none_report(self.name, frame, reason, clock.finish(),
                               camera_height_m=camera_height)

        rings = None if frame.is_organized else ring_grid(frame.points_m)
        if rings is not None:
            rs, cs = grid_steps(rings.shape[:2], self.grid_rows, self.grid_cols)
            cam = np.ascontiguousarray(rings[::rs, ::cs])
            # sigma along the ray (m) at z-depths z (m): a LiDAR's is one figure.
            range_sigma = functools.partial(np.full_like, fill_value=self.lidar_range_sigma_m)
            flat_gap = 1
        else:
            image = frame_depth_image(frame)  # any other cloud becomes a range image
            if image is None:
                return none("fewer than 100 points in front of the camera")
            depth, intrinsics = image
            h, w = depth.shape
            if h < 32 or w < 32:
                return none(f"depth image {w}x{h} is too small (at least 32x32)")
            rs, cs = grid_steps((h, w), self.grid_rows, self.grid_cols)
            cam = clear_copied_depth(grid_points(depth, intrinsics, rs, cs))
            range_sigma = functools.partial(stereo_depth_sigma_m, fx_px=intrinsics.fx)
            # The flat test's row differences span FLAT_SPAN_PX of the camera's image rows
            # whatever its resolution: a stereo camera's range noise per pixel grows as
            # its focal length shrinks, as fast as a surface's advance per pixel does, so
            # that a shorter span (a 424x240 image, one image row per grid row) would halve
            # the advance against the noise. (A cloud's range image has virtual pixels:
            # its points keep their own camera's noise.)
            flat_gap = max(1, round(FLAT_SPAN_PX / (2 * rs))) if frame.is_organized else 1
        valid = np.isfinite(cam[..., 2])
        if valid.sum() < 0.05 * valid.size:
            return none(f"only {valid.mean():.0%} of the depth pixels are valid")
        lap("points")

        # Row averaging commutes with the rotation to the floor frame: done once, it serves
        # the gravity estimate and the surfaces.
        cam_smooth = smooth_along_rows(cam, self.smooth_px)
        up, gravity_source = frame_up(frame.gravity, cam_smooth, smooth_px=1)
        if up is None:
            return none("no surface that could be the floor (gravity not found)")
        if abs(up[2]) > np.cos(np.radians(2.0)) * np.linalg.norm(up):
            return none("the camera looks straight up or down: the floor frame's forward "
                        "axis (the optical axis on the floor) is undefined")
        rotation = floor_from_camera_rotation(-up)
        # cv2.transform: one C pass, several times faster than a float32 matmul here.
        rotation32 = rotation.astype(np.float32)
        raw = cv2.transform(cam, rotation32)
        pts = cv2.transform(cam_smooth, rotation32)
        diff = row_differences(pts, 1)
        d_xy = _norm_xy(diff)
        d_z = np.abs(diff[..., 2])
        # Height noise of a row difference: the sensor's noise along the ray (the D435
        # model's, or a LiDAR's), scaled by the ray's vertical share.
        with np.errstate(invalid="ignore", divide="ignore"):
            sigma_z = range_sigma(cam[..., 2])
            horizontal = _norm_xy(pts)
            sigma_per_range = sigma_z / np.sqrt(horizontal * horizontal + pts[..., 2] ** 2)
            sigma_h = sigma_per_range * np.abs(pts[..., 2])
            # A row's advance must stand out of the range noise: far off, the noise alone
            # makes a wall advance as much as a floor does.
            sigma_xy = sigma_per_range * horizontal
            # Python floats: a NumPy float64 scalar would make float64 copies of the grids.
            flat_slope = float(np.tan(np.radians(self.flat_slope_deg)))
            flat_xy, flat_z = d_xy, d_z
            if flat_gap > 1:
                wide = row_differences(pts, flat_gap)
                flat_xy, flat_z = _norm_xy(wide), np.abs(wide[..., 2])
            flat = (valid & (flat_z < flat_slope * flat_xy + self.flat_noise_sigmas * sigma_h)
                    & (flat_xy > self.flat_min_advance_sigmas * sigma_xy))
            vertical = valid & (d_xy < float(np.tan(np.radians(self.vertical_slope_deg))) * d_z)
        steep = valid & ~flat  # risers, walls, obstacles: what is not walked on
        lap("surfaces")

        levels, level_of, tilt = self._levels(pts, flat, raw, frame.gravity is not None)
        if not levels:
            return none("no horizontal surfaces")
        floor = self._floor(levels, level_of, valid)
        if floor is None:
            return none("no floor 0.15-2.2 m below the camera")
        camera_height = -levels[floor].height_m
        lap("levels")

        transitions = _column_transitions(level_of)
        # counts[i, j]: image columns where level i runs into level j.
        counts = np.zeros((len(levels), len(levels)), dtype=np.intp)
        np.add.at(counts, (transitions[:, 2], transitions[:, 3]), 1)
        models = []
        for direction in ("up", "down"):
            start = self._lowest_start(levels, counts, floor) if direction == "up" else floor
            chain = self._chain(levels, counts, start, direction)
            if len(chain) >= 2:
                model = self._flight(pts, diff, transitions, vertical, levels,
                                     level_of, chain, direction, range_sigma)
                if model is not None and direction == "up" and not self._risers_stand(
                        model, pts, steep, range_sigma):
                    model = None
                if model is not None and start != floor:
                    model["camera_height_m"] = -levels[start].height_m
                models.append(model)
                if model is not None and direction == "up":
                    models.append(self._from_floor_around(model, levels, counts, start))
        # (The tilt fit changed heights only.)
        jumps = _occluding_jumps(pts, horizontal, sigma_xy, raw)
        for model in models:  # the levels hypotheses (the nosings' are made of jumps)
            if model is not None and model["direction"] == "down":
                # Seen from above, a step down hides the lower tread behind its nosing:
                # range jumps along the edge (a ramp's start has none: it runs on). A
                # single step down needs them (_report).
                model["edge_jumps"] = _jumps_along(model["edges"][0], model["travel"], jumps,
                                                   pts, levels[floor].height_m)
        # Drops along image rows, for turned second legs: computed once, where needed.
        sideways = functools.cache(lambda: _sideways_drops(raw, flat))
        models.append(self._nosing_flight(raw, raw, sideways, pts, jumps, levels, floor,
                                          "nosings", range_sigma))
        models = [m for m in models if m is not None]
        lap("edges")
        outcomes = [self._report_or_fallback(m, m.get("camera_height_m", camera_height),
                                             frame) for m in models]
        nosings = [m for m in models if m["hypothesis"] == "nosings"]
        # Nosing points from the raw grid are exact but sparse, from the row-averaged one
        # found more often but pulled down on oblique nosings: the averaged ones only
        # where the raw ones make no plausible flight.
        if not any(isinstance(r, StairReport) and r.extra["hypothesis"] == "nosings"
                   for r in outcomes):
            averaged = self._nosing_flight(raw, pts, sideways, pts, jumps, levels, floor,
                                           "nosings-averaged", range_sigma)
            # Averaging along rows smears nosings that cross the view obliquely: averaged
            # points are trusted for flights within 45 deg of facing the camera.
            if averaged is not None and abs(_heading_deg(averaged["travel"])) <= 45.0:
                outcomes.append(self._report_or_fallback(averaged, camera_height, frame))
                nosings.append(averaged)
        lap("model")
        # Risers only where nothing else is plausible that they could beat: descending
        # nosings win over any flight, an ascending flight of levels with two edges or
        # more too. A single edge does not: from a low camera the first tread of a flight
        # is a level, the steps above eye height show their risers alone.
        plausible = [r for r in outcomes if isinstance(r, StairReport)]
        up_steps = [r.stairs.num_steps for r in plausible if r.label == "up"]
        if max(up_steps, default=0) < 2 and not any(
                r.label == "down" and r.extra["hypothesis"] != "levels" for r in plausible):
            outcomes += [self._report(risers, camera_height, frame)
                         for risers in self._riser_flights(pts, steep, levels[floor], range_sigma)]
        lap("risers")
        if not outcomes:
            return none("no step edges", camera_height)
        reports = [r for r in outcomes if isinstance(r, StairReport)]
        if not reports:
            # The floor's drop-off is the surest nosing: where the nosings found beyond it
            # make no plausible flight, and nothing else does, it may be a step down alone.
            alone = [self._report(_first_edges(m, 1), camera_height, frame)
                     for nosing in nosings for m in (nosing, nosing.get("fallback"))
                     if m is not None and len(m["edges"]) >= 2]
            reports = [r for r in alone if isinstance(r, StairReport)]
        if not reports:
            return none("no plausible flight: " + "; ".join(outcomes), camera_height)
        # An ascending flight starts below the floor, its first tread filling the bottom of
        # the view: a descent from that tread onto the flight's own start, no nearer than
        # its first edge, is the tread dropping back to the floor.
        below = [(r.camera_height_m, r.stairs.first_step.distance_m) for r in reports
                 if r.camera_height_m > camera_height]
        reports = [r for r in reports if not (
            r.label == "down" and r.stairs.riser_height_m is not None
            and any(abs(camera_height + r.stairs.riser_height_m - h) < 0.03
                    and r.stairs.first_step.distance_m > d - 0.1 for h, d in below))]
        # Descending flights are judged by their nosings where those work (levels of
        # descending treads are slivers, easily doubled by a false level between them);
        # otherwise most steps wins.
        report = max(reports, key=lambda r: (r.label == "down" and r.extra["hypothesis"] != "levels",
                                             r.stairs.num_steps, -reports.index(r)))
        nearer = [r for r in reports if r.label == report.label == "down"
                  and r.stairs.first_step.distance_m < report.stairs.first_step.distance_m - 0.3]
        if nearer:
            # The floor ends first where the user would step off: a far drop-off line
            # (a gallery's edge beyond the stairwell) is not the first step.
            report = min(nearer, key=lambda r: r.stairs.first_step.distance_m)
        # (Steps merge by index along one straight leg: a flight with a turned leg or a
        # winding one is not merged.)
        bent = ("turned_leg", "winding")
        longer = [r for r in reports if _same_flight(r.stairs, report.stairs)
                  and r.stairs.num_steps > report.stairs.num_steps
                  and not any(k in r.extra or k in report.extra for k in bent)]
        if longer:
            # Another hypothesis followed the same flight farther: its further edges count.
            report = _lengthened(report, max(longer, key=lambda r: r.stairs.num_steps))
        report.timing_ms = clock.finish()
        report.extra = {"gravity": gravity_source, "tilt_correction_deg": round(tilt, 3),
                        "gravity_camera": _rounded(-up / np.linalg.norm(up)), **report.extra}
        return report

    # ------------------------------------------------------------------ levels and floor
    def _levels(self, pts: np.ndarray, flat: np.ndarray, raw: np.ndarray,
                imu_gravity: bool):
        """Levels from the height histogram of flat points (flat judged on the row-averaged
        ``pts``, heights from ``raw``), with a pooled tilt fit (applied
        to ``pts`` and to the unsmoothed ``raw`` in place; with ``imu_gravity``, gravity
        from an IMU, refined by the floor's own plane); returns (levels sorted by height,
        (h, w) level index or -1, tilt in degrees)."""
        # Heights from the unsmoothed points: averaging along a row that crosses an oblique
        # edge would make false levels half-way between two treads.
        with np.errstate(invalid="ignore"):
            idx = np.flatnonzero(flat & (np.abs(raw[..., 2]) < 2.6))  # NaN compares False
        if len(idx) < self.min_level_points:
            return [], None, 0.0
        # (N, 3): a copy, untilted alike (below); np.take, several times faster than
        # indexing by idx.
        on_flat = np.take(raw.reshape(-1, 3), idx, axis=0)
        heights = on_flat[:, 2]
        min_count = max(self.min_level_points, 0.002 * len(idx))
        peaks = _histogram_peaks(heights, LEVEL_BIN_M, 1.5, min_count, 0.05)
        total = np.zeros(2)

        def untilt(a: float, b: float) -> np.ndarray:
            """Remove the slopes (a, b) from ``pts``, ``raw`` and ``on_flat``; the new
            level peaks."""
            # z -= a x + b y: one C pass per grid, in place (``on_flat``, from np.take, is
            # contiguous: its reshape is a view).
            shear = np.array([[1, 0, 0], [0, 1, 0], [-a, -b, 1]], np.float32)
            for grid in (pts, raw, on_flat.reshape(-1, 1, 3)):
                cv2.transform(grid, shear, dst=grid)
            total[:] += a, b
            return _histogram_peaks(heights, LEVEL_BIN_M, 1.5, min_count, 0.05)

        # Pooled tilt: one (a, b) slope for all levels, removing the IMU's few tenths of a
        # degree (heights of far levels would otherwise drift by ~1 cm per metre). Two
        # slopes: a quarter of the points suffices.
        q = on_flat[::4]
        a, b = _pooled_tilt(q, _assign(q[:, 2], peaks, self.level_tolerance_m), len(peaks))
        if 0.0 < np.degrees(np.arctan(np.hypot(a, b))) < 4.0:
            peaks = untilt(a, b)
        if imu_gravity and len(peaks):
            # An IMU's gravity can be a degree off; tilted by that, a level spreads in
            # height, only its middle is assigned to it and the pooled fit falls short (by
            # half, on noise-free depth). The floor the camera stands on (of the levels a
            # camera height below, the one most points in the bottom quarter of the image
            # lie on), fitted alone as a plane, corrects what remains, where that is
            # FLOOR_TILT_MIN_DEG or more (less is within the fit's own noise). Without an
            # IMU, gravity was fitted to these planes already.
            q = on_flat[::4]
            lab = _assign(q[:, 2], peaks, self.level_tolerance_m)
            lo_h, hi_h = self.camera_height_range_m
            floor_like = np.append((-peaks >= lo_h) & (-peaks <= hi_h), False)
            bottom = lab[(idx[::4] >= 0.75 * flat.size) & floor_like[lab]]
            if len(bottom):
                floor_z = peaks[np.bincount(bottom).argmax()]
                near = q[np.abs(q[:, 2] - floor_z) < 0.06]
                if len(near) >= 50:
                    a, b = _plane_slopes(near, 0.02)
                    if FLOOR_TILT_MIN_DEG <= np.degrees(np.arctan(np.hypot(a, b))) < 4.0:
                        peaks = untilt(a, b)
        tilt = float(np.degrees(np.arctan(np.hypot(*total))))
        lab = _assign(heights, peaks, self.level_tolerance_m)
        on = lab >= 0
        n = len(peaks)
        lab_on = np.compress(on, lab)
        count = np.bincount(lab_on, minlength=n).astype(float)
        z = np.compress(on, heights).astype(float)
        mean = np.bincount(lab_on, z, minlength=n) / np.maximum(count, 1)
        var = np.bincount(lab_on, z * z, minlength=n) / np.maximum(count, 1) - mean ** 2
        # Standard error inflated by 1.25 for the noise correlation along rows.
        levels = [Level(float(mean[k]), float(1.25 * np.sqrt(max(var[k], 0.0) / count[k])),
                        int(count[k])) for k in range(n) if count[k] > 0]
        remap = np.cumsum(count > 0) - 1
        level_of = np.full(flat.shape, -1, dtype=np.int32)
        level_of.reshape(-1)[np.compress(on, idx)] = remap[lab_on]
        return levels, level_of, tilt

    def _risers_stand(self, model: dict, pts: np.ndarray, steep: np.ndarray,
                      range_sigma) -> bool:
        """Whether an ascending flight of levels has risers between them: of its points
        at each edge, in the core of the height band up to the next level, at least
        ``MIN_LEVEL_RISER_STEEP_SHARE`` are steep (:func:`_riser_steep_share`; a far ramp's
        bands of levels, flat all through, have only the noise's steep points). True
        where the model has fewer than two edges or no rise, and where no edge shows
        ``min_edge_points`` such points (open risers: air between the treads)."""
        rise = _model_rise(model)
        edges: list[Edge] = model["edges"]
        if rise is None or len(edges) < 2:
            return True
        tol = self._band_tolerance_m(edges[0].distance_m, range_sigma)
        share = _riser_steep_share(pts, steep, model["levels"][0].height_m, model["travel"],
                                   rise, np.array([e.distance_m for e in edges]), tol,
                                   self.min_edge_points)
        return share is None or share >= MIN_LEVEL_RISER_STEEP_SHARE

    def _floor(self, levels: list[Level], level_of: np.ndarray,
               valid: np.ndarray) -> int | None:
        """The level the camera stands on: of the levels a plausible camera height below
        the camera, the one met first (lowest in the image) in most image columns, counting
        only columns where it is met before ``FLOOR_SEEN_OVER`` of the grid's rows of
        valid points on no level (``level_of`` -1): a table's or a box's top seen over
        its front, the camera not on it (all columns where none is met so)."""
        lo, hi = self.camera_height_range_m
        ok = np.array([lo <= -lev.height_m <= hi and lev.count >= self.min_level_points
                       for lev in levels])
        if not ok.any():
            return None
        # A lookup table whose last entry (index -1: no level) is False.
        lab = np.where(np.take(np.append(ok, False), level_of), level_of, -1)[::-1]
        has = lab >= 0
        first_row = np.argmax(has, axis=0)
        cols = np.flatnonzero(has.any(axis=0))
        # Per column, the valid points on no level up to its first row on one.
        off_level = ((valid[::-1] & (level_of[::-1] < 0))
                     & (np.arange(len(lab))[:, None] <= first_row)).sum(axis=0)
        at_feet = cols[off_level[cols] <= FLOOR_SEEN_OVER * len(lab)]
        if len(at_feet):
            cols = at_feet
        votes = np.bincount(lab[first_row[cols], cols], minlength=len(levels))
        return int(np.argmax(votes))

    def _lowest_start(self, levels: list[Level], counts: np.ndarray, floor: int) -> int:
        """Where an ascending flight starts: close to the first step, the first tread can
        fill the bottom of the image and pass for the floor. A level one step-like rise
        lower, within camera-height range, that runs into it in at least
        ``min_extension_points`` image columns (``counts``, level by level) is the real
        floor (repeated while one exists; in fewer, it is as often noise strewn over a
        seat's front)."""
        start = floor
        while True:
            below = [j for j in self._floors_a_step_below(levels, start)
                     if counts[j, start] >= self.min_extension_points]
            if not below:
                return start
            start = max(below, key=lambda j: counts[j, start])

    def _floors_a_step_below(self, levels: list[Level], start: int) -> list[int]:
        """Indices of the levels one step-like rise below level ``start`` that are within
        camera-height range: the floors the camera may stand on if ``start`` is a tread."""
        lo, hi = self.camera_height_range_m
        return [j for j, lev in enumerate(levels)
                if self.min_rise_m <= levels[start].height_m - lev.height_m <= self.max_rise_m
                and lo <= -lev.height_m <= hi]

    def _from_floor_around(self, model: dict, levels: list[Level], counts: np.ndarray,
                           start: int) -> dict | None:
        """An ascending flight whose start is really its first tread: right before a narrow
        flight, the tread fills the bottom of the view and the floor shows only beside and
        beyond it (``start`` runs into it in ``min_edge_points`` image columns, never the
        other way). A level with at least a fifth of the start's points, one step-like
        rise lower and within camera-height range, is then taken for the floor, and the
        flight gets one more edge, unseen, one run before its first (a second hypothesis:
        the report's fit judges whether the rises stay regular; a winding flight's, on the
        line turned back by one step about its axis). None without such a level or
        without two edges to give the run."""
        around = [j for j in self._floors_a_step_below(levels, start)
                  if levels[j].count > 0.2 * levels[start].count
                  and counts[start, j] >= self.min_edge_points]
        edges: list[Edge] = model["edges"]
        runs = np.diff([e.distance_m for e in edges])
        runs = runs[(runs >= self.min_winder_run_m) & (runs <= self.max_run_m)]
        if not around or not len(runs):
            return None
        first = edges[0].distance_m - float(np.median(runs))
        if first < 0.1:
            return None  # the camera would stand on the flight
        floor = levels[max(around, key=lambda j: levels[j].count)]
        unseen = Edge(first, 2.0 * edges[0].distance_se_m + 0.01, edges[0].lateral_m, 0)
        extended = {**model, "edges": [unseen, *edges], "levels": [floor, *model["levels"]],
                    "level_k": [0, *(k + 1 for k in model["level_k"])],
                    "camera_height_m": -floor.height_m}
        winding = model.get("winding")
        if winding is not None:
            n0 = _turned(winding["normals"][0], -winding["turn_deg"])
            extended["travel"] = n0
            extended["winding"] = {**winding, "normals": np.vstack([n0, winding["normals"]]),
                                   "distances_m": [abs(float(n0 @ winding["centre_m"])),
                                                   *winding["distances_m"]]}
        return extended

    def _chain(self, levels: list[Level], counts: np.ndarray, floor: int,
               direction: str) -> list[tuple[int, int]]:
        """The stairs graph from the floor: ``(level index, step number k)`` pairs (the
        floor is k = 0) of the regular rise that explains most levels, each step scored by
        the image columns (``counts``) that run into it from the step before
        (:func:`_regular_chain`)."""
        heights = np.array([lev.height_m for lev in levels])
        return _regular_chain(heights, np.array([lev.count for lev in levels]), floor,
                              1 if direction == "up" else -1, self.min_rise_m,
                              self.max_rise_m, lambda i, j: counts[i, j],
                              self.min_edge_points)

    def _flight(self, pts, diff, pairs, vertical, levels, level_of, chain,
                direction, range_sigma):
        """Edges between consecutive levels of ``chain`` (``pairs``: the column
        transitions), their shared direction and distances; an edge hidden by a missing
        level is filled in one run on; None without a well-supported edge. ``pts`` is the
        (h, w, 3) row-averaged floor-frame grid; ``range_sigma``: the sensor's range
        noise (m) at a z-depth (m)."""
        groups = []
        sign = 1.0 if direction == "up" else -1.0
        heights = np.array([lev.height_m for lev in levels])
        for (a, ka), (b, kb) in itertools.pairwise(chain):
            if direction == "up" and heights[b] > -EYE_LEVEL_M:
                # A level above the camera is seen from below (nosings' undersides), one
                # at eye level edge-on: they carry the chain's rise on, but their starts
                # are no edges (the risers' bands place those, _extend).
                break
            # The end of level a, whichever level beyond it comes next in the column (thin
            # treads may be skipped, riser points averaged with a tread make false levels
            # between), marks edge ka + 1.
            later = sign * (heights - heights[a]) > 0.03  # a lookup table by level
            sel = (pairs[:, 2] == a) & later[pairs[:, 3]]
            rows, cols = pairs[sel, 0], pairs[sel, 1]
            if len(rows) < self.min_edge_points:
                if not groups:
                    # The first treads unseen (under a level LiDAR's lowest beam, behind
                    # an obstacle): the edges start where the levels are seen meeting.
                    continue
                break
            xy = pts[rows, cols, :2].astype(float)
            step = np.abs(diff[rows, cols, :2]).astype(float)
            if direction == "up":
                # Through open risers the lower level shows beyond the edge; then the
                # nearer start of the upper level (its nosing) marks the edge instead.
                start = pts[pairs[sel, 4], cols, :2].astype(float)
                advance = np.hypot(*start.T) - np.hypot(*xy.T)
                # Where this level runs into the next one up, a riser joins them (no
                # advance in between); a ramp rises over a long run. Only where the next
                # level starts within reach: far off, a few tenths of a degree of tilt lift
                # the floor to a low tread's height.
                reach = np.hypot(*start.T) < self.max_distance_m
                onto = advance[(pairs[sel, 3] == b) & reach]
                if len(onto) >= self.min_edge_points and (
                        _median(onto) > self.max_riser_advance_m if kb == ka + 1
                        # First treads unseen are a run deep each, from the floor's
                        # end on: a seat overhanging the floor starts where it ends.
                        else ka == 0 and _median(onto) < (kb - 1) * self.min_run_m):
                    break
                nearer = advance < -0.05
                xy[nearer] = start[nearer]
                step[nearer] = -np.abs(diff[pairs[sel, 4], cols, :2][nearer])
            groups.append((ka + 1, xy, step))
        if not groups:
            return None
        lines = _edge_lines([xy for _, xy, _ in groups])
        if lines is None:
            return None
        travel, inliers = lines
        if travel @ np.mean(groups[0][1], axis=0) < 0:
            travel = -travel
        side = np.array([-travel[1], travel[0]])
        height_of = {k: levels[j].height_m for j, k in chain}
        vertical_pts = (np.compress(vertical.ravel(), pts.reshape(-1, 3), axis=0)
                        if direction == "up" else None)
        found: dict[int, Edge] = {}
        for (number, xy, step), keep in zip(groups, inliers):
            if found:
                # Edges come in order, one run (within building norms) apart: the line of
                # this group is its densest one in that range, not anywhere; failing that,
                # one landing farther, once two edges have set the run.
                last = max(found)
                s_all = xy @ travel
                gap = number - last
                base = found[last].distance_m
                windows = [(base + 0.5 * self.min_run_m * gap, base + self.max_run_m * gap)]
                landed = any(found[j].distance_m - found[i].distance_m > self.max_run_m * (j - i)
                             for i, j in itertools.pairwise(sorted(found)))
                if len(found) >= 2 and not landed:
                    windows.append((windows[0][1],
                                    base + self.max_run_m * (gap - 1) + self.max_landing_m))
                    # Through open risers a level's end shows twice, at its nosing and
                    # where the floor below shows beyond: the one a run on comes first.
                    runs = [(found[j].distance_m - found[i].distance_m) / (j - i)
                            for i, j in itertools.pairwise(sorted(found))]
                    run = _median(np.array(runs))
                    if self.min_winder_run_m <= run <= self.max_run_m:
                        ahead = base + run * gap
                        windows.insert(0, (ahead - 0.3 * run, ahead + 0.3 * run))
                for lo, hi in windows:
                    window = (s_all > lo) & (s_all < hi)
                    if window.sum() >= self.min_edge_points:
                        centre = _densest(s_all[window], 0.04)
                        keep = np.abs(s_all - centre) <= 0.04
                        if keep.sum() >= self.min_edge_points:
                            break
            if keep.sum() < self.min_edge_points:
                continue  # placed from its neighbours below, if they are found
            s, t, step = xy[keep] @ travel, xy[keep] @ side, step[keep]
            # The last point of the nearer level lies up to one grid row before the edge
            # (the first point of the farther one up to one row after it, its row step
            # negative): half a row's advance along the travel direction, on average.
            s_edge = s + 0.25 * np.sign(step[:, 0] + step[:, 1]) * np.abs(step @ travel)
            lateral = _lateral_range(t)
            if lateral[1] - lateral[0] < 0.1:
                continue
            distance, se = _median_se(s_edge)
            if direction == "up" and number in height_of:
                foot = _riser_distance(vertical_pts, travel, side, distance, lateral,
                                       height_of[number - 1], height_of[number])
                if foot is not None:
                    distance, se = foot
            found[number] = Edge(distance, se, lateral, len(s))
        for number in sorted(found)[:-1]:
            if (number + 1 in found and abs(found[number + 1].distance_m
                                            - found[number].distance_m) < 0.5 * self.min_run_m):
                # An edge on the next one's line (through open risers the next level's
                # start can lie at the nosing beyond) is unseen: placed from the others.
                del found[number]
        if not found:
            return None
        if 1 not in found and len(found) < 2:
            return None
        edges = _fill_edges(found)
        if not edges:
            return None

        def on_levels(edges: list[Edge]) -> dict:
            kept = [(j, k) for j, k in chain if k <= len(edges)]
            return {"hypothesis": "levels", "direction": direction, "travel": travel,
                    "edges": edges, "levels": [levels[j] for j, _ in kept],
                    "level_k": [k for _, k in kept]}

        model = self._extend(pts, on_levels(edges), range_sigma)
        winding = (self._winding(groups, travel, found, vertical_pts, height_of)
                   if direction == "up" else None)
        if winding is not None and len(winding["edges"]) > len(model["edges"]):
            # Edges that turn step by step, more of them than the straight flight
            # followed on holds: a winding flight (not followed on, not turned).
            return {**on_levels(winding["edges"]), "winding": winding}
        if direction == "up":
            return self._turned_leg_up(model, pts, level_of, levels, vertical_pts, range_sigma)
        return model

    def _winding(self, groups: list, travel: np.ndarray, found: dict[int, Edge],
                 vertical_pts: np.ndarray, height_of: dict[int, float]) -> dict | None:
        """A winding (spiral) flight up from the edge points of its levels: ``groups`` of
        (edge number, (M, 2) floor-frame points, their row steps), in order. Each edge is
        its own line (:func:`_edge_lines` on its group alone), the first the common fit's
        (``travel``, ``found[1]``), each next one turned from the one before by the same
        angle, 8-50 deg, within 15 deg (the radial edges of a helical stair); up to the
        first that is not. None unless three edges or more, and more than ``found`` holds.
        Otherwise ``"edges"``: the edges as distances along the walking line (the middle
        of the seen width: the first edge's distance, then one walking-line tread per
        step; rise and run are fitted over them as over a straight flight's) with their
        radial extent as lateral range, ``"distances_m"``: each edge line's own
        perpendicular distance from the camera, ``"normals"``, ``"side"`` (+-1: the edges
        lie from the axis along side (-normal_y, normal_x)), ``"centre_m"`` (where the
        edge lines meet: the stair's axis) and ``"turn_deg"`` (per step). Above the
        levels seen, the flight goes on by its risers (:meth:`_winding_risers`;
        ``vertical_pts``: (N, 3) the riser candidates; ``height_of``: the chain's level
        height by step number)."""
        if 1 not in found:
            return None
        normals, offsets, inliers = [travel], [found[1].distance_m], []
        turns: list[float] = []
        for number, xy, _ in groups:
            if number != len(inliers) + 1:
                break  # a level missed: the edges after it are not placed
            if number > 1:
                heading = np.degrees(np.arctan2(normals[-1][1], normals[-1][0]))
                centre = heading + (np.mean(turns) if turns else 0.0)
                width = 15.0 if turns else 50.0
                line = _edge_lines([xy], angles_deg=(centre - width, centre + width))
                if line is None:
                    break
                normal = line[0] if line[0] @ normals[-1] > 0 else -line[0]
                turn = float(np.degrees(np.arctan2(
                    normals[-1][0] * normal[1] - normals[-1][1] * normal[0],
                    normals[-1] @ normal)))
                if not 8.0 <= abs(turn) <= 50.0 or (turns and (
                        np.sign(turn) != np.sign(turns[0]) or abs(turn - np.mean(turns)) > 15.0)):
                    break
                s = xy @ normal
                offset = _densest(s, 0.04)
            else:
                normal, s, offset = travel, xy @ travel, found[1].distance_m
            keep = np.abs(s - offset) <= 0.04
            if keep.sum() < self.min_edge_points:
                break
            if number > 1:
                normals.append(normal)
                offsets.append(_median(s[keep]))
                turns.append(turn)
            inliers.append(xy[keep])
        n = len(inliers)
        if n < 3:
            return None
        normals_a = np.array(normals[:n])
        # The axis: where the edge lines meet (least squares; the turns make them cross).
        centre = np.linalg.solve(normals_a.T @ normals_a, normals_a.T @ np.array(offsets[:n]))
        if np.max(np.abs(normals_a @ centre - np.array(offsets[:n]))) > 0.1:
            return None  # lines turning by chance (noise) meet nowhere in particular
        extents = [tuple(_quantiles(np.hypot(*(p - centre).T), (0.05, 0.95)))
                   for p in inliers]
        turn = float(np.mean(turns))
        ks = sorted(height_of)
        rise, _ = _slope(np.array(ks, dtype=float), np.array([height_of[k] for k in ks]),
                         np.ones(len(ks)))
        last = normals_a[-1]
        side = 1.0 if _median((inliers[-1] - centre) @ np.array([-last[1], last[0]])) > 0 else -1.0
        more = self._winding_risers(vertical_pts, centre, last, side, turn, n, extents,
                                    height_of[0], rise)
        normals_a = np.vstack([normals_a, *(m[0] for m in more)])
        offsets = [*offsets[:n], *(m[1] for m in more)]
        extents = [*extents, *(m[2] for m in more)]
        counts = [*(len(p) for p in inliers), *(m[3] for m in more)]
        if len(counts) <= len(found):
            return None
        walk_m = float(np.median([0.5 * (lo + hi) for lo, hi in extents]))
        tread = walk_m * float(np.radians(abs(turn)))
        first = found[1]
        edges = [Edge(first.distance_m + i * tread,
                      first.distance_se_m if i == 0 else max(first.distance_se_m, 0.01),
                      extent, count) for i, (extent, count) in enumerate(zip(extents, counts))]
        return {"edges": edges, "distances_m": [abs(float(d)) for d in offsets],
                "normals": normals_a, "side": side, "centre_m": centre, "turn_deg": turn}

    def _winding_risers(self, vertical_pts: np.ndarray, centre: np.ndarray,
                        normal: np.ndarray, side: float, turn_deg: float, n: int,
                        extents: list, floor_z: float, rise: float) -> list[tuple]:
        """Edges of a winding flight beyond its ``n`` found (the last with unit ``normal``),
        by their risers: riser k + 1 fills the core of the height band [k R, (k + 1) R]
        above the floor (``floor_z``: its height) on the radial line through ``centre``
        turned ``turn_deg`` from the one before, within 4 cm of it and within the radial
        ``extents`` found (10 cm to spare); up to the first with fewer than
        ``min_extension_points`` points; ``side``: +-1, the side of the axis the edges lie
        on, along (-normal_y, normal_x). Returns (normal, offset along it, radial extent,
        points) per edge."""
        p = vertical_pts[:, :2].astype(float) - centre
        dz = vertical_pts[:, 2] - floor_z
        r_lo = min(lo for lo, _ in extents) - 0.1
        r_hi = max(hi for _, hi in extents) + 0.1
        out = []
        for k in range(n, n + 16):
            normal = _turned(normal, turn_deg)
            radius = p @ (side * np.array([-normal[1], normal[0]]))  # out from the axis
            on = ((np.abs(p @ normal) <= 0.04) & (radius >= r_lo) & (radius <= r_hi)
                  & _in_riser_band(dz, k, rise))
            if np.count_nonzero(on) < self.min_extension_points:
                break
            out.append((normal, float(normal @ centre + _median(p[on] @ normal)),
                        tuple(_quantiles(radius[on], (0.05, 0.95))),
                        int(np.count_nonzero(on))))
        return out

    def _nosing_flight(self, raw: np.ndarray, grid: np.ndarray, sideways, floor_grid: np.ndarray,
                       jumps, levels: list[Level], floor: int, hypothesis: str, range_sigma
                       ) -> dict | None:
        """Descending stairs from their nosings: seen from above, each lower tread hides
        behind the nosing before it, so the treads show as slivers but every nosing is an
        occluding edge (``jumps``, from :func:`_occluding_jumps`). Their near sides pile up
        at heights 0, -R, -2R, ... below the floor; each pile is one nosing line. The points
        come from ``grid``: the unsmoothed ``raw`` one gives exact positions, the
        row-averaged one more of them (averaging along a row that crosses an oblique nosing
        pulls its points down and away); what the jumps land on always comes from ``raw``
        (averaged, the landing mixes with the floor beside it). The flight is followed
        over ``floor_grid``, the row-averaged (h, w, 3) grid (:meth:`_extend`, with the
        sensor's ``range_sigma``); ``sideways``: a callable giving the frame's drops along
        image rows, for a turned second leg (:meth:`_turned_leg_down`)."""
        floor_z = levels[floor].height_m
        rows, cols, strict = jumps
        p = grid[rows + 2, cols].astype(float)  # the near sides: they find the lines
        depth_below = floor_z - p[:, 2]
        # Down a flight the nosings close in on the treads beyond them (less of each
        # lower tread is hidden): their jumps need only stand out of the noise. At the
        # floor's own height, a grazing floor's rows would pass for such jumps.
        keep = ((depth_below > -0.03) & (depth_below < 2.6)
                & (strict | (depth_below > 0.5 * self.min_rise_m)))
        rows, cols, p, depth_below = rows[keep], cols[keep], p[keep], depth_below[keep]
        edge_xy = _edge_before_jump(grid, rows, cols, p)  # where the edges are
        beyond_z = raw[rows, cols, 2].astype(float)  # what each jump lands on
        if len(p) < 2 * self.min_edge_points:
            return None
        lab = _nosing_comb(depth_below, self.min_rise_m, self.max_rise_m,
                           self.min_edge_points)
        chain = list(range(int(lab.max()) + 1))
        if len(chain) < 1 or (lab == 0).sum() < self.min_edge_points:
            return None
        groups = [p[lab == k, :2] for k in chain]
        lines = _edge_lines(groups, nearest_first=True)
        side_set_aside = lines is not None and abs(_heading_deg(lines[0])) > self.max_heading_deg
        if side_set_aside:
            # A stairwell's side is a drop-off too, often the longer one: its edge points
            # are set aside and the nosings sought among the rest, where they make a
            # flight of two or more (a lone drop-off beside a longer one is a platform's
            # end, a ramp's top as often as a step's).
            for k, inlier in zip(chain, lines[1]):
                lab[np.flatnonzero(lab == k)[inlier]] = -1
            groups = [p[lab == k, :2] for k in chain]
            chain = chain[:next((i for i, g in enumerate(groups)
                                 if len(g) < self.min_edge_points), len(chain))]
            groups = groups[:len(chain)]
            lines = _edge_lines(groups, nearest_first=True) if chain else None
        if lines is None:
            return None
        travel, inliers = lines
        if travel @ groups[0].mean(axis=0) < 0:
            travel = -travel
        side = np.array([-travel[1], travel[0]])
        # Nosing k + 1 lies on level k (the floor is level 0, the one the camera is on).
        edges, nosing_levels = [], [levels[floor]]
        for k, (g, keep) in zip(chain, zip(groups, inliers)):
            if keep.sum() < self.min_edge_points:
                break
            t = g[keep] @ side
            lateral = _lateral_range(t)
            if lateral[1] - lateral[0] < 0.1:
                break
            mine = lab == k
            z = p[mine, 2][keep]
            if k > 0:
                nosing_levels.append(Level(*_median_se(z), len(z)))
            at = edge_xy[mine] @ travel
            if k == 0 and not _level_edge(t, z, at[keep]):
                break
            # Holes in a tread make jumps too, landing on the tread again short of its
            # edge, and pull the line's window nearer: the edge is where the jumps land a
            # step or more below, from that window to 0.3 m beyond it.
            lo, hi = at[keep].min(), at[keep].max()
            drops = ((p[mine, 2] - beyond_z[mine] >= self.min_rise_m)
                     & (at >= lo - 0.05) & (at <= hi + 0.3))
            if k > 0 and drops.sum() < self.min_edge_points:
                # A nosing is where the surface drops by a rise or more: jumps onto the
                # same lower level farther on (past a single step, the lower floor's own
                # grazing rows) are none.
                break
            on = drops if drops.sum() >= self.min_edge_points else keep
            edges.append(Edge(*_median_se(at[on]), lateral, int(keep.sum())))
        if not edges:
            return None

        def regular(edges: list[Edge]) -> tuple[int, int | None]:
            # The regular part of a flight of nosings: plausible runs (flying pixels just
            # behind a lone drop-off make a false second nosing), each within 35 % of the
            # first, or a landing (_regular_prefix).
            return _regular_prefix([e.distance_m for e in edges], 0.5 * self.min_run_m,
                                   self.max_run_m, 0.35, self.max_landing_m)

        def followed(edges: list[Edge], nosing_levels: list[Level]) -> dict:
            return self._extend(floor_grid, {
                "hypothesis": hypothesis, "direction": "down", "travel": travel,
                "edges": edges, "levels": nosing_levels,
                "level_k": list(range(len(nosing_levels)))}, range_sigma)

        def flight(edges: list[Edge], nosing_levels: list[Level]) -> dict | None:
            # Keep the regular part of the flight.
            n, _ = regular(edges)
            past = None
            if (2 <= n == len(edges) - 1 and edges[n].points >= self.min_extension_points
                    and self.max_run_m < edges[n].distance_m - edges[n - 1].distance_m
                    <= self.max_landing_m):
                # The last nosing, well seen, a landing on: the flight goes on past it
                # where it is followed on from there and counts more steps so than
                # without it (a landing's far end alone, or one a turned leg starts
                # from, is no more of this flight).
                past = followed(edges, nosing_levels)
                if len(past["edges"]) == len(edges):
                    past = None
            edges, nosing_levels = edges[:n], nosing_levels[:n]
            if len(edges) == 1 and side_set_aside:
                return None
            if len(edges) == 1:
                # One nosing: its rise is the drop its jumps land on, where they agree on
                # one within a step's range (landings far beyond scatter with noise and
                # tilt); else the best-populated level a step below, where the points
                # show one.
                landings = floor_z - beyond_z[lab == 0]
                all_drops = landings[inliers[0]]
                # Far off, grazing dropouts fray the floor's end: where few of the line's
                # own jumps land below it, every jump off the floor's edge speaks.
                if (all_drops >= self.min_rise_m).sum() < 2 * self.min_edge_points:
                    all_drops = landings
                all_drops = all_drops[np.isfinite(all_drops)]
                deep_drop = all_drops > self.max_rise_m
                drop = all_drops[(all_drops >= self.min_rise_m) & ~deep_drop]
                rise = _densest(drop, 0.03) if len(drop) >= self.min_edge_points else np.nan
                near = np.abs(drop - rise) <= 0.03
                below = [lev for lev in levels
                         if self.min_rise_m <= floor_z - lev.height_m <= self.max_rise_m]
                # Flying pixels in the jump scatter between the floor and what lies beyond:
                # a few of them can agree on a step-like drop by chance, so the step wins
                # only where it holds at least half as many points as the deep drop.
                if (np.isfinite(rise) and near.sum() >= self.min_edge_points
                        and 2 * near.sum() >= deep_drop.sum()):
                    # Landings beyond are few and far: at least 1.5 cm of honest
                    # uncertainty.
                    nosing_levels = [*nosing_levels, Level(
                        floor_z - rise, max(0.015, _median_se(drop[near])[1]),
                        int(near.sum()))]
                elif deep_drop.sum() >= max(self.min_edge_points, len(drop)):
                    # Seen from afar, the rays over the edge miss the lower treads and land
                    # far below (the flight's foot, a wall): a drop-off deeper than a step,
                    # whose rise this frame cannot tell.
                    return {"hypothesis": hypothesis, "direction": "down", "travel": travel,
                            "edges": edges, "levels": nosing_levels, "level_k": [0],
                            "drop_at_least_m": float(np.percentile(all_drops[deep_drop],
                                                                   10))}
                elif below:
                    nosing_levels = [*nosing_levels, max(below, key=lambda lev: lev.count)]
                else:
                    return None
            model = self._turned_leg_down(followed(edges, nosing_levels), floor_grid,
                                          sideways, floor_z, range_sigma)
            if past is not None and len(past["edges"]) > _steps_counted(model):
                return past
            return model

        # Nosings beyond the first seen in fewer points than the flight is followed by
        # (_extend) are often something else (a landing's far end, a turned flight): the
        # flight up to them is the hypothesis, the whole one its fallback where that
        # makes no plausible report.
        strong = next((i for i, e in enumerate(edges)
                       if i > 0 and e.points < self.min_extension_points), len(edges))
        whole = flight(edges, nosing_levels)
        if strong == len(edges):
            return whole
        first = flight(edges[:strong], nosing_levels[:strong])
        if first is None or whole is None:
            return first or whole
        n, landing = regular(whole["edges"])
        if landing is not None and landing + 1 < strong and n == len(whole["edges"]):
            # Past a landing, a well-seen nosing and the run of those before it again:
            # the weak nosings beyond it are the flight's.
            return {**whole, "fallback": first}
        return {**first, "fallback": whole}

    def _riser_flights(self, pts: np.ndarray, steep: np.ndarray,
                       floor: Level, range_sigma) -> list[dict]:
        """Ascending stairs from their risers alone: far away or from a low camera, treads
        above eye height are unseen and those below are slivers, but riser k fills the
        height band [k R, (k + 1) R] above the floor at one distance, s_0 + k T. For each
        candidate R the non-flat points (``steep``, of the (h, w, 3) grid ``pts``) are cut
        into such bands (their outer 15 % left out: nosings and treads lie there); the R
        whose bands each pile up at one distance, one run further per band, from the
        floor up, wins. Points pile up along the travel direction found by the Hough
        search over 8 cm height slices, refitted to the risers found; points in floor
        cells spanning more than ``TALL_SPAN_M`` (walls, posts, people) are left out.
        ``range_sigma``: the sensor's range noise (m) at a z-depth (m).
        The flight is then followed over ``pts`` (:meth:`_extend`). Returns the flights
        found (three risers or more, or two far off): along the slices' heading and, far
        off, along the searched heading (:meth:`_searched_heading`; four risers or more)."""
        p = np.compress(steep.ravel(), pts.reshape(-1, 3), axis=0)
        dz = p[:, 2] - floor.height_m
        p = np.compress((dz > 0.02) & (dz < 16 * self.max_rise_m), p, axis=0)  # NaN: False
        if len(p) > 8000:  # plenty for the band statistics; keeps this stage cheap
            p = p[np.linspace(0, len(p) - 1, 8000).astype(np.intp)]
        # One point per 3 cm voxel: near things (a post, a wall beside the camera) have
        # many more pixels per square metre than the far risers; surface counts, not pixels.
        p = voxel_downsample(p, 0.03).astype(float)
        # Walls (behind the flight, beside it), posts and people stand many rises tall
        # where a riser stands one: left out, they neither mislead the heading nor weigh
        # against the risers' bands.
        p = p[~_tall_columns(p, TALL_CELL_M, TALL_SPAN_M)]
        if len(p) < 20 * self.min_edge_points:
            return []
        dz = p[:, 2] - floor.height_m
        range_m = float(np.median(np.hypot(p[:, 0], p[:, 1])))
        tol = self._band_tolerance_m(range_m, range_sigma)
        q, slices = p[::2, :2], np.floor(dz[::2] / 0.08).astype(np.intp)  # half for the heading
        groups = [q[slices == i] for i in np.unique(slices)]
        # Risers face the camera: within 50 deg of the bearing of the points (side walls
        # and railings, seen edge-on, are not); within the heading limit.
        bearing = float(np.degrees(np.arctan2(np.median(q[:, 1]), np.median(q[:, 0]))))
        lo = max(-self.max_heading_deg, bearing - 50.0)
        hi = min(self.max_heading_deg, bearing + 50.0)
        if lo >= hi:
            return []
        lines = _edge_lines([g for g in groups if len(g) >= self.min_edge_points],
                            window_m=tol, angles_deg=(lo, hi))
        if lines is None:
            return []
        travel = lines[0] if lines[0][0] > 0 else -lines[0]
        # Risers alone are weaker evidence than levels: kerb-low rises are not searched.
        rises = np.arange(self.search_run_min_rise_m, self.max_rise_m + 1e-9, 0.01)
        best = self._best_riser_bands(rises, dz, p[:, :2] @ travel, tol)
        flights = [self._risers_along(pts, steep, floor, p, dz, tol, travel, best, range_sigma)]
        if best is not None and range_m >= RISER_HEADING_SEARCH_M:
            # Far off, the slices' lines miss the heading by up to 20 deg (each riser a
            # short, noisy streak): where their bands chain risers at all, the heading
            # whose bands make the best flight is followed too.
            searched = self._searched_heading(rises, dz, p[:, :2], tol, _heading_deg(travel),
                                              best)
            other = None if searched is None else self._risers_along(pts, steep, floor, p, dz,
                                                                     tol, *searched, range_sigma)
            if other is not None and len(other["edges"]) >= RISER_SEARCHED_MIN_STEPS:
                flights.append(other)
        return [m for m in flights if m is not None]

    def _searched_heading(self, rises: np.ndarray, dz: np.ndarray, xy: np.ndarray, tol: float,
                          heading_deg: float, best) -> tuple[np.ndarray, tuple] | None:
        """The travel direction within ``RISER_HEADING_SPAN_DEG`` of ``heading_deg`` (in
        ``RISER_HEADING_COARSE_DEG`` steps, then ``RISER_HEADING_FINE_DEG`` about the best)
        whose bands (:meth:`_best_riser_bands` of ``rises`` over the floor-frame (N, 2)
        points ``xy``, heights ``dz``) score above ``best``'s: (unit travel, its bands), or
        None where no other heading does."""
        found, centre = None, 0
        for reach, step in ((RISER_HEADING_SPAN_DEG, RISER_HEADING_COARSE_DEG),
                            (RISER_HEADING_COARSE_DEG - RISER_HEADING_FINE_DEG,
                             RISER_HEADING_FINE_DEG)):
            for offset in range(centre - reach, centre + reach + 1, step):
                if offset in (0, centre) or abs(offset) > RISER_HEADING_SPAN_DEG:
                    continue
                travel = _turned(np.array([1.0, 0.0]), heading_deg + offset)
                bands = self._best_riser_bands(rises, dz, xy @ travel, tol, best[0])
                if bands is not None and bands[0] > best[0]:
                    found, best, best_offset = (travel, bands), bands, offset
            if found is not None:
                centre = best_offset
        return found

    def _risers_along(self, pts: np.ndarray, steep: np.ndarray, floor: Level, p: np.ndarray,
                      dz: np.ndarray, tol: float, travel: np.ndarray, best, range_sigma
                      ) -> dict | None:
        """The flight of :meth:`_riser_flights` along the floor-frame unit ``travel``, from
        the (M, 3) riser candidates ``p`` (heights ``dz`` above ``floor``, band tolerance
        ``tol``) and the bands' best coarse rise there (``best``, of
        :meth:`_best_riser_bands`, or None): the rise refined, the heading refitted to the
        risers, the risers followed; None without three edges (two far off: see
        ``two_riser_min_distance_m``)."""
        s = p[:, :2] @ travel

        def finer(best, s: np.ndarray):
            """The best of the rises 2.5 mm apart around ``best``'s (distances ``s``)."""
            if best is None:
                return None
            fine = np.arange(best[1] - 0.0075, best[1] + 0.0076, 0.0025)
            return self._best_riser_bands(fine[(fine >= self.search_run_min_rise_m)
                                               & (fine <= self.max_rise_m)], dz, s, tol)

        best = finer(best, s)
        if best is None:
            return None
        # The search's heading is coarse (few points per slice, smeared by the range
        # noise): refitted to the risers found, one line each, then their bands again.
        _, rise, n, modes = best
        risers = [p[_in_riser_band(dz, k, rise) & (np.abs(s - mode) <= 1.5 * tol), :2]
                  for k, mode in enumerate(modes)]
        heading = _heading_deg(travel)
        lines = _edge_lines([g for g in risers if len(g) >= self.min_edge_points],
                            window_m=tol, angles_deg=(heading - 10.0, heading + 10.0))
        if lines is not None:
            travel = lines[0] if lines[0][0] > 0 else -lines[0]
            s = p[:, :2] @ travel
            best = finer(best, s)
            if best is None:
                return None
            _, rise, n, modes = best
        share = _riser_steep_share(pts, steep, floor.height_m, travel, rise, modes, tol)
        if share is None or share < MIN_RISER_STEEP_SHARE:
            return None
        side = np.array([-travel[1], travel[0]])
        t = p[:, :2] @ side
        edges, levels = [], [floor]
        # Riser by riser while each is well seen and its top (the next tread's height:
        # the highest of its points below the next riser's distance) lies one regular rise
        # above the last; the last riser's top is not known.
        for k, mode in enumerate(modes):
            at = np.abs(s - mode) <= tol
            on = at & _in_riser_band(dz, k, rise)
            if on.sum() < 2 * self.min_edge_points:
                break
            edges.append(Edge(*_median_se(s[on]), _lateral_range(t[on]), int(on.sum())))
            if k + 1 == n:
                break
            top = dz[at & (s < 0.5 * (mode + modes[k + 1]))
                     & (dz > (k + 0.5) * rise) & (dz < (k + 1.3) * rise)]
            if len(top) < self.min_edge_points:
                break
            height = _quantiles(top, (0.95,))[0]
            if abs(height - (levels[-1].height_m - floor.height_m) - rise) > 0.35 * rise:
                break
            levels.append(Level(floor.height_m + height,
                                max(0.005, float(np.std(top)) / np.sqrt(len(top))), len(top)))
        # The risers' own distances must keep the regular run the bands were chained by.
        n, _ = _regular_prefix([e.distance_m for e in edges], self.min_run_m, self.max_run_m,
                               0.35)
        # Two risers chained are a flight where they lie far (nearer, a flight's treads
        # show as levels, and two risers alone are a spiral's fanned risers; _report
        # judges two alone more strictly).
        if n < 2 or (n == 2 and edges[0].distance_m < self.two_riser_min_distance_m):
            return None
        edges, levels = edges[:n], levels[:n]
        return self._extend(pts, {"hypothesis": "risers", "direction": "up",
                                  "travel": travel, "edges": edges, "levels": levels,
                                  "level_k": list(range(len(levels)))}, range_sigma)

    def _band_tolerance_m(self, range_m: float, range_sigma) -> float:
        """How far (m) points of one riser or line spread along the travel direction at
        ``range_m``: the sensor's noise there (``range_sigma``: m at a z-depth), row-averaged."""
        sigma = float(range_sigma(np.float64(range_m)))
        return max(0.03, 2.0 * sigma / np.sqrt(self.smooth_px))

    def _best_riser_bands(self, rises: np.ndarray, dz: np.ndarray, s: np.ndarray, tol: float,
                          beat: float = -np.inf):
        """Of the candidate ``rises``, the one whose height bands (``dz``: heights above
        the floor, ``s``: distances along the travel direction, (N,) each) make the best
        flight of risers (:meth:`_riser_chain`): (score, rise, risers, their distances), or
        None without three risers whose points outnumber ``RISER_OUTLIER_SHARE`` of the
        bands' other points. Rises that cannot score above ``beat`` are not tried."""
        if not len(rises):
            return None
        bin_m = tol / 2.0
        s_bin = np.floor((s - s.min()) / bin_m).astype(np.intp)
        nb = int(s_bin.max()) + 3
        # Every rise's (band, distance bin) counts at once: (rises, bands, bins), each
        # rise's bands up to its highest (the rows above it are empty).
        ratio = dz[None, :] / rises[:, None]
        band = np.floor(ratio).astype(np.intp)
        frac = ratio - band
        core = (frac > RISER_CORE[0]) & (frac < RISER_CORE[1])
        bands = band.max(axis=1) + 1
        n_bands = int(bands.max())
        rows, cols = np.nonzero(core)
        hists = np.bincount((rows * n_bands + band[rows, cols]) * nb + s_bin[cols],
                            minlength=len(rises) * n_bands * nb).reshape(
            len(rises), n_bands, nb)
        windows = hists[..., :-2] + hists[..., 1:-1] + hists[..., 2:]  # +-1.5 bins: +-0.75 tol
        # A riser fills its own band only; a wall at that distance fills the next too.
        riser_likes = windows.copy()
        riser_likes[:, :-1] -= windows[:, 1:]
        np.maximum(riser_likes, 0, out=riser_likes)
        totals = hists.sum(axis=2)
        # No chain of a rise scores above the best prefix (of three bands or more) of its
        # bands' best windows against the rest (see the score below): rises are tried from
        # the highest such bound down, until it falls below the best score found.
        gains = 1.5 * windows.max(axis=2) - 0.5 * totals
        gains[np.arange(n_bands)[None, :] >= bands[:, None]] = 0.0
        bounds = np.where(bands >= 3, np.cumsum(gains, axis=1)[:, 2:].max(axis=1, initial=-np.inf),
                          -np.inf)
        best, best_index = None, -1
        for i in np.argsort(-bounds, kind="stable").tolist():
            if bounds[i] <= beat or (best is not None and bounds[i] < best[0]):
                break
            rise, window, total = rises[i], windows[i], totals[i]
            chain = self._riser_chain(riser_likes[i, :bands[i]], bin_m, tol)
            n = len(chain)
            inliers = window[np.arange(n), chain]
            outliers = total[:n] - inliers
            # Most points of the bands pile up at their risers (a slope or a wall spreads
            # them): the rise with most such points wins. Far off, the range noise and the
            # floor's noise in the lowest band spread a real flight's bands too: a flight
            # needs only outnumber a share of what lies off its risers (the steep share
            # tells slopes apart, see _riser_flights).
            score = float(np.sum(inliers - 0.5 * outliers))
            plausible = float(np.sum(inliers - RISER_OUTLIER_SHARE * outliers)) > 0
            # (Of equal scores the first rise wins, as in their order.)
            if n >= 3 and plausible and (best is None or score > best[0]
                                         or (score == best[0] and i < best_index)):
                best, best_index = (score, float(rise), n,
                                    s.min() + (np.array(chain) + 1.5) * bin_m), i
        return best

    def _riser_chain(self, window: np.ndarray, bin_m: float, tol: float) -> list[int]:
        """The flight through height bands, from the floor up: for each band, the distance
        bin (``window``: (bands, bins) riser evidence, the points within a riser's width
        of each bin less those of the band above, bins ``bin_m`` apart) with most points
        among those one plausible run beyond the band before, and after the first run
        within 35 % (plus ``tol``) of it; until a band has fewer than ``min_edge_points``
        there. The strongest three starts in the floor's band and, for each, the strongest
        three second risers are tried (a wall or a post can outnumber the first riser or
        the second); the chain with most risers, then most points, wins. Returns its
        bins."""
        def peaks(row: np.ndarray, offset: int = 0) -> list[int]:
            """The strongest three local maxima of ``row`` (zero beyond its ends) with
            enough points, as bins. (Few bins have enough points: they are tested one by
            one.)"""
            values = row.tolist()
            last = len(values) - 1
            top = [i for i in np.flatnonzero(row >= self.min_edge_points).tolist()
                   if (i == 0 or values[i] >= values[i - 1])
                   and (i == last or values[i] >= values[i + 1])]
            top.sort(key=lambda i: -values[i])  # stable: the nearer of equals first
            return [offset + i for i in top[:3]]

        def within(lo: float, hi: float) -> tuple[int, int]:
            return int(np.ceil(lo)), min(int(np.floor(hi)), window.shape[1] - 1)

        best: list[int] = []
        best_count = -1
        for start in peaks(window[0]):
            lo, hi = within(start + self.min_run_m / bin_m, start + self.max_run_m / bin_m)
            seconds = (peaks(window[1, lo:hi + 1], lo) if len(window) > 1 and lo <= hi
                       else [])
            for chain in [[start, b] for b in seconds] or [[start]]:
                while len(chain) >= 2 and len(chain) < len(window):
                    prev, run = chain[-1], chain[1] - chain[0]
                    slack = 0.35 * run + tol / bin_m
                    lo, hi = within(max(prev + self.min_run_m / bin_m, prev + run - slack),
                                    min(prev + self.max_run_m / bin_m, prev + run + slack))
                    if lo > hi:
                        break
                    row = window[len(chain), lo:hi + 1]
                    if row.max() < self.min_edge_points:
                        break
                    chain.append(lo + int(np.argmax(row)))
                count = sum(int(window[k, c]) for k, c in enumerate(chain))
                if len(chain) > len(best) or (len(chain) == len(best) and count > best_count):
                    best, best_count = chain, count
        return best

    def _turned_leg(self, model: dict, floor_grid: np.ndarray, groups: list[np.ndarray],
                    first: int, range_sigma) -> dict:
        """A flight's second leg, turned about a landing (L-shaped flights), from the
        (M, 2) floor-frame points of each of its candidate edges in order (the first one
        step number ``first`` past the floor) beyond the first leg's last edge: the edges
        are parallel lines crossing the first leg's at 70-110 deg (direction from the
        first three), one run apart (:meth:`_comb_edges`); at least two at regular runs,
        else ``model`` unchanged; then followed on over ``floor_grid`` (:meth:`_extend`).
        Adds ``"turned"``: the leg's travel direction, its edges (distances along it) and
        ``first``."""
        # The landing lies beyond the first leg's last edge: so does the second leg.
        last = model["edges"][-1].distance_m - 0.1
        groups = list(itertools.takewhile(lambda g: len(g) >= self.min_extension_points,
                                          (g[g @ model["travel"] > last] for g in groups)))
        if len(groups) < 2:
            return model
        heading = _heading_deg(model["travel"])
        # The direction from the first three (beyond the leg, the floor at its foot makes
        # many more drops and would outvote it), 400 points each at most (evenly strided:
        # plenty for a direction, and cheap).
        lines = _edge_lines([g[::max(1, -(-len(g) // 400))] for g in groups[:3]],
                            angles_deg=(heading + 70.0, heading + 110.0))
        if lines is None:
            return model
        travel = lines[0]
        # One edge per group, one run apart: T the first leg's run where it has one (one
        # staircase), else any plausible run.
        runs = np.diff([e.distance_m for e in model["edges"]])
        runs = runs[(runs >= self.min_run_m) & (runs <= self.max_run_m)]
        travel, edges = self._comb_edges(groups, travel, [float(np.mean(runs))] if len(runs)
                                         else list(np.arange(self.min_run_m,
                                                             self.max_run_m + 1e-9, 0.02)))
        n, _ = _regular_prefix([e.distance_m for e in edges], self.min_run_m, self.max_run_m,
                               0.35)
        if n < 2:
            return model
        # Followed on like the first leg (_extend): its levels as if it began at the floor
        # of step ``first`` (ascending: the tread before it; descending: the level the
        # first nosing lies on).
        rise = _model_rise(model)
        up = model["direction"] == "up"
        start = model["levels"][0].height_m + (first - 1 if up else -first) * rise
        leg = self._extend(floor_grid, {
            "direction": model["direction"], "travel": travel, "edges": edges[:n],
            "levels": [replace(model["levels"][0], height_m=start),
                       replace(model["levels"][0], height_m=start + (n if up else -n) * rise)],
            "level_k": [0, n]}, range_sigma)
        return {**model, "turned": {"travel": travel, "edges": leg["edges"], "first": first}}

    def _comb_edges(self, groups: list[np.ndarray], travel: np.ndarray,
                    runs: list[float]) -> tuple[np.ndarray, list[Edge]]:
        """Edges of the (M, 2) point ``groups``, one per group along ``travel``, one of the
        candidate ``runs`` apart (:func:`_best_comb`; the travel direction flipped where
        the comb goes down), each seen in ``min_extension_points`` along 0.1 m and twice
        as many as half a run to either side (a line, not a surface full of drops such as
        the floor at a leg's foot); the edges up to the first that fails."""
        s_groups = [g @ travel for g in groups]
        comb = _best_comb(s_groups, runs, 0.04, self.min_extension_points)
        if comb is None:
            return travel, []
        s0, run = comb
        if run < 0:
            travel, run, s0 = -travel, -run, -s0  # the leg goes on away from its first edge
            s_groups = [-x for x in s_groups]
        side = np.array([-travel[1], travel[0]])
        edges = []
        for j, (group, s) in enumerate(zip(groups, s_groups)):
            # The tooth centred on its points, by up to 2 cm: the comb is on a 1 cm grid,
            # its run common to all teeth.
            at = tooth = s0 + j * run
            for _ in range(2):
                near = s[np.abs(s - at) <= 0.04]
                if len(near):
                    at = float(np.clip(_median(near), tooth - 0.02, tooth + 0.02))
            keep = np.abs(s - at) <= 0.04
            beside = max(np.count_nonzero(np.abs(s - (at + d)) <= 0.04)
                         for d in (-0.5 * run, 0.5 * run))
            if keep.sum() < max(self.min_extension_points, 2 * beside):
                break
            lateral = _lateral_range(group[keep] @ side)
            if lateral[1] - lateral[0] < 0.1:
                break
            edges.append(Edge(*_median_se(s[keep]), lateral, int(keep.sum())))
        return travel, edges

    def _turned_leg_down(self, model: dict, floor_grid: np.ndarray, sideways,
                         floor_z: float, range_sigma) -> dict:
        """:meth:`_turned_leg` of a descending flight: the second leg's nosings run away
        from the camera, along the image columns, and show as drops along the image rows
        (``sideways()``: (N, 3) their near sides, :func:`_sideways_drops`). Each nosing
        is the drops from within max(2 cm, 15 % of R) of one rise below the one before,
        the first one rise below the first leg's last (``floor_z``: the floor's height
        relative to the camera; one unseen nosing allowed before the first)."""
        rise = _model_rise(model)
        if rise is None:
            return model
        near = sideways()
        depth = floor_z - near[:, 2]
        tol = max(0.02, 0.15 * rise)
        first = len(model["edges"])
        groups, teeth = [], []
        expected = first * rise
        for k in range(first, first + 24):
            group = np.abs(depth - expected) <= tol
            if group.sum() >= self.min_extension_points:
                groups.append(near[group, :2])
                teeth.append(k)
                expected = _median(depth[group])  # no drift of R's error
            elif groups or k > first:
                break
            expected += rise
        if len(groups) < 2:
            return model
        return self._turned_leg(model, floor_grid, groups, teeth[0], range_sigma)

    def _turned_leg_up(self, model: dict, pts: np.ndarray, level_of: np.ndarray,
                       levels: list[Level], vertical_pts: np.ndarray, range_sigma) -> dict:
        """:meth:`_turned_leg` of an ascending flight, from its treads where they are seen
        (:meth:`_turned_treads`), else from its risers: above eye height the treads are
        unseen and the risers, facing sideways, show; riser k + 1 fills the height band
        [k R, (k + 1) R] above the floor (its outer 15 % left out: nosings and treads lie
        there), from the first leg's landing on (``vertical_pts``: (N, 3) the riser
        candidates of the grid ``pts``)."""
        rise = _model_rise(model)
        if rise is None:
            return model
        first = len(model["edges"])
        groups = self._turned_treads(model, rise, pts, level_of, levels)
        turned = (self._turned_leg(model, pts, groups, first + 1, range_sigma)
                  if len(groups) >= 2 else model)
        if "turned" in turned:
            return turned
        dz = vertical_pts[:, 2] - model["levels"][0].height_m
        # Of the points beyond the first leg (where the second one lies, _turned_leg),
        # walls beside it (and posts, people) stand many rises tall, where a riser stands
        # one; facing sideways like the turned risers, they are left out.
        beyond = ((dz > (first - 1) * rise) & (dz < (first + 25) * rise)
                  & (vertical_pts[:, :2] @ model["travel"].astype(np.float32)
                     > model["edges"][-1].distance_m - 0.1))
        vertical_pts, dz = np.compress(beyond, vertical_pts, axis=0), np.compress(beyond, dz)
        short = ~_tall_columns(vertical_pts, TALL_CELL_M, TALL_SPAN_M)
        vertical_pts, dz = np.compress(short, vertical_pts, axis=0), np.compress(short, dz)
        groups = []
        for k in range(first, first + 24):
            group = np.compress(_in_riser_band(dz, k, rise), vertical_pts[:, :2],
                                axis=0).astype(float)
            if len(group) < self.min_extension_points:
                break
            groups.append(group)
        return (self._turned_leg(model, pts, groups, first + 1, range_sigma) if len(groups) >= 2
                else model)

    def _turned_treads(self, model: dict, rise: float, pts: np.ndarray, level_of: np.ndarray,
                       levels: list[Level]) -> list[np.ndarray]:
        """The (M, 2) edge points of an ascending flight's turned second leg from its treads:
        strips along the image columns, so its edges show where one level runs into the
        next one up walking along the image rows (either way; ``level_of``: the (h, w)
        level index of the grid ``pts``, -1 for none). The treads are the levels each
        within max(2.5 cm, 15 % of ``rise``) of one rise above the one before, from the
        first leg's landing on; edge k + 1 is the end of tread k where tread k + 1
        begins. Empty without three such treads."""
        tol = max(0.025, 0.15 * rise)
        heights = np.array([lev.height_m for lev in levels])
        tread = []  # level index of each tread from the landing up
        expected = model["levels"][0].height_m + len(model["edges"]) * rise
        for _ in range(24):
            near = np.flatnonzero(np.abs(heights - expected) <= tol)
            if not len(near):
                break
            tread.append(int(near[np.argmax([levels[j].count for j in near])]))
            expected = heights[tread[-1]] + rise  # one rise above the last (no drift)
        if len(tread) < 3:
            return []
        w = level_of.shape[1]
        walks = [_column_transitions(grid.T) for grid in (level_of, level_of[:, ::-1])]
        groups = []
        for a, b in itertools.pairwise(tread):
            xy = []
            for flipped, pairs in enumerate(walks):
                sel = (pairs[:, 2] == a) & (pairs[:, 3] == b)
                cols = w - 1 - pairs[sel, 0] if flipped else pairs[sel, 0]
                xy.append(pts[pairs[sel, 1], cols, :2].astype(float))
            group = np.concatenate(xy)
            if len(group) < self.min_extension_points:
                break
            groups.append(group)
        return groups

    def _extend(self, floor_grid: np.ndarray, model: dict, range_sigma) -> dict:
        """Follow the fitted flight beyond its last level-to-level edge: predict the next
        edge one run further and accept it where the points confirm it. Ascending, the
        riser band between the last level and one rise above (steps above eye height
        show risers only), each band starting where the riser before it was measured to
        end; descending, the visible strip of the last tread, whose far end is the next
        nosing; either in ``min_followed_points`` grid points (far off and down a flight,
        a step shows in few; the bands' own tests and, descending, the drop beyond each
        strip keep walls and the floor at the foot out). The run comes from the edges
        found, or for a single ascending edge from the riser band that best fits one.
        ``floor_grid``: the frame's (h, w, 3) floor-frame grid, NaN where invalid (NaN
        compares False: those points drop out); ``range_sigma``: the sensor's range
        noise (m) at a z-depth (m). A riser running out of the top of the image (over
        ``image_top_share`` of its points in the grid's top two rows) is not counted:
        its top, the step's nosing, is unseen."""
        edges: list[Edge] = model["edges"]
        up = model["direction"] == "up"
        rise = _model_rise(model)
        if rise is None or (len(edges) < 2 and not up):
            return model
        if len(edges) < 2 and rise < self.single_step_min_rise_m:
            return model  # an edge no hazard alone (a kerb) is not followed on guesswork
        travel = model["travel"]
        side = np.array([-travel[1], travel[0]])
        p = floor_grid.reshape(-1, 3)
        t = p[:, :2] @ side.astype(np.float32)
        # The middle of the flight's width: side walls and railings stay out.
        lat_lo = min(e.lateral_m[0] for e in edges)
        lat_hi = max(e.lateral_m[1] for e in edges)
        lat_lo, lat_hi = lat_lo + 0.1 * (lat_hi - lat_lo), lat_hi - 0.1 * (lat_hi - lat_lo)
        s = p[:, :2] @ travel.astype(np.float32)
        # Only points beyond the last edge can show the next one.
        keep = (t >= lat_lo) & (t <= lat_hi) & (s >= edges[-1].distance_m)
        # (np.compress: several times faster than boolean indexing on a whole grid.)
        s, t, z = (np.compress(keep, a) for a in (s, t, p[:, 2]))
        order = np.argsort(s)
        s, t, z = s[order], t[order], z[order]
        if up:
            # Row-major grid: the kept points of the top two rows come first.
            at_top = (np.arange(len(order))
                      < np.count_nonzero(keep[:2 * floor_grid.shape[1]]))[order]
        level = model["levels"][0].height_m + (rise if up else -rise) * len(edges)

        def in_riser_band(zs: np.ndarray) -> np.ndarray:
            """Heights within the middle of the next riser above the current ``level``."""
            return (zs > level + 0.2 * rise) & (zs < level + 0.8 * rise)

        if len(edges) >= 2:
            # A landing (a longer run) is not a tread.
            runs = np.diff([e.distance_m for e in edges])
            treads = runs[runs <= self.max_run_m]
            if not len(treads):
                return model  # no tread to step on by (the report rejects such a run)
            run = float(treads.mean())
            landing_crossed = len(treads) < len(runs)  # one landing at most
        else:
            landing_crossed = False
            # One edge: the run whose riser band (one rise up, one run on) holds most
            # points, within building norms; far flights often show a single level.
            last = edges[0].distance_m
            runs = np.arange(self.min_run_m + 0.05, self.max_run_m - 0.1 + 1e-9, 0.01)
            sr = s[in_riser_band(z)]
            counts = [np.count_nonzero(np.abs(sr - (last + r)) < 0.15 * r) for r in runs]
            if max(counts) < self.min_extension_points:
                return model
            run = float(runs[int(np.argmax(counts))])

        def edge_near(predicted: float, last: float) -> Edge | None:
            """The next edge where the points confirm one near ``predicted``, or None."""
            # Points sorted by s: the band of s to look in is one slice.
            # Descending, the strip must end near the prediction: a floor at the foot of
            # the flight goes on past it.
            lo, hi = ((predicted - 0.35 * run, predicted + 0.35 * run) if up
                      else (last + 0.02, predicted + 0.6 * run))
            i, j = np.searchsorted(s, [lo, hi])
            sb, tb, zb = s[i:j], t[i:j], z[i:j]
            box = in_riser_band(zb) if up else np.abs(zb - level) < max(0.03, 0.25 * rise)
            count = int(box.sum())
            open_riser = up and count < self.min_followed_points
            if open_riser:
                # Open risers: air between the treads. The next tread begins at the edge
                # (its top, or seen from below its slab's front and underside).
                box = (zb > level + 0.65 * rise) & (zb < level + 1.15 * rise)
                count = int(box.sum())
            if count < self.min_followed_points:
                return None
            if up and np.count_nonzero(at_top[i:j][box]) > self.image_top_share * count:
                return None  # the riser runs out of the image: its nosing is unseen
            median, se = _median_se(sb[box])
            if up:
                # A riser ends one rise up; a wall or a door at its distance goes on. Far
                # off, range noise spreads the next riser, one run on, into this one's
                # distance too: the band above is a wall's only where its points, taken
                # from half a run before to one and a half beyond, centre nearer this
                # riser than the next.
                k0, k1 = np.searchsorted(s, [median - 0.5 * run, median + 1.5 * run])
                za, sa = z[k0:k1], s[k0:k1]
                above = (za > level + 1.2 * rise) & (za < level + 1.8 * rise)
                near = np.abs(sa - median) < 0.25 * run
                if (np.count_nonzero(above & near) > 0.3 * count
                        and _median(sa[above]) < median + 0.5 * run):
                    return None
            found = (_quantiles(sb[box], (0.1,))[0] if open_riser else median if up
                     else _quantiles(sb[box], (0.95,))[0])
            lateral = _lateral_range(tb[box])
            # A strip's far end (its points' 95th percentile) lies beyond its nosing by
            # as much as the range noise spreads the points (3-4 cm at 3-4 m, the slivers
            # down a flight are narrower): within that of the prediction too. A riser's
            # median has no such offset.
            slack = 0.0 if up else self._band_tolerance_m(found, range_sigma)
            if abs(found - predicted) > 0.3 * run + slack or lateral[1] - lateral[0] < 0.1:
                return None
            if not up:
                # A nosing drops onto what lies a rise or more lower: where points within
                # a run beyond it show, but hardly any that low, the strip was the floor
                # at the flight's foot, ending at a wall or a far edge of its own.
                k0, k1 = np.searchsorted(s, [found, found + run])
                lower = np.count_nonzero(z[k0:k1] < level - 0.5 * rise)
                if k1 - k0 >= 2 * self.min_edge_points and lower < self.min_edge_points:
                    return None
            return Edge(found, se, lateral, count)

        def riser_bottom(distance: float) -> float:
            """Where the (closed) riser found at ``distance`` begins, measured: the middle
            of its points' heights (3rd to 97th percentile: the treads below and above it
            lie at its ends) less half a rise, within 0.3 R of ``level``. A rise measured a
            centimetre high or low would otherwise move the bands off the risers by as
            much per step; far flights lose their upper steps so."""
            i, j = np.searchsorted(s, [distance - 0.35 * run, distance + 0.35 * run])
            zr = z[i:j]
            if np.count_nonzero(in_riser_band(zr)) < self.min_extension_points:
                return level  # an open riser: only the treads show
            zr = zr[(zr > level - 0.3 * rise) & (zr < level + 1.3 * rise)]
            bottom, top = _quantiles(zr, (0.03, 0.97))
            return level + float(np.clip(0.5 * (bottom + top) - level - 0.5 * rise,
                                         -0.3 * rise, 0.3 * rise))

        extended = list(edges)
        while len(extended) < 40:
            last = extended[-1].distance_m
            edge = edge_near(last + run, last)
            if edge is None and up and len(extended) >= 2 and not landing_crossed:
                # A landing (longer than any tread): the flight goes on at the nearest
                # riser band within max_landing_m (kept only if a regular run follows).
                i, j = np.searchsorted(s, [last + self.max_run_m, last + self.max_landing_m])
                riser = s[i:j][in_riser_band(z[i:j])]
                ends = np.searchsorted(riser, riser + 0.3 * run) - np.arange(len(riser))
                # The nearest band of riser points that makes an edge (the landing's own
                # range noise can reach into the band short of the riser).
                tried_until = -np.inf
                for k in np.flatnonzero(ends >= self.min_extension_points):
                    if riser[k] < tried_until:
                        continue  # within the band just tried
                    edge = edge_near(float(np.median(riser[k:k + ends[k]])), last)
                    if edge is not None:
                        break
                    tried_until = riser[k] + 0.3 * run
                landing_crossed = edge is not None
            if edge is None:
                break
            extended.append(edge)
            if up:
                level = riser_bottom(edge.distance_m)
            level += rise if up else -rise
        return {**model, "edges": extended}

    def _regular_part(self, model: dict) -> dict:
        """The flight up to its first implausible run (an edge beyond the flight, such as
        the far end of the floor at the bottom, is not a step), with ``model["landing"]``
        the edge index a landing follows (or None)."""
        n, landing = _regular_prefix([e.distance_m for e in model["edges"]],
                                     0.5 * self.min_run_m, self.max_run_m,
                                     max_landing_m=self.max_landing_m)
        if n == len(model["edges"]):
            return {**model, "landing": landing}
        return {**_first_edges(model, n), "landing": landing}

    def _report_or_fallback(self, model: dict, camera_height: float, frame: Frame
                            ) -> StairReport | str:
        """The report of a hypothesis, or of its ``fallback`` where it makes none."""
        report = self._report(model, camera_height, frame)
        if isinstance(report, str) and "fallback" in model:
            return self._report(model["fallback"], camera_height, frame)
        return report

    def _report(self, model: dict, camera_height: float, frame: Frame) -> StairReport | str:
        """The SPEC report of a flight hypothesis, or why it is not a plausible flight."""
        dist = [e.distance_m for e in model["edges"]]
        if model["hypothesis"] == "levels" and len(dist) >= 2 and (
                np.mean(np.abs(np.diff(dist)) < 0.05) >= 0.5
                or np.ptp(dist) < 0.5 * self.min_run_m * (len(dist) - 1)):
            # Levels stacked at one distance: a shelf, or the bands of a striped wall (far
            # off, noise scatters the bands' distances but not as far as a flight's run).
            return "levels stacked at one distance"
        model = self._regular_part(model)
        edges: list[Edge] = model["edges"]
        seen = sum(e.points > 0 for e in edges)
        if seen < len(edges) and seen < self.min_seen_edges_to_fill:
            # A seat or a shelf two "rises" up with one more above passes for a flight
            # whose first tread is unseen.
            return f"{len(edges) - seen} of {len(edges)} edges unseen"
        direction = model["direction"]
        n = len(edges)
        drop = model.get("drop_at_least_m")
        if drop is None:
            fit = self._rise_and_run(model)
            if isinstance(fit, str):
                return fit
            rise, rise_se, rises, run, run_se, runs = fit
        widths = [e.lateral_m[1] - e.lateral_m[0] for e in edges]
        travel = model["travel"]
        heading = _heading_deg(travel)
        if edges[0].distance_m > self.max_distance_m:
            return f"first step {edges[0].distance_m:.1f} m away, beyond {self.max_distance_m} m"
        if abs(heading) > self.max_heading_deg:
            return f"heading {heading:.0f} deg beyond {self.max_heading_deg:.0f} deg"
        if model["hypothesis"] == "risers" and n == 2:
            # (Their rise and run met the building code in _rise_and_run.)
            depression_deg = np.degrees(np.arctan2(camera_height - 2 * rise,
                                                   edges[1].distance_m))
            if depression_deg > self.two_riser_max_depression_deg:
                return (f"two risers alone, seen {depression_deg:.0f} deg below the eye "
                        f"(their treads would show)")
        if direction == "up" and n == 2 and max(widths) < self.min_two_edge_width_m:
            # Stairs are at least 0.6 m wide; two edges seen narrower are a seat and its
            # back, or a box on a box.
            return (f"two edges {max(widths):.2f} m wide, narrower than "
                    f"{self.min_two_edge_width_m} m")
        if n == 1:
            # A drop-off deeper than a step is a hazard by what it lands on, at any range
            # and in few columns.
            hazard = drop is not None or (
                self.single_step_min_rise_m <= rise <= self.single_step_max_rise_m
                and edges[0].distance_m
                <= self.single_step_max_distance_m[0 if direction == "up" else 1])
            if not (hazard and widths[0] >= self.single_step_min_width_m
                    and model.get("edge_jumps", np.inf) >= 2 * self.single_step_min_points
                    and abs(heading) <= self.single_step_max_heading_deg
                    and edges[0].points >= (self.min_edge_points if drop is not None
                                            else self.single_step_min_points)):
                return "a single edge that is no step hazard"
            top = model["levels"][-1]  # -top.height_m: how high the camera stands above it
            if (direction == "up" and top.count < self.single_step_min_level_points
                    and -top.height_m > self.single_step_grazing_m):
                # Seen from well above, what a step leads up to (a landing, a platform, a
                # tread) is a surface of many points; a box's edge, a shelf or a wall's
                # band makes a level of few. Only a camera just above the level (a low one
                # before a flight) sees a real tread as a sliver.
                return (f"a single step up onto a level of {top.count} points, seen from "
                        f"above (under {self.single_step_min_level_points})")
        extra = {"hypothesis": model["hypothesis"]}
        if drop is not None:
            # A drop-off of unknown rise: the edge alone, and how deep the drop is at least.
            # Its seen length is no stair's width: the floor's edge around a stairwell or
            # along a gallery runs on past the flight (metres where the flight is one).
            stairs = StairModel(direction=direction, num_steps=1,
                                first_step=FirstStep(distance_m=float(edges[0].distance_m),
                                                     heading_deg=heading))
            confidence = self._calibrated(_evidence(1, None, None, edges))
            edge_z = [0.0]
            extra["drop_at_least_m"] = round(drop, 3)
            extra["drop_width_m"] = round(float(widths[0]), 3)
        else:
            sign = 1.0 if direction == "up" else -1.0
            steps = [Step(index=i + 1, rise_m=sign * float(rises[i]),
                          run_m=float(runs[i]) if i < len(runs) else None,
                          edge_distance_m=float(edges[i].distance_m)) for i in range(n)]
            stairs = StairModel(
                direction=direction, num_steps=n, riser_height_m=float(rise),
                riser_height_std_m=float(widened_std(
                    rise_se, self.rise_std_scale, self.rise_std_per_m * edges[0].distance_m)),
                tread_depth_m=None if run is None else float(run),
                tread_depth_std_m=None if run_se is None else float(
                    widened_std(run_se, self.run_std_scale, self.run_std_floor_m)),
                width_m=_flight_width_m(widths, direction),
                first_step=FirstStep(distance_m=float(edges[0].distance_m), heading_deg=heading,
                                     rise_m=steps[0].rise_m),
                steps=steps)
            confidence = self._calibrated(_evidence(n, rise, run, edges))
            edge_z = [sign * i * rise for i in range(n)]
        edge_lines = _edge_segments(travel, edges, edge_z)
        winding = model.get("winding")
        if winding is not None and drop is None:
            # Each edge at its own line's distance, its segment along that line; the
            # tread is the walking line's.
            for step, distance in zip(stairs.steps, winding["distances_m"]):
                step.edge_distance_m = distance
            stairs.first_step.distance_m = winding["distances_m"][0]
            # (Out from the axis on the side the edges lie on.)
            edge_lines = [[[float(c) for c in winding["centre_m"]
                            + r * winding["side"] * np.array([-nrm[1], nrm[0]])] + [z]
                           for r in e.lateral_m]
                          for e, nrm, z in zip(edges, winding["normals"], edge_z)]
            extra["winding"] = {"turn_deg_per_step": round(winding["turn_deg"], 1),
                                "axis_floor_m": _rounded(winding["centre_m"])}
        turned = model.get("turned")
        if turned is not None and drop is None:
            # The second leg of an L-shaped flight: its steps count and are listed, the
            # flight's model (rise, run, first step) stays the first leg's.
            legs = turned["edges"]
            runs2 = np.diff([e.distance_m for e in legs])
            stairs.steps.extend(
                Step(index=n + i + 1, rise_m=sign * float(rise),
                     run_m=float(runs2[i]) if i < len(runs2) else None,
                     edge_distance_m=abs(float(e.distance_m))) for i, e in enumerate(legs))
            stairs.num_steps = len(stairs.steps)
            edge_lines += _edge_segments(turned["travel"], legs,
                                         [sign * (turned["first"] + i) * rise
                                          for i in range(len(legs))])
            extra["turned_leg"] = {"steps": len(legs), "heading_deg": round(
                _heading_deg(turned["travel"]), 1)}
        extra["edges_floor_m"] = _rounded(edge_lines)
        return StairReport(label=direction, method=self.name, stairs=stairs,
                           confidence=confidence, source=frame.source or None,
                           frame=frame.index, camera_height_m=float(camera_height), extra=extra)

    def _calibrated(self, evidence: float) -> float:
        """Confidence from the evidence score: Platt scaling, ``sigmoid(scale * evidence +
        offset)``, fitted by ``benchmarks/geometric_calibration.py``."""
        return float(expit(self.confidence_scale * evidence + self.confidence_offset))

    def _rise_and_run(self, model: dict):
        """Rise and run of a flight hypothesis fitted over its levels and edges: (rise, its
        standard error, the rise at each edge, run or None, its standard error, the runs
        between edges), or why they are not a plausible flight: building norms judge rise,
        run and 2R + T, the building code itself (``code_*``) two risers alone."""
        edges: list[Edge] = model["edges"]
        levels: list[Level] = model["levels"]
        n = len(edges)
        ks = np.array(model["level_k"], dtype=float)
        heights = np.array([lev.height_m for lev in levels])
        height_se = np.array([max(lev.height_se_m, 1e-4) for lev in levels])
        if len(levels) < 2:
            return "one level only"
        rise, rise_se = _slope(ks, heights, height_se)
        rise = abs(rise)
        regular = np.all(np.abs(np.abs(heights - heights[0]) - ks * rise)
                         <= 0.35 * rise + 0.02)
        # Each edge's rise where both its levels were seen, else the fitted rise.
        height_at = dict(zip(model["level_k"], heights))
        rises = np.array([abs(height_at[i] - height_at[i - 1])
                          if i in height_at and i - 1 in height_at else rise
                          for i in range(1, n + 1)])
        k = np.arange(n, dtype=float)
        dist = np.array([e.distance_m for e in edges])
        if n >= 2:
            # A landing shifts the edges after it: one more unknown, not a longer run.
            run, run_se = _slope(k, dist, np.array([max(e.distance_se_m, 1e-3)
                                                    for e in edges]),
                                 shift_after=model.get("landing"))
            runs = np.diff(dist)
        else:
            run, run_se, runs = None, None, np.zeros(0)
        # Two risers alone are weaker evidence: the building code itself judges them.
        # Otherwise winders and spiral treads narrow towards their inner side: with three
        # edges or more, runs down to min_winder_run_m.
        if model["hypothesis"] == "risers" and n == 2:
            (rise_lo, rise_hi), min_run = self.code_rise_m, self.code_min_run_m
            lo, hi = self.code_step_rule_m
        else:
            rise_lo, rise_hi = self.min_rise_m, self.max_rise_m
            min_run = self.min_winder_run_m if n >= 3 else self.min_run_m
            lo, hi = self.step_rule_range_m
        if not rise_lo <= rise <= rise_hi:
            return f"rise {rise:.3f} m outside {rise_lo}-{rise_hi} m"
        if not regular:
            return "irregular rises"
        if n >= 2 and not (min_run <= run <= self.max_run_m
                           and np.all(runs > 0.5 * self.min_run_m)):
            return f"run {run:.3f} m implausible or irregular"
        if n >= 2 and not lo <= 2 * rise + run <= hi:
            return f"2R + T = {2 * rise + run:.2f} m outside {lo}-{hi} m"
        return rise, rise_se, rises, run, run_se, runs


# ---------------------------------------------------------------------- small helpers
def _rounded(values, digits: int = 4):
    """Nested lists of floats (from arrays too), rounded for the report's JSON."""
    return np.round(np.asarray(values, dtype=float), digits).tolist()


def _histogram_peaks(z: np.ndarray, bin_m: float, sigma_bins: float, min_count: float,
                     min_separation_m: float) -> np.ndarray:
    """Heights (m) of the peaks of a smoothed histogram of ``z``, highest count first
    suppressing weaker peaks within ``min_separation_m``; returned sorted by height."""
    radius = int(np.ceil(3 * sigma_bins))
    lo = float(np.floor(z.min() / bin_m) * bin_m) - radius * bin_m  # room for the kernel
    counts = np.bincount(((z - lo) / bin_m).astype(np.intp)).astype(float)
    counts = np.concatenate([counts, np.zeros(radius + 1)])
    kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma_bins) ** 2)
    kernel /= kernel.sum()
    smooth = np.convolve(counts, kernel, mode="same")
    padded = np.concatenate([[-1.0], smooth, [-1.0]])
    is_peak = (smooth >= padded[:-2]) & (smooth > padded[2:]) & (smooth > 0)
    idx = np.flatnonzero(is_peak)
    # Peak mass: the count within +-2 bins, so that a sharp level of few points counts.
    cum = np.concatenate([[0.0], np.cumsum(counts)])
    mass = cum[np.minimum(idx + 3, len(counts))] - cum[np.maximum(idx - 2, 0)]
    idx = idx[mass >= min_count]
    order = idx[np.argsort(-smooth[idx])]
    kept: list[int] = []
    for i in order:
        if all(abs(i - j) * bin_m >= min_separation_m for j in kept):
            kept.append(int(i))
    centres = lo + (np.array(sorted(kept), dtype=float) + 0.5) * bin_m
    return centres


def _assign(z: np.ndarray, peaks: np.ndarray, tol_m: float) -> np.ndarray:
    """(N,) index of the level (peak height) each height ``z`` lies on, -1 when farther
    than ``tol_m`` (or 45 % of the gap to a neighbouring level) from every level."""
    if len(peaks) == 0:
        return np.full(len(z), -1, dtype=np.int32)
    tol = np.full(len(peaks), tol_m)
    if len(peaks) > 1:
        gaps = np.diff(peaks)
        tol[:-1] = np.minimum(tol[:-1], 0.45 * gaps)
        tol[1:] = np.minimum(tol[1:], 0.45 * gaps)
    # The nearest peak: how many of the mid-points between peaks lie below z (as
    # np.searchsorted, but far faster for a few sorted mid-points and many heights).
    z = np.asarray(z, dtype=float)  # once, not in every comparison
    nearest = np.zeros(len(z), dtype=np.int32)
    for mid in 0.5 * (peaks[1:] + peaks[:-1]):
        nearest += z > mid
    ok = np.abs(z - peaks[nearest]) <= tol[nearest]
    nearest[~ok] = -1
    return nearest


def _plane_slopes(p: np.ndarray, inlier_m: float, rounds: int = 3) -> tuple[float, float]:
    """Slopes (a, b) of the plane z = a x + b y + c through the (N, 3) points ``p``,
    refitted ``rounds`` times on the points within ``inlier_m`` of the last fit ((0, 0)
    where they do not span a plane)."""
    x, y, z = (np.ascontiguousarray(p[:, i], dtype=float) for i in range(3))
    xs, ys, zs = x, y, z
    for i in range(rounds):
        mx, my, mz = xs.mean(), ys.mean(), zs.mean()
        cx, cy, cz = xs - mx, ys - my, zs - mz
        cxy = float(cx @ cy)
        a, b = _normal_slopes(np.array([[cx @ cx, cxy], [cxy, cy @ cy]]),
                              np.array([cx @ cz, cy @ cz]))
        if i + 1 < rounds:
            keep = np.abs(z - mz - a * (x - mx) - b * (y - my)) < inlier_m
            xs, ys, zs = (np.compress(keep, v) for v in (x, y, z))
    return a, b


def _pooled_tilt(p: np.ndarray, lab: np.ndarray, n_levels: int) -> tuple[float, float]:
    """Least-squares slopes (a, b) of height on (x, y) shared by all levels, each level
    with its own intercept (within-level centring). ``p`` (N, 3), ``lab`` (N,) levels."""
    sel = lab >= 0
    if sel.sum() < 50:
        return 0.0, 0.0
    lab = np.compress(sel, lab)
    q = np.compress(sel, p, axis=0)
    counts = np.maximum(np.bincount(lab, minlength=n_levels), 1).astype(float)
    means = np.stack([np.bincount(lab, q[:, i], minlength=n_levels) / counts
                      for i in range(3)], axis=1)
    c = q - means[lab]
    return _normal_slopes(c[:, :2].T @ c[:, :2], c[:, :2].T @ c[:, 2])


def _normal_slopes(a_mat: np.ndarray, rhs: np.ndarray) -> tuple[float, float]:
    """Slopes (a, b) from the 2 x 2 normal equations ``a_mat`` (a, b) = ``rhs`` of centred
    points; (0, 0) where the points do not span the plane (x, y)."""
    # Its condition number, in closed form (symmetric 2 x 2: the ratio of its eigenvalues).
    half_trace = 0.5 * (a_mat[0, 0] + a_mat[1, 1])
    spread = np.hypot(0.5 * (a_mat[0, 0] - a_mat[1, 1]), a_mat[0, 1])
    if half_trace - spread <= 1e-6 * (half_trace + spread):
        return 0.0, 0.0
    a, b = np.linalg.solve(a_mat, rhs)
    return float(a), float(b)


def _column_transitions(level_of: np.ndarray) -> np.ndarray:
    """(M, 5) int rows (row, col, level_from, level_to, row_to): walking up each image
    column (away from the camera), the last point of one level before the next level
    begins, and the first point of that next level. The next level must hold for two
    points in a row (a lone point is noise)."""
    h = level_of.shape[0]
    lab = level_of[::-1]  # row 0 is now the bottom of the image
    # The row and level of the last point on a level below each point, in one running
    # maximum over the row shifted past the level's bits, or the level (int32 halves the
    # work of int64 here; shifts and masks, that of // and %).
    bits = int(lab.max(initial=0)).bit_length()
    rows = np.arange(h, dtype=np.int32)[:, None]
    key = np.where(lab >= 0, (rows << bits) | lab, np.int32(-1))
    last = np.maximum.accumulate(key, axis=0)
    prev_key = np.full_like(last, -1)
    prev_key[1:] = last[:-1]
    prev_lab = np.where(prev_key >= 0, prev_key & np.int32((1 << bits) - 1), np.int32(-1))
    confirm = np.full_like(lab, -1)
    confirm[:-1] = lab[1:]
    change = (lab >= 0) & (prev_lab >= 0) & (prev_lab != lab) & (confirm == lab)
    r, c = _nonzero_2d(change)
    src_row = h - 1 - (prev_key[r, c] >> bits)
    return np.column_stack([src_row, c, prev_lab[r, c], lab[r, c], h - 1 - r])


@functools.lru_cache(maxsize=16)
def _hough_normals(lo_deg: float, hi_deg: float) -> np.ndarray:
    """(A, 2) unit normals of the Hough search, 2 deg apart from ``lo_deg`` to ``hi_deg``
    (read-only: cached)."""
    angles = np.radians(np.arange(lo_deg, hi_deg + 0.5, 2.0))
    normals = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    normals.flags.writeable = False
    return normals


def _edge_lines(groups: list[np.ndarray], window_m: float = 0.04, nearest_first: bool = False,
                angles_deg=(-80.0, 80.0)) -> tuple[np.ndarray, list[np.ndarray]] | None:
    """Parallel lines through 2-D point groups with outliers: a Hough search over the
    normal direction (2 deg steps within ``angles_deg`` of forward) for the direction along which
    each group's points pile up most in a ``window_m`` band, then a pooled principal-axis
    refinement on the inliers. With ``nearest_first`` the first group's line is its
    nearest well-supported one, not its densest (the floor's drop-off edge, not a far wall
    foot at floor height), and lies before the second group's where that is a line.
    Returns (unit normal, inlier mask per group) or None (also without groups)."""
    if not groups:
        return None
    normals = _hough_normals(float(angles_deg[0]), float(angles_deg[1]))
    n_angles = len(normals)
    # All groups at once: points per half-window bin, per group and angle, counted from
    # each group's own lowest projection; a window is two adjacent bins.
    sizes = np.array([len(g) for g in groups])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    points = np.concatenate(groups)
    s = points @ normals.T  # (N, A)
    group = np.repeat(np.arange(len(groups)), sizes)
    s -= np.minimum.reduceat(s, starts, axis=0)[group]
    s /= 0.5 * window_m
    bins = s.astype(np.intp)  # non-negative: truncation is the floor
    # One row of bins per group and angle, as long as the group's reach plus a first
    # slot. Each point counts in its bin and in the one before, so that a slot holds the
    # window of its bin and the one before (the first slot: bin 0 alone, less than its
    # window); a row's largest slot is its best window.
    length = np.maximum.reduceat(bins.max(axis=1), starts) + 2  # per group
    row_start = np.concatenate([[0], np.cumsum(np.repeat(length, n_angles))[:-1]])
    bins += (row_start.reshape(len(groups), n_angles) + 1)[group]
    cells = bins.ravel()
    hist = np.bincount(np.concatenate([cells, cells - 1]),
                       minlength=int(row_start[-1] + length[-1]))
    score = np.maximum.reduceat(hist, row_start).reshape(len(groups), n_angles).sum(axis=0)
    best = normals[int(np.argmax(score))]
    normal = best
    points = points.astype(float)
    for _ in range(2):
        s = points @ normal
        centres = _densest_per_group(s, group, starts, window_m,
                                     0.3 if nearest_first else None)
        if nearest_first and len(groups) > 1 and centres[0] > centres[1] - window_m:
            # A flight's first edge lies before its second: where the second group is a
            # line (most of its points, and 8 or more, on it), the first group's points
            # beyond it are another edge (a far drop-off at the floor's height).
            first, second = s[:sizes[0]], s[sizes[0]:sizes[0] + sizes[1]]
            on_second = np.count_nonzero(np.abs(second - centres[1]) <= window_m)
            before = first[first < centres[1] - window_m]
            if on_second >= max(8, 0.5 * sizes[1]) and len(before) >= 3:
                centres[0] = _densest(before, window_m, 0.3)
        inlier = np.abs(s - centres[group]) <= window_m
        # Each group's inliers centred on their own mean (groups of fewer than two left
        # out), pooled into one scatter matrix.
        n_in = np.bincount(group, inlier, minlength=len(groups))
        pooled = inlier & (n_in >= 2)[group]
        g_in, p_in = group[pooled], points[pooled]
        means = np.stack([np.bincount(g_in, p_in[:, k], minlength=len(groups))
                          for k in range(2)], axis=1) / np.maximum(n_in, 1)[:, None]
        c = p_in - means[g_in]
        vals, vecs = np.linalg.eigh(c.T @ c)
        if vals[1] <= 4.0 * vals[0]:
            return None  # not elongated: no line
        normal = vecs[:, 0] if vecs[:, 0] @ best > 0 else -vecs[:, 0]
    return normal, np.split(inlier, starts[1:])


def _best_comb(values: list[np.ndarray], runs: list[float], half_width: float,
               min_count: int) -> tuple[float, float] | None:
    """The comb of teeth ``s0 + j * run`` (tooth j for the (N_j,) ``values[j]``, either
    direction: ``run`` negative for a comb going down) whose teeth, ``half_width`` each,
    hold ``min_count`` values in most groups in a row from the first, then most values in
    those: (s0, run), or None when no tooth 0 holds ``min_count``. ``s0`` runs over the
    first group's values, on a 1 cm grid."""
    bin_m = 0.01
    reach = round(half_width / bin_m)
    # Room for every shift of the comb, so that teeth off the values index zeros.
    pad = round(max(runs) * len(values) / bin_m) + reach + 1
    lo = min(float(v.min()) for v in values) - pad * bin_m
    size = round((max(float(v.max()) for v in values) - lo) / bin_m) + pad + 1
    idx = np.arange(size)
    windows = []  # values within half_width of each bin, per group
    for v in values:
        cum = np.concatenate([[0], np.cumsum(np.bincount(((v - lo) / bin_m).astype(np.intp),
                                                         minlength=size))])
        windows.append(cum[np.minimum(idx + reach + 1, size)] - cum[np.maximum(idx - reach, 0)])
    starts = np.flatnonzero(windows[0] >= min_count)
    if not len(starts):
        return None
    best, best_key = None, None
    for run in runs:
        for signed in (run, -run):
            filled = np.ones(len(starts), dtype=bool)
            teeth = np.zeros(len(starts), dtype=np.intp)
            total = np.zeros(len(starts))
            for j, window in enumerate(windows):
                count = window[starts + round(j * signed / bin_m)]
                filled &= count >= min_count
                if not filled.any():
                    break
                teeth += filled
                total += np.where(filled, count, 0)
            i = int(np.lexsort((total, teeth))[-1])
            key = (int(teeth[i]), float(total[i]))
            if best_key is None or key > best_key:
                best, best_key = (lo + (starts[i] + 0.5) * bin_m, signed), key
    return best


def _densest(s: np.ndarray, window_m: float, nearest_share: float | None = None) -> float:
    """Centre (the median of its values) of the ``window_m``-wide interval holding the most
    values of the (N,) ``s``; with ``nearest_share``, of the nearest (smallest s) interval
    holding at least that share of the most (:func:`_densest_per_group` for one group)."""
    return float(_densest_per_group(np.asarray(s), np.zeros(len(s), dtype=np.intp),
                                    np.zeros(1, dtype=np.intp), window_m, nearest_share)[0])


def _densest_per_group(s: np.ndarray, group: np.ndarray, starts: np.ndarray, window_m: float,
                       first_nearest_share: float | None = None) -> np.ndarray:
    """Per group of the (N,) values ``s`` (``group``: (N,) group index, non-decreasing;
    ``starts``: each group's first index; no group empty), the centre (the median of its
    values) of the ``window_m``-wide interval holding most of the group's values, the
    first such from the smallest; for the first group with ``first_nearest_share``, of
    the nearest interval holding at least that share of the most (and 3). Each group is
    sorted and searched on its own: a window's count never crosses groups."""
    ss = np.empty_like(s)
    hi = np.empty(len(s), dtype=np.intp)
    for lo_i, hi_i in zip(starts, [*starts[1:], len(s)]):
        part = np.sort(s[lo_i:hi_i])
        ss[lo_i:hi_i] = part
        hi[lo_i:hi_i] = lo_i + np.searchsorted(part, part + window_m, side="right")
    counts = hi - np.arange(len(ss))
    most = np.maximum.reduceat(counts, starts)
    needed = most.astype(float)
    if first_nearest_share is not None:
        needed[0] = min(most[0], max(3, first_nearest_share * most[0]))
    # The first index of each group reaching its count (argmax takes the first maximum).
    hits = np.flatnonzero(counts >= needed[group])
    i = hits[np.searchsorted(group[hits], np.arange(len(starts)))]
    half, odd = np.divmod(hi[i] - i, 2)
    upper = ss[i + half]
    return np.where(odd == 1, upper, 0.5 * (ss[i + half - 1] + upper))


def _jumps_along(edge: Edge, travel: np.ndarray, jumps, grid: np.ndarray,
                 floor_z: float) -> int:
    """How many of the occluding ``jumps`` (:func:`_occluding_jumps`) start off the floor
    (height ``floor_z``, 5 cm to spare) within 0.15 m of the ``edge`` (across the view
    along ``travel``, in its lateral range), their near sides from the (h, w, 3)
    floor-frame ``grid``."""
    rows, cols, _ = jumps
    p = grid[rows + 2, cols].astype(float)
    s = p[:, :2] @ travel
    t = p[:, :2] @ np.array([-travel[1], travel[0]])
    lo, hi = edge.lateral_m
    return int(np.count_nonzero((np.abs(s - edge.distance_m) < 0.15) & (t >= lo) & (t <= hi)
                                & (p[:, 2] > floor_z - 0.05)))


def _nonzero_2d(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the True entries of the (h, w) ``mask``, as ``np.nonzero`` gives
    them (row-major order), several times faster for a sparse 2-D mask."""
    return np.divmod(np.flatnonzero(mask), mask.shape[1])


def _norm_xy(v: np.ndarray) -> np.ndarray:
    """(...) horizontal length of (..., 3) floor-frame vectors (``np.hypot`` is several
    times slower on large float32 grids)."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1])


def _tall_columns(p: np.ndarray, cell_m: float, min_span_m: float) -> np.ndarray:
    """(N,) bool: the (N, 3) floor-frame points whose square floor cell (side ``cell_m``)
    holds points spanning more than ``min_span_m`` in height."""
    if not len(p):
        return np.zeros(0, dtype=bool)
    # (Per coordinate: NumPy's reductions along the short axis of an (N, 2) are slow.)
    cx, cy = (np.floor(p[:, i] / cell_m).astype(np.int64) for i in (0, 1))
    cx -= cx.min()
    cy -= cy.min()
    key = cx * (cy.max() + 1) + cy
    if key.max() >= max(4 * len(key), 1 << 16):
        key = np.unique(key, return_inverse=True)[1]  # a sparse spread: cells numbered
    # ufunc.at with the points' own dtype: several times faster than with a cast.
    z = p[:, 2]
    top = np.full(key.max() + 1, -np.inf, dtype=z.dtype)
    bottom = np.full(key.max() + 1, np.inf, dtype=z.dtype)
    np.maximum.at(top, key, z)
    np.minimum.at(bottom, key, z)
    return (top - bottom)[key] > min_span_m


def _occluding_jumps(pts: np.ndarray, horizontal: np.ndarray, sigma_xy: np.ndarray,
                     raw: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols) of the far side of every jump away in range, walking up each image
    column of the (h, w, 3) floor-frame grid (``horizontal``: its (h, w) horizontal ranges,
    :func:`_norm_xy`; ``sigma_xy``: their noise), onto something lower; the near side is
    two rows below (two rows apart, so that a flying pixel in the jump does not split it).
    A jump is at least 6 cm and six sigmas; ``strict`` (per jump) marks those also 10 %
    of the range, more than a grazing floor's own rows advance. Jumps short of that must
    be jumps in the unsmoothed grid ``raw`` too (averaged along rows, a foreground
    object's outline makes small false ones), twice the advance of the two rows before
    (a surface seen at a grazing angle advances by as much from row to row) and within
    LOOSE_JUMP_RANGE_M (beyond, a grazing floor's noise alone makes such jumps)."""
    near, far = horizontal[2:], horizontal[:-2]
    with np.errstate(invalid="ignore"):
        advance = far - near
        least = np.maximum(0.06, np.minimum(0.1 * near, 6.0 * sigma_xy[2:]))
        jump = (advance > least) & (pts[:-2, :, 2] < pts[2:, :, 2] - 0.03)
        rows, cols = _nonzero_2d(jump)
        strict = advance[rows, cols] > 0.1 * near[rows, cols]
        loose = np.flatnonzero(~strict)
        r, c = rows[loose], cols[loose]
        raw_advance = _norm_xy(raw[r, c]) - _norm_xy(raw[r + 2, c])
        before = horizontal[r + 2, c] - horizontal[np.minimum(r + 4, len(pts) - 1), c]
        unseen = ~((raw_advance > least[r, c]) & (raw[r, c, 2] < raw[r + 2, c, 2] - 0.03)
                   & (advance[r, c] > 2.0 * before) & (r + 4 < len(pts))
                   & (near[r, c] < LOOSE_JUMP_RANGE_M))
    drop = loose[unseen]
    return np.delete(rows, drop), np.delete(cols, drop), np.delete(strict, drop)


def _sideways_drops(grid: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """(N, 3) near sides of the drops onto something at least SIDEWAYS_DROP_M lower and
    farther, walking along the image rows of the (h, w, 3) floor-frame grid both ways, two
    columns apart (a flying pixel between does not split a drop): the occluding edges that
    run along the image columns, away from the camera. Over such an edge the range grows
    little (the ray goes on along it), the height drops by a rise. The near side must be
    ``flat`` ((h, w) bool): posts and balusters make such drops at every height."""
    horizontal = _norm_xy(grid)
    z = grid[..., 2]
    found = []
    for near, far, offset in ((np.s_[:, :-2], np.s_[:, 2:], 0), (np.s_[:, 2:], np.s_[:, :-2], 2)):
        with np.errstate(invalid="ignore"):
            jump = ((horizontal[far] > horizontal[near] + 0.02)
                    & (z[far] < z[near] - SIDEWAYS_DROP_M) & flat[near])
        rows, cols = _nonzero_2d(jump)
        found.append(grid[rows, cols + offset])
    return np.concatenate(found).astype(float)


def _edge_before_jump(grid: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                      near: np.ndarray) -> np.ndarray:
    """(N, 2) floor-frame x, y of the edge where each occluding jump's near surface ends
    (``rows``, ``cols``: the far sides, from :func:`_occluding_jumps`; ``near`` (N, 3):
    the near sides, ``grid[rows + 2, cols]``): the last point on that surface (the row
    between, where it is not a flying pixel, else the near side) advanced by half a row's
    step on the surface, since the edge lies on average half-way to the next row. Far away
    one grid row spans centimetres."""
    h = grid.shape[0]
    between = grid[rows + 1, cols].astype(float)
    with np.errstate(invalid="ignore"):
        on = np.abs(between[:, 2] - near[:, 2]) < 0.03  # NaN compares False
    last = np.where(on[:, None], between, near)
    before = np.where(on[:, None], near, grid[np.minimum(rows + 3, h - 1), cols])
    radial = np.hypot(last[:, 0], last[:, 1])
    advance = radial - np.hypot(before[:, 0], before[:, 1])
    with np.errstate(invalid="ignore"):
        # A sliver of tread one row deep has no row before it on the same surface.
        ok = (np.abs(before[:, 2] - last[:, 2]) < 0.03) & (advance > 0) & (advance < 0.5)
    half_step = np.where(ok, 0.5 * advance, 0.0)
    return last[:, :2] * (1.0 + half_step / np.maximum(radial, 1e-6))[:, None]


def _nosing_comb(depth_below: np.ndarray, min_rise: float, max_rise: float,
                 min_count: int) -> np.ndarray:
    """Step number (0: the floor's own edge, k: k rises down; -1: none) of each jump point
    at ``depth_below`` (m below the floor), for the rise whose comb fits them best.

    A comb of teeth at k R (k = 0, 1, ...; half-width max(2 cm, 15 % of R)) is scored by
    the points on its teeth minus those half-way between, tooth by tooth while teeth hold
    ``min_count`` points (one empty tooth allowed). The half-way penalty sinks 2 R; of
    scores within 25 % of the best the largest R wins, and twice the winner replaces it
    while it keeps 60 % of its score: both sink R / 2 (it scores as much as R, plus
    whatever noise falls on its extra teeth).
    """
    out = np.full(len(depth_below), -1, dtype=np.int32)
    # Teeth and half-way counts of every candidate rise at once: (rises, teeth) arrays.
    rises = np.arange(min_rise, max_rise + 1e-9, 0.005)
    tols = np.maximum(0.02, 0.15 * rises)
    ratio = depth_below[None, :] / rises[:, None]
    k = np.rint(ratio).astype(np.intp)
    on_tooth = (np.abs(depth_below - k * rises[:, None]) <= tols[:, None]) & (k >= 0)
    k_mid = np.floor(ratio).astype(np.intp) + 1
    half_way = ((np.abs(depth_below - (k_mid - 0.5) * rises[:, None]) <= tols[:, None])
                & (k_mid >= 1))
    width = max(80, int(k.max(initial=0)) + 2, int(k_mid.max(initial=0)) + 2)
    row = np.arange(len(rises))[:, None] * width
    size = len(rises) * width
    all_teeth = np.bincount((row + k)[on_tooth], minlength=size).reshape(-1, width)
    all_halves = np.bincount((row + k_mid)[half_way], minlength=size).reshape(-1, width)
    combs = []  # (score, rise, tooth half-width, last tooth)
    for rise, tol, teeth, halves in zip(rises, tols, all_teeth, all_halves):
        tol = float(tol)
        if teeth[0] < min_count:
            continue
        score, gaps, last = 0.0, 0, 0  # the floor's tooth is in every comb
        for i in range(1, len(teeth)):
            if teeth[i] >= min_count:
                score += teeth[i] - halves[i]
                last = i
            elif gaps == 0 and i + 1 < len(teeth) and teeth[i + 1] >= min_count:
                gaps = 1
            else:
                break
        combs.append((score, float(rise), tol, last))
    if not combs or max(c[0] for c in combs) <= 0:
        out[np.abs(depth_below) <= 0.02] = 0
        return out
    top = max(c[0] for c in combs)
    best = max((c for c in combs if c[0] >= 0.75 * top), key=lambda c: c[1])
    # R / 2 can still win on noise that falls on its extra teeth: if twice the rise
    # keeps most of the score (its half-way points, the extra teeth, are empty), take it.
    while True:
        double = min(combs, key=lambda c: abs(c[1] - 2 * best[1]))
        if abs(double[1] - 2 * best[1]) > 0.006 or double[0] < 0.6 * best[0]:
            break
        best = double
    best = best[1:]
    rise, tol, last = best
    k = np.rint(depth_below / rise).astype(np.intp)
    ok = (np.abs(depth_below - k * rise) <= tol) & (k >= 0) & (k <= last)
    out[ok] = k[ok]
    # Only the chain up to the first empty tooth.
    counts = np.bincount(out[out >= 0], minlength=last + 1)
    empty = np.flatnonzero(counts < min_count)
    if len(empty):
        out[out >= empty[0]] = -1
    return out


def _regular_chain(heights: np.ndarray, counts: np.ndarray, start: int, sign: int,
                   min_rise: float, max_rise: float, support, min_support: int
                   ) -> list[tuple[int, int]]:
    """Levels at ``heights[start] + sign * k * R``: for every candidate rise R (a gap
    between two levels within [min_rise, max_rise]), the levels that lie within
    max(2.5 cm, 15 % of R) of a multiple of R (the most populated one per k), walked from
    k = 1 allowing single missing steps (or, where neither k = 1 nor k = 2 is seen, from
    the first k up to ``MAX_UNSEEN_FIRST_EDGES`` + 1 followed by the next two, the steps
    before it gaps). The chain with most steps less 0.75 per gap wins
    (so that R / 2, which fills every other step, never does), then the one with most
    ``support(i, j)`` summed over its steps; but the chain of twice the winner's rise
    replaces it where it keeps the winner's other levels and each level it leaves out is
    a stray (under HALF_RISE_SHARE of the points of the weaker of its neighbours). Returns
    ``(level index, k)`` pairs, start first; just the start when no chain has
    ``min_support``."""
    above = sign * (heights - heights[start])
    candidates = {float(d) for d in above if min_rise <= d <= max_rise}
    for i in np.flatnonzero(above > 0):
        for j in np.flatnonzero(above > above[i]):
            if min_rise <= above[j] - above[i] <= max_rise:
                candidates.add(float(above[j] - above[i]))
    best, best_score, best_rise = [(start, 0)], (0.0, 0), None
    chains = {}
    for rise in sorted(candidates):
        k = np.rint(above / rise).astype(int)
        ok = (k >= 1) & (np.abs(above - k * rise) <= max(0.025, 0.15 * rise))
        by_k: dict[int, int] = {}
        for j in np.flatnonzero(ok):
            if k[j] not in by_k or counts[j] > counts[by_k[k[j]]]:
                by_k[int(k[j])] = int(j)
        chain, gaps, total = [(start, 0)], 0, 0
        step = 1
        if step not in by_k and step + 1 not in by_k:
            # The first treads unseen (under a level LiDAR's lowest beam): the chain may
            # start up to MAX_UNSEEN_FIRST_EDGES steps up where three steps follow.
            first = min((j for j in by_k if j <= 1 + MAX_UNSEEN_FIRST_EDGES), default=None)
            if first is not None and all(first + d in by_k for d in (1, 2)):
                gaps, step = first - 1, first
        while step in by_k or step + 1 in by_k:
            if step not in by_k:
                gaps += 1
                step += 1
            total += support(chain[-1][0], by_k[step])
            chain.append((by_k[step], step))
            step += 1
        score = (len(chain) - 1 - 0.75 * gaps, total)
        if total >= min_support:
            chains[rise] = chain
            if score > best_score:
                best, best_score, best_rise = chain, score, rise
    if best_rise is None:
        return best
    # Half the rise wins where stray levels (a few dozen points half-way between treads)
    # fill the odd steps: the chain of twice the rise, if it keeps the rest, stands where
    # each level it leaves out holds under HALF_RISE_SHARE of the points of the weaker of
    # its neighbours in the chain.
    indices = [j for j, _ in best]
    in_best = set(indices)
    for rise, chain in chains.items():
        own = {j for j, _ in chain}
        doubled = abs(rise - 2 * best_rise) <= 0.15 * best_rise
        if not doubled or len(chain) < 3 or not own <= in_best:
            continue
        if all(counts[j] < HALF_RISE_SHARE * min(counts[i] for i in indices[n - 1:n + 2:2])
               for n, j in enumerate(indices) if j not in own):
            return chain
    return best


def _regular_prefix(distances: list[float], min_run_m: float, max_run_m: float,
                    rel_tolerance: float | None = None, max_landing_m: float | None = None
                    ) -> tuple[int, int | None]:
    """How many edges, from the first, are a regular flight: each run (distance to the
    edge before) within [min_run_m, max_run_m] and, with ``rel_tolerance``, within that
    fraction of the first run. With ``max_landing_m``, one longer run up to that (a
    landing) may interrupt the flight where a regular run comes before and after it.
    Returns (edge count, index of the edge the landing follows, or None)."""
    runs = np.diff(distances)

    def regular(run: float) -> bool:
        return min_run_m <= run <= max_run_m and (
            rel_tolerance is None or abs(run - runs[0]) <= rel_tolerance * runs[0])

    landing = None
    for i, run in enumerate(runs):
        if regular(run):
            continue
        if (max_landing_m is not None and landing is None and i >= 1
                and max_run_m < run <= max_landing_m and i + 1 < len(runs)
                and regular(runs[i + 1])):
            landing = i
            continue
        return i + 1, landing
    return len(distances), landing


def _steps_counted(model: dict) -> int:
    """The steps a flight hypothesis counts: its edges and its turned leg's."""
    return len(model["edges"]) + len(model.get("turned", {}).get("edges", []))


def _first_edges(model: dict, n: int) -> dict:
    """A flight hypothesis cut to its first ``n`` edges and the levels they join."""
    keep = [i for i, k in enumerate(model["level_k"]) if k <= n]
    return {**model, "edges": model["edges"][:n],
            "levels": [model["levels"][i] for i in keep],
            "level_k": [model["level_k"][i] for i in keep]}


def _fill_edges(found: dict[int, Edge]) -> list[Edge]:
    """Edges 1..max(found) in order; one not found (its level or its points too thin to
    see) is placed by the least-squares line through the found distances, which needs
    two found edges; the flight stops before two missing edges in a row, except that up
    to ``MAX_UNSEEN_FIRST_EDGES`` first edges are placed where three or more are found
    (a flight whose foot lies under a level LiDAR's lowest beam)."""
    numbers = sorted(found)
    # Up to the first gap of two or more edges: that far, the line is a guess.
    lead = MAX_UNSEEN_FIRST_EDGES + 1 if len(numbers) >= 3 else 2
    for j, (a, b) in enumerate(itertools.pairwise([0, *numbers])):
        if b - a > (lead if j == 0 else 2):
            numbers = numbers[:j]
            break
    if not numbers:
        return []
    numbers = np.array(numbers, dtype=float)
    found = {int(j): found[int(j)] for j in numbers}
    out = []
    for i in range(1, int(numbers[-1]) + 1):
        if i in found:
            out.append(found[i])
            continue
        if len(numbers) < 2:
            break
        dist = np.array([found[int(j)].distance_m for j in numbers])
        slope, intercept = np.polyfit(numbers, dist, 1)
        near = found[min(found, key=lambda j: abs(j - i))]
        out.append(Edge(float(intercept + slope * i), 2.0 * near.distance_se_m + 0.01,
                        near.lateral_m, 0))
    return out


def _riser_distance(vertical_pts, travel, side, distance, lateral, lo_h, hi_h):
    """(distance, standard error) of the riser plane between heights ``lo_h`` and
    ``hi_h`` near the edge at ``distance``, from the (N, 3) points on vertical surfaces;
    None if too few."""
    margin = 0.2 * (hi_h - lo_h)
    z = vertical_pts[:, 2]
    p = np.compress((z > lo_h + margin) & (z < hi_h - margin), vertical_pts, axis=0)
    if len(p) < 8:
        return None
    s = p[:, :2] @ travel
    t = p[:, :2] @ side
    near = (np.abs(s - distance) < 0.12) & (t >= lateral[0]) & (t <= lateral[1])
    if near.sum() < 8:
        return None
    return _median_se(s[near])


def _same_flight(a: StairModel, b: StairModel) -> bool:
    """Two fitted flights of one direction whose first edge, heading and run agree."""
    if a.direction != b.direction or not a.steps or not b.steps:
        return False
    run_a, run_b = a.tread_depth_m, b.tread_depth_m
    return (abs(a.first_step.distance_m - b.first_step.distance_m) <= 0.06
            and abs(a.first_step.heading_deg - b.first_step.heading_deg) <= 5.0
            and (run_a is None or run_b is None or abs(run_a - run_b) <= 0.04))


def _lengthened(report: StairReport, longer: StairReport) -> StairReport:
    """``report`` with the edges that ``longer`` (the same flight) found beyond its last."""
    stairs, n = report.stairs, report.stairs.num_steps
    more = longer.stairs.steps
    last = stairs.steps[-1]
    # The tread after this report's last edge, where only the longer flight saw it.
    last = replace(last, run_m=more[n - 1].run_m) if last.run_m is None else last
    steps = [*stairs.steps[:-1], last, *more[n:]]
    extra = {**report.extra, "edges_floor_m": report.extra["edges_floor_m"]
             + longer.extra["edges_floor_m"][n:], "steps_from": longer.extra["hypothesis"]}
    return replace(report, stairs=replace(stairs, num_steps=len(steps), steps=steps),
                   extra=extra)


def _edge_segments(travel: np.ndarray, edges: list[Edge], heights_m: list[float]) -> list:
    """Floor-frame end points ``[[x, y, z], [x, y, z]]`` of each edge's seen extent, at the
    given heights (relative to the floor)."""
    side = np.array([-travel[1], travel[0]])
    return [[[float(c) for c in (e.distance_m * travel + lat * side)] + [z]
             for lat in e.lateral_m] for e, z in zip(edges, heights_m)]


def _model_rise(model: dict) -> float | None:
    """The rise (m) of a flight hypothesis from its levels, None where unknown (one level,
    or a drop-off of unknown depth)."""
    if model.get("drop_at_least_m") is not None or model["level_k"][-1] == 0:
        return None
    return abs(model["levels"][-1].height_m - model["levels"][0].height_m) / model["level_k"][-1]


def _heading_deg(travel: np.ndarray) -> float:
    """SPEC heading (deg, in (-90, 90]) of a floor-frame travel direction (2,)."""
    heading = float(np.degrees(np.arctan2(travel[1], travel[0])))
    return heading - 180.0 if heading > 90.0 else heading + 180.0 if heading <= -90.0 \
        else heading


def _turned(v: np.ndarray, angle_deg: float) -> np.ndarray:
    """The floor-frame 2-D vector ``v`` turned counter-clockwise by ``angle_deg``."""
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _quantiles(x: np.ndarray, fractions: tuple[float, ...]) -> list[float]:
    """Quantiles of the (N,) values ``x`` at ``fractions`` (0-1), linearly interpolated as
    ``np.percentile`` does, by partial sorting (several times faster on the short arrays
    of edges and levels, where ``np.percentile``'s overhead dominates)."""
    if not len(x):
        return [float("nan")] * len(fractions)
    positions = [f * (len(x) - 1) for f in fractions]
    below = [int(pos) for pos in positions]
    above = [min(i + 1, len(x) - 1) for i in below]
    part = np.partition(x, sorted(set(below + above)))
    return [float(part[i] + (pos - i) * (part[j] - part[i]))
            for pos, i, j in zip(positions, below, above)]


def widened_std(se, scale, floor):
    """The uncertainty model of reported stds: ``hypot(scale * se, floor)``, the fit's
    standard error ``se`` scaled, with a floor for what all of a flight's levels and
    edges share (metres; arrays broadcast). Its constants are fitted by
    ``benchmarks/geometric_calibration.py``."""
    return np.hypot(scale * se, floor)


def _median(x: np.ndarray) -> float:
    """The median of the (N,) values ``x`` (:func:`_quantiles`)."""
    return _quantiles(x, (0.5,))[0]


def _riser_steep_share(grid: np.ndarray, steep: np.ndarray, floor_z: float,
                       travel: np.ndarray, rise: float, modes: np.ndarray,
                       tol: float, min_points: int = 1) -> float | None:
    """The median over risers (at distances ``modes`` along ``travel``, rise ``rise``) of
    the share of ``steep`` points among the valid ones of the (h, w, 3) floor-frame
    ``grid`` within ``tol`` of each riser's distance and in the core of its height band
    above ``floor_z``, over the risers with ``min_points`` such points; None without any.
    Risers are vertical: nearly all of their points are too steep to be flat. On a slope,
    the points there are mostly flat (its steep ones are the noise), however regular its
    height bands."""
    s = grid[..., :2] @ travel.astype(grid.dtype)
    dz = grid[..., 2] - floor_z
    # Only points near the risers' distances and heights (NaN compares False).
    near = ((s >= modes.min() - tol) & (s <= modes.max() + tol)
            & (dz > 0.0) & (dz < len(modes) * rise))
    s, dz, is_steep = s[near], dz[near], steep[near]
    shares = []
    for k, mode in enumerate(modes):
        on = _in_riser_band(dz, k, rise) & (np.abs(s - mode) <= tol)
        if on.sum() >= min_points:
            shares.append(is_steep[on].mean())
    return float(np.median(shares)) if shares else None


def _in_riser_band(dz: np.ndarray, k: int, rise: float) -> np.ndarray:
    """Heights ``dz`` above the floor within the core (``RISER_CORE``) of riser k + 1's
    band [k R, (k + 1) R]."""
    return (dz > (k + RISER_CORE[0]) * rise) & (dz < (k + RISER_CORE[1]) * rise)


def _median_se(x: np.ndarray) -> tuple[float, float]:
    """The median of ``x`` and its standard error, 1.25 std / sqrt(n) (the 1.25 for the
    sensor noise correlated along image rows)."""
    return _median(x), 1.25 * float(np.std(x)) / np.sqrt(len(x))


def _level_edge(t: np.ndarray, z: np.ndarray, s: np.ndarray) -> bool:
    """Whether the points of an edge (lateral positions ``t``, heights ``z``, distances
    ``s``, m) lie level along it: the slope of z on t within tan(2 deg) (the residual
    tilt) and three of its standard errors (doubled: row-averaged heights are
    correlated). Judged within LOOSE_JUMP_RANGE_M only: farther, noise sets the slope."""
    if len(t) < 5 or _median(s) > LOOSE_JUMP_RANGE_M or np.ptp(t) < 0.2:
        return True
    (slope, _), cov = np.polyfit(t, z, 1, cov=True)
    return abs(slope) <= LEVEL_EDGE_SLOPE + 6.0 * float(np.sqrt(cov[0, 0]))


def _flight_width_m(widths: list[float], direction: str) -> float:
    """A flight's width (m) from its edges' seen ``widths`` (m, in travel order): the
    widest (wide flights close by run out of the view, obstacles hide parts of edges),
    among three or more of the edges within twice their median (a wall or a floor beyond
    at one edge's distance widens that edge alone). Descending, the floor's drop-off (the
    first edge) is left out where more are seen: it can run on past the flight (a
    gallery's edge)."""
    w = np.asarray(widths[1:] if direction == "down" and len(widths) >= 2 else widths)
    if len(w) >= 3:
        w = w[w <= 2.0 * np.median(w)]
    return float(w.max())


def _lateral_range(t: np.ndarray) -> tuple[float, float]:
    """The lateral extent (m) of an edge's points ``t``: 2nd to 98th percentile."""
    lo, hi = _quantiles(t, (0.02, 0.98))
    return lo, hi


def _slope(x: np.ndarray, y: np.ndarray, y_se: np.ndarray, shift_after: int | None = None
           ) -> tuple[float, float]:
    """Weighted least-squares slope of y on x and its standard error (the larger of the
    propagated per-point errors and the residual scatter). With ``shift_after``, the
    points after that index are offset by one more fitted constant (a landing)."""
    columns = [np.ones_like(x), x]
    if shift_after is not None:
        columns.append((np.arange(len(x)) > shift_after).astype(float))
    a = np.column_stack(columns)
    wts = 1.0 / y_se ** 2
    cov = np.linalg.inv(a.T @ (wts[:, None] * a))
    beta = cov @ (a.T @ (wts * y))
    se = np.sqrt(cov[1, 1])
    dof = len(x) - a.shape[1]
    if dof > 0:
        resid = y - a @ beta
        scatter = np.sqrt(np.sum(resid ** 2) / dof * np.linalg.inv(a.T @ a)[1, 1])
        se = max(se, scatter)
    return float(beta[1]), float(se)


def _evidence(n_edges: int, rise: float | None, run: float | None, edges: list[Edge]
              ) -> float:
    """A score (log-odds scale) of the evidence for a flight: edges seen, points on them
    and how well rise and run fit building norms (2R + T near 0.63 m); a drop-off deeper
    than a step (``rise`` None) counts as one edge."""
    score = -1.0 + 1.2 * min(n_edges, 4) + 0.4 * np.log1p(min(e.points for e in edges))
    if run is not None:
        score -= 8.0 * max(0.0, abs(2 * rise + run - 0.63) - 0.07)
    elif rise is not None and rise < 0.14:
        score -= 1.0
    return float(score)
