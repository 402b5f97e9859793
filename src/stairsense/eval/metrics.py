"""Scores of predicted stair reports against the truth: pure functions, plain dicts.

Every scoring function takes ``pairs``, one ``(predicted, truth)`` pair of
:class:`~stairsense.types.StairReport` per frame, and returns a dict of Python numbers,
strings, lists and ``None`` (a score that is undefined, e.g. the precision of a label never
predicted) that ``json.dump`` writes as it is (``allow_nan=False`` too). Units are in the
key names: ``_cm``, ``_deg``, ``_ms``; fractions (accuracy, rates) lie in [0, 1].
"""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from stairsense.types import LABELS, StairModel, StairReport

Pair = tuple[StairReport, StairReport]

# Bands of the true first-step distance (m): <1, 1-2, 2-3, 3-4, 4-5, >=5.
DISTANCE_BAND_EDGES_M = (1.0, 2.0, 3.0, 4.0, 5.0)
# First-step distance errors are also reported for stairs this near (m), where they matter.
NEAR_DISTANCE_M = 3.0
CALIBRATION_BINS = 10
NO_STAIRS = "none"  # the group of truth-none frames in the distance bands
UNKNOWN = "unknown"  # the group of frames whose truth lacks the grouping field
M_TO_CM = 100.0


def _ratio(numerator, denominator) -> float | None:
    return None if denominator == 0 else float(numerator) / float(denominator)


def confusion_matrix(pairs: Sequence[Pair]) -> dict:
    """Frame counts per (true, predicted) label: ``matrix[i][j]`` counts the frames of true
    label ``labels[i]`` predicted as ``labels[j]``."""
    index = {label: i for i, label in enumerate(LABELS)}
    matrix = np.zeros((len(LABELS), len(LABELS)), dtype=int)
    for predicted, truth in pairs:
        matrix[index[truth.label], index[predicted.label]] += 1
    return {"labels": list(LABELS), "rows": "truth", "columns": "predicted",
            "matrix": matrix.tolist()}


def scene_family(truth: StairReport) -> str:
    """The simulator's scene family of a true report (``extra["truth"]["family"]``)."""
    info = truth.extra.get("truth")
    family = info.get("family") if isinstance(info, Mapping) else None
    return str(family) if family is not None else UNKNOWN


def distance_band_names(edges_m: Sequence[float] = DISTANCE_BAND_EDGES_M) -> list[str]:
    """``["<1 m", "1-2 m", ..., ">=5 m"]`` for the band edges ``edges_m``."""
    inner = [f"{low:g}-{high:g} m" for low, high in itertools.pairwise(edges_m)]
    return [f"<{edges_m[0]:g} m", *inner, f">={edges_m[-1]:g} m"]


def distance_band(truth: StairReport, edges_m: Sequence[float] = DISTANCE_BAND_EDGES_M) -> str:
    """The band of the true first-step distance; ``"none"`` for frames without stairs,
    ``"unknown"`` for stairs without a first step."""
    if truth.stairs is None:
        return NO_STAIRS
    if truth.stairs.first_step is None:
        return UNKNOWN
    band = bisect.bisect_right(edges_m, truth.stairs.first_step.distance_m)
    return distance_band_names(edges_m)[band]


def accuracy_by(pairs: Sequence[Pair], group_of: Callable[[StairReport], str],
                order: Sequence[str] = ()) -> dict[str, dict]:
    """Per group of the true report (``group_of(truth)``): frames and label accuracy. Groups
    named in ``order`` come first in that order, the others after them, sorted."""
    correct: dict[str, list[bool]] = {}
    for predicted, truth in pairs:
        correct.setdefault(group_of(truth), []).append(predicted.label == truth.label)
    rank = {name: i for i, name in enumerate(order)}
    names = sorted(correct, key=lambda name: (rank.get(name, len(rank)), name))
    return {name: {"frames": len(correct[name]),
                   "accuracy": _ratio(sum(correct[name]), len(correct[name]))}
            for name in names}


OPERATING_THRESHOLDS = (0.5, 0.7, 0.9)


def operating_points(pairs: Sequence[Pair],
                     thresholds: Sequence[float] = OPERATING_THRESHOLDS) -> list[dict]:
    """What a user who acts only on stairs reports of ``confidence >= t`` gets, per
    threshold ``t``: ``false_alarm_rate`` (share of the truth-none frames with such a
    report) and ``stairs_recall`` (share of the truth up / down frames with such a report
    in the right direction). A stairs report without a confidence counts at every
    threshold."""
    none = [p for p, t in pairs if t.label == "none"]
    stairs = [(p, t) for p, t in pairs if t.label != "none"]

    def acted(report: StairReport, threshold: float) -> bool:
        return report.label != "none" and (report.confidence is None
                                           or report.confidence >= threshold)

    return [{"threshold": t,
             "false_alarm_rate": _ratio(sum(acted(p, t) for p in none), len(none)),
             "stairs_recall": _ratio(sum(acted(p, t) and p.label == tr.label
                                         for p, tr in stairs), len(stairs))}
            for t in thresholds]


