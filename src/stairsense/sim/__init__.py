"""RGB-D stair simulator with exact ground truth (needs the ``sim`` extra: Open3D).

Scenes (``scenes``) are built from meshes (``mesh``) with procedural materials
(``materials``), ray cast (``render``), passed through a sensor model (``sensor``) and
labelled (``truth``); ``generate`` samples whole frames and sequences, ``dataset`` writes
them in the SPEC formats.
"""

from stairsense.sim.generate import (
    CAMERA_PRESETS,
    PRESETS,
    SimFrame,
    iter_frames,
    render_frame,
    render_sequence,
)

__all__ = ["CAMERA_PRESETS", "PRESETS", "SimFrame", "iter_frames", "render_frame",
           "render_sequence"]
