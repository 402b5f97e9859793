"""Sinks: where the reports of a run go. Each takes ``write(frame, report)`` per frame, in
frame order, and ``close()`` once at the end (also after an error or Ctrl-C, so that
what was written stays intact).

- :class:`JsonlSink`: one SPEC report a line, flushed per frame.
- :class:`SummarySink`: counts and timings, printed as a table at the end.
"""

from __future__ import annotations

import json
from collections import Counter
from typing import IO, Protocol

import numpy as np

from stairsense.types import LABELS, Frame, StairReport


class Sink(Protocol):
    def write(self, frame: Frame, report: StairReport) -> None: ...

    def close(self) -> None: ...


def report_line(report: StairReport) -> str:
    """A report as one compact JSON line (no newline)."""
    return json.dumps(report.to_dict(), separators=(",", ":"))


class JsonlSink:
    """SPEC reports as JSON Lines on ``stream``, each line flushed as it is written."""

    def __init__(self, stream: IO[str]):
        self.stream = stream

    def write(self, frame: Frame, report: StairReport) -> None:
        self.stream.write(report_line(report) + "\n")
        self.stream.flush()

    def close(self) -> None:
        self.stream.flush()


class SummarySink:
    """Frames per label, the stairs reported (median steps and riser, nearest first step)
    and the detector's time per frame; :meth:`summary` as a dict, :meth:`table` as text."""

    def __init__(self):
        self.labels: Counter = Counter()
        self.detect_ms: list[float] = []
        self.steps: list[int] = []
        self.risers_m: list[float] = []
        self.first_steps_m: list[float] = []

    def write(self, frame: Frame, report: StairReport) -> None:
        self.labels[report.label] += 1
        if "total" in report.timing_ms:
            self.detect_ms.append(float(report.timing_ms["total"]))
        s = report.stairs
        if s is not None:
            if s.num_steps is not None:
                self.steps.append(s.num_steps)
            if s.riser_height_m is not None:
                self.risers_m.append(s.riser_height_m)
            if s.first_step is not None:
                self.first_steps_m.append(s.first_step.distance_m)

    def close(self) -> None:
        pass

    def summary(self) -> dict:
        def median(values):
            return float(np.median(values)) if values else None

        return {"frames": sum(self.labels.values()),
                "labels": {label: self.labels[label] for label in LABELS},
                "median_num_steps": median(self.steps),
                "median_riser_height_m": median(self.risers_m),
                "nearest_first_step_m": min(self.first_steps_m) if self.first_steps_m else None,
                "detect_ms_median": median(self.detect_ms),
                "detect_ms_p95": (float(np.percentile(self.detect_ms, 95))
                                  if self.detect_ms else None)}

    def table(self) -> str:
        from stairsense.eval.tables import markdown_table, number

        s = self.summary()
        n = max(s["frames"], 1)
        rows = [[f"frames {label}", f"{count} ({100 * count / n:.0f} %)"]
                for label, count in s["labels"].items()]
        rows += [["median steps seen", number(s["median_num_steps"], 1)],
                 ["median riser, m", number(s["median_riser_height_m"], 3)],
                 ["nearest first step, m", number(s["nearest_first_step_m"], 2)],
                 ["detect ms per frame, median / p95",
                  f"{number(s['detect_ms_median'], 1)} / {number(s['detect_ms_p95'], 1)}"]]
        return markdown_table(["run summary", "value"], rows)
