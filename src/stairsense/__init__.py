"""stairsense: real-time stair perception for depth cameras (Intel RealSense D435/D435i)."""

from stairsense.errors import InputError
from stairsense.types import (
    CameraIntrinsics,
    FirstStep,
    Frame,
    StairModel,
    StairReport,
    Step,
)

__version__ = "0.1.0"

__all__ = ["CameraIntrinsics", "FirstStep", "Frame", "InputError", "StairModel", "StairReport",
           "Step", "__version__"]
