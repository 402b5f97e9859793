"""Markdown-style tables (``| a | b |``) of evaluation metrics and benchmark results, ready
to paste into the README."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

MISSING = "-"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A pipe table with padded columns: the first left-aligned, the others right-aligned."""
    widths = [max(len(str(row[i])) for row in (header, *rows)) for i in range(len(header))]

    def line(cells: Sequence[str]) -> str:
        padded = [str(c).ljust(w) if i == 0 else str(c).rjust(w)
                  for i, (c, w) in enumerate(zip(cells, widths))]
        return "| " + " | ".join(padded) + " |"

    ruler = "|" + "|".join(("-" * (w + 1) + ("-" if i == 0 else ":"))
                           for i, w in enumerate(widths)) + "|"
    return "\n".join([line(header), ruler, *(line(row) for row in rows)])


def frames(n: int) -> str:
    """``"1 frame"``, ``"12 frames"``."""
    return f"{n} frame{'' if n == 1 else 's'}"


def percent(fraction: float | None) -> str:
    return MISSING if fraction is None else f"{100.0 * fraction:.1f} %"


def number(value: float | None, digits: int = 2) -> str:
    return MISSING if value is None else f"{value:.{digits}f}"


def _error_label(key: str, qualifier: str = "") -> tuple[str, str]:
    """``("riser height", "cm")`` for ``riser_height_cm`` (the unit is the last word)."""
    name, unit = key.rsplit("_", 1)
    return name.replace("_", " ") + (f", {qualifier}" if qualifier else ""), unit


def _error_rows(stats: Mapping, key: str, qualifier: str = "") -> list[tuple[str, str]]:
    name, unit = _error_label(key, qualifier)
    return [(f"{name}: MAE / median, {unit}",
             f"{number(stats['mae'])} / {number(stats['median'])}")]


def metric_rows(metrics: Mapping) -> list[tuple[str, str]]:
    """(row name, formatted value) for the scores of one method (``metrics.evaluate``)."""
    c, g = metrics["classification"], metrics["geometry"]
    rows = [("frames", str(metrics["frames"])), ("accuracy", percent(c["accuracy"])),
            ("up/down accuracy (truth up or down)", percent(c["stairs_accuracy"]))]
    for label, scores in c["per_label"].items():
        rows += [(f"precision {label}", percent(scores["precision"])),
                 (f"recall {label}", percent(scores["recall"]))]
    rows.append(("false-alarm rate (truth none)", percent(c["false_alarm_rate"])))
    rows += [(f"acting on confidence >= {op['threshold']:.1f}: false alarms / up-down recall",
              f"{percent(op['false_alarm_rate'])} / {percent(op['stairs_recall'])}")
             for op in c["operating_points"]]
    for kind, groups in (("family", c["by_family"]), ("first step", c["by_distance"])):
        rows += [(f"accuracy: {kind} {name} ({frames(group['frames'])})",
                  percent(group["accuracy"])) for name, group in groups.items()]
    rows.append(("stairs found in the right direction (frames)", str(g["frames"])))
    for key, stats in g.items():
        if isinstance(stats, Mapping) and "mae" in stats:
            rows += _error_rows(stats, key)
    for direction, block in g["by_direction"].items():
        for key, stats in block.items():
            rows += _error_rows(stats, key, direction)
    rows.append(("step count exact", percent(g["num_steps_exact"]["fraction"])))
    for name, cover in g["uncertainty"].items():
        label = f"{name.replace('_', ' ')} error within 1 / 2 reported std (honest: 68 / 95 %)"
        within = f"{percent(cover['within_one_std'])} / {percent(cover['within_two_std'])}"
        rows.append((label, within))
    rows.append(("expected calibration error",
                 number(metrics["calibration"]["expected_calibration_error"], 3)))
    for stage, timing in metrics["latency_ms"].items():
        rows += [(f"latency {stage}: median / p95, ms",
                  f"{number(timing['median_ms'], 1)} / {number(timing['p95_ms'], 1)}")]
    return rows


def metrics_table(metrics_by_method: Mapping[str, Mapping]) -> str:
    """Methods side by side: one row per metric, one column per method ("-" where a method
    lacks the row, e.g. a latency stage only another method has)."""
    values = {method: dict(metric_rows(m)) for method, m in metrics_by_method.items()}
    names = list(dict.fromkeys(name for rows in values.values() for name in rows))
    rows = [[name, *(v.get(name, MISSING) for v in values.values())] for name in names]
    return markdown_table(["metric", *metrics_by_method], rows)


def confusion_table(confusion: Mapping) -> str:
    """The confusion matrix: rows the true labels, columns the predicted ones."""
    labels = confusion["labels"]
    rows = [[f"truth {label}", *map(str, counts)]
            for label, counts in zip(labels, confusion["matrix"])]
    return markdown_table(["", *(f"predicted {label}" for label in labels)], rows)


def reliability_table(calibration: Mapping) -> str:
    """The non-empty confidence bins: frames, mean confidence, fraction correct."""
    rows = [[f"{b['low']:.1f}-{b['high']:.1f}", str(b["frames"]),
             number(b["mean_confidence"], 3), percent(b["accuracy"])]
            for b in calibration["bins"] if b["frames"]]
    return markdown_table(["confidence", "frames", "mean confidence", "correct"], rows)


def bench_table(resolutions: Mapping[str, Mapping]) -> str:
    """Per timing stage (rows) the median and p95 ms at each resolution (column pairs)."""
    stages = list(dict.fromkeys(s for r in resolutions.values() for s in r["stages_ms"]))
    header = ["stage"]
    for name, r in resolutions.items():
        header += [f"{name} ({frames(r['frames'])}) median ms", f"{name} p95 ms"]
    rows = []
    for stage in stages:
        row = [stage]
        for r in resolutions.values():
            timing = r["stages_ms"].get(stage)
            row += ([MISSING, MISSING] if timing is None
                    else [number(timing["median_ms"]), number(timing["p95_ms"])])
        rows.append(row)
    return markdown_table(header, rows)


def protocol_table(results: dict[str, dict], classes: tuple[str, ...]) -> str:
    """The paper's Table 1 layout: per classifier, overall and per-class accuracy of the
    70/30 split and of 10-fold cross validation."""
    names = {"up": "upstairs", "down": "downstairs", "none": "no stairs"}
    header = ["classifier"]
    for part in ("70/30", "10-fold CV"):
        header += [f"{part} overall"] + [f"{part} {names[c]}" for c in classes]
    header.append("CV fold mean ± sd")
    rows = []
    for name, r in results.items():
        row = [name]
        for part in ("holdout", "cross_validation"):
            row += [percent(r[part]["overall"])] + [percent(r[part][c]) for c in classes]
        cv = r["cross_validation"]
        row.append(f"{100 * cv['fold_mean']:.1f} ± {100 * cv['fold_std']:.1f} %")
        rows.append(row)
    return markdown_table(header, rows)