def classification(pairs: Sequence[Pair]) -> dict:
    """3-class scores: accuracy; ``stairs_accuracy``, the share of the truth up / down
    frames labelled in their direction (the up/down accuracy of the papers that classify
    stairs frames only); per label precision, recall and frame counts; the
    confusion matrix; the false-alarm rate (share of truth-none frames reported as
    stairs); accuracy per scene family and per band of the true first-step distance."""
    confusion = confusion_matrix(pairs)
    matrix = np.asarray(confusion["matrix"])
    hits = np.diag(matrix)
    per_label = {label: {"precision": _ratio(hits[i], matrix[:, i].sum()),
                         "recall": _ratio(hits[i], matrix[i].sum()),
                         "truth_frames": int(matrix[i].sum()),
                         "predicted_frames": int(matrix[:, i].sum())}
                 for i, label in enumerate(LABELS)}
    none = LABELS.index("none")
    stairs = [LABELS.index("up"), LABELS.index("down")]
    return {"frames": len(pairs),
            "accuracy": _ratio(hits.sum(), matrix.sum()),
            "stairs_accuracy": _ratio(hits[stairs].sum(), matrix[stairs].sum()),
            "per_label": per_label,
            "confusion": confusion,
            "false_alarm_rate": _ratio(matrix[none].sum() - matrix[none, none],
                                       matrix[none].sum()),
            "operating_points": operating_points(pairs),
            "by_family": accuracy_by(pairs, scene_family),
            "by_distance": accuracy_by(pairs, distance_band,
                                       order=[*distance_band_names(), NO_STAIRS])}


def error_stats(errors: Sequence[float]) -> dict:
    """``frames``, ``mae`` (mean) and ``median`` of absolute errors (None when empty)."""
    if not errors:
        return {"frames": 0, "mae": None, "median": None}
    values = np.abs(np.asarray(errors, dtype=float))
    return {"frames": len(values), "mae": float(values.mean()),
            "median": float(np.median(values))}


def _first_step_distance_m(stairs: StairModel) -> float | None:
    return None if stairs.first_step is None else stairs.first_step.distance_m


def _first_step_heading_deg(stairs: StairModel) -> float | None:
    return None if stairs.first_step is None else stairs.first_step.heading_deg


# Geometry scored on stairs found in the right direction: name (unit last) -> (the value
# of a StairModel, factor from its unit to the name's unit).
GEOMETRY_ERRORS: dict[str, tuple[Callable[[StairModel], float | None], float]] = {
    "riser_height_cm": (lambda s: s.riser_height_m, M_TO_CM),
    "tread_depth_cm": (lambda s: s.tread_depth_m, M_TO_CM),
    "width_cm": (lambda s: s.width_m, M_TO_CM),
    "first_step_distance_cm": (_first_step_distance_m, M_TO_CM),
    "heading_deg": (_first_step_heading_deg, 1.0),
}


def _abs_errors(matched: Sequence[tuple[StairModel, StairModel]],
                value_of: Callable[[StairModel], float | None], scale: float) -> list[float]:
    """|predicted - true| x ``scale`` where both values are known."""
    errors = []
    for predicted, truth in matched:
        p, t = value_of(predicted), value_of(truth)
        if p is not None and t is not None:
            errors.append(abs(p - t) * scale)
    return errors


# Quantities whose reported one-sigma uncertainty is scored: name -> (value, its std).
UNCERTAINTIES: dict[str, tuple[Callable[[StairModel], float | None],
                               Callable[[StairModel], float | None]]] = {
    "riser_height": (lambda s: s.riser_height_m, lambda s: s.riser_height_std_m),
    "tread_depth": (lambda s: s.tread_depth_m, lambda s: s.tread_depth_std_m),
}


def uncertainty_coverage(matched: Sequence[tuple[StairModel, StairModel]],
                         value_of: Callable[[StairModel], float | None],
                         std_of: Callable[[StairModel], float | None]) -> dict:
    """How honest a reported standard deviation is: over the (predicted, true) models
    where the prediction gives the value and a positive std and the truth the value, the
    fractions of errors within one and two stds (about 0.683 and 0.954 for honest
    Gaussian errors; far less for stds that leave errors out)."""
    z = []
    for predicted, truth in matched:
        p, sd, t = value_of(predicted), std_of(predicted), value_of(truth)
        if p is not None and t is not None and sd is not None and sd > 0:
            z.append(abs(p - t) / sd)
    z_abs = np.asarray(z, dtype=float)
    return {"frames": len(z_abs),
            "within_one_std": _ratio(np.count_nonzero(z_abs <= 1.0), len(z_abs)),
            "within_two_std": _ratio(np.count_nonzero(z_abs <= 2.0), len(z_abs))}


