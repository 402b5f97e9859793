"""The one interface every stair detection method implements."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from stairsense.types import Frame, StairReport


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
