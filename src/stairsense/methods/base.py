"""The one interface every stair detection method implements, and what they share."""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from stairsense.types import Frame, StairModel, StairReport


@runtime_checkable
class Detector(Protocol):
    """A stair detection method: one frame in, one SPEC report out.

    ``name`` is the report's ``method``. ``detect`` fills ``timing_ms`` with ``total`` (wall
    time of this call, ms) and optionally one entry per stage; it sets ``source`` and
    ``frame`` from the frame. A frame the method cannot use (all invalid, looking at the
    sky) gives ``label == "none"`` with ``extra["reason"]``, not an exception. Parameters
    go to ``__init__``; ``detect`` keeps no state between frames.
    """

    name: str

    def detect(self, frame: Frame) -> StairReport: ...


class StageClock:
    """Wall-clock times of one ``detect`` call, in ms, for ``StairReport.timing_ms``.

    ``lap(stage)`` records the time since the previous lap (or since the clock started);
    ``finish()`` adds ``total`` and returns the dict.
    """

    def __init__(self):
        self.start = self._since = time.perf_counter()
        self.timing_ms: dict[str, float] = {}

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.timing_ms[stage] = (now - self._since) * 1e3
        self._since = now

    def finish(self) -> dict[str, float]:
        self.timing_ms["total"] = (time.perf_counter() - self.start) * 1e3
        return self.timing_ms


def none_report(method: str, frame: Frame, reason: str, timing_ms: dict[str, float],
                confidence: float | None = None, camera_height_m: float | None = None,
                **extra) -> StairReport:
    """The ``none`` report of a frame the method could not use, ``reason`` in ``extra``."""
    return StairReport(label="none", method=method, confidence=confidence,
                       source=frame.source or None, frame=frame.index,
                       camera_height_m=camera_height_m, timing_ms=timing_ms,
                       extra={"reason": reason, **extra})


def label_report(method: str, frame: Frame, label: str, confidence: float,
                 timing_ms: dict[str, float], **extra) -> StairReport:
    """The report of a method that only classifies: ``label`` with its ``confidence`` (a
    probability) and, for stairs, ``stairs.direction`` alone; ``extra`` as given."""
    return StairReport(label=label, method=method,
                       stairs=None if label == "none" else StairModel(direction=label),
                       confidence=float(np.clip(confidence, 0.0, 1.0)),
                       source=frame.source or None, frame=frame.index, timing_ms=timing_ms,
                       extra=extra)


def shipped_model_path(name: str) -> Path:
    """The model file ``name`` the package ships in ``stairsense/methods/models`` (the
    README gives the commands that made each)."""
    return Path(str(resources.files("stairsense.methods") / "models" / name))