def geometry_errors(pairs: Sequence[Pair]) -> dict:
    """Absolute errors of the stair model on frames where truth and prediction are stairs
    of the same direction (``frames``): per quantity of :data:`GEOMETRY_ERRORS` (each on
    the frames where both values are known), the first-step distance and heading again on
    stairs at most :data:`NEAR_DISTANCE_M` away, the riser height per direction, the fraction
    of frames with the exact step count, and the coverage of the reported stds
    (:func:`uncertainty_coverage`, per quantity of :data:`UNCERTAINTIES`)."""
    matched = [(p.stairs, t.stairs) for p, t in pairs
               if t.stairs is not None and p.label == t.label]
    errors = {name: error_stats(_abs_errors(matched, value_of, scale))
              for name, (value_of, scale) in GEOMETRY_ERRORS.items()}
    near = [(p, t) for p, t in matched
            if t.first_step is not None and t.first_step.distance_m <= NEAR_DISTANCE_M]
    errors[f"first_step_distance_within_{NEAR_DISTANCE_M:g}m_cm"] = error_stats(
        _abs_errors(near, _first_step_distance_m, M_TO_CM))
    errors[f"heading_within_{NEAR_DISTANCE_M:g}m_deg"] = error_stats(
        _abs_errors(near, _first_step_heading_deg, 1.0))
    riser_of, riser_scale = GEOMETRY_ERRORS["riser_height_cm"]
    by_direction = {direction: {"riser_height_cm": error_stats(_abs_errors(
        [(p, t) for p, t in matched if t.direction == direction], riser_of, riser_scale))}
        for direction in ("up", "down")}
    counted = [(p.num_steps, t.num_steps) for p, t in matched
               if p.num_steps is not None and t.num_steps is not None]
    return {"frames": len(matched), **errors, "by_direction": by_direction,
            "num_steps_exact": {"frames": len(counted),
                                "fraction": _ratio(sum(p == t for p, t in counted),
                                                   len(counted))},
            "uncertainty": {name: uncertainty_coverage(matched, value_of, std_of)
                            for name, (value_of, std_of) in UNCERTAINTIES.items()}}


def calibration(pairs: Sequence[Pair], n_bins: int = CALIBRATION_BINS) -> dict:
    """Reliability of the reported confidence, over the frames that report one.

    Bin k holds confidences in [k / n_bins, (k + 1) / n_bins) (the last bin includes 1);
    per bin: frame count, mean confidence and the fraction of correct labels (None when
    empty). ``expected_calibration_error``: the frame-weighted mean over bins of
    |fraction correct - mean confidence|.
    """
    scored = [(p.confidence, p.label == t.label) for p, t in pairs if p.confidence is not None]
    confidence = np.array([c for c, _ in scored], dtype=float)
    correct = np.array([ok for _, ok in scored], dtype=float)
    bin_of = np.minimum((confidence * n_bins).astype(int), n_bins - 1)
    bins, ece = [], 0.0
    for k in range(n_bins):
        inside = bin_of == k
        frames = int(inside.sum())
        mean_confidence = float(confidence[inside].mean()) if frames else None
        accuracy = float(correct[inside].mean()) if frames else None
        if frames:
            ece += frames / len(scored) * abs(accuracy - mean_confidence)
        bins.append({"low": k / n_bins, "high": (k + 1) / n_bins, "frames": frames,
                     "mean_confidence": mean_confidence, "accuracy": accuracy})
    return {"frames": len(scored), "bins": bins,
            "expected_calibration_error": ece if scored else None}


def timing_summary(timings: Sequence[Mapping[str, float]]) -> dict[str, dict]:
    """Per timing entry (``total`` first, then the stages in the order first seen): the
    frames that report it, its median and 95th percentile in ms."""
    values: dict[str, list[float]] = {}
    for timing in timings:
        for stage, ms in timing.items():
            values.setdefault(stage, []).append(float(ms))
    stages = sorted(values, key=lambda stage: stage != "total")
    return {stage: {"frames": len(values[stage]), "median_ms": float(np.median(values[stage])),
                    "p95_ms": float(np.percentile(values[stage], 95))} for stage in stages}


def evaluate(pairs: Sequence[Pair]) -> dict:
    """All scores of one method on one data set (see the functions for each block)."""
    return {"frames": len(pairs),
            "classification": classification(pairs),
            "geometry": geometry_errors(pairs),
            "calibration": calibration(pairs),
            "latency_ms": timing_summary([p.timing_ms for p, _ in pairs])}
