"""Stair detection methods, all behind the :class:`~stairsense.methods.base.Detector`
protocol. :data:`METHODS` maps a method name to the class that implements it."""

from __future__ import annotations

from stairsense.methods.base import Detector
from stairsense.methods.geometric import GeometricDetector
from stairsense.methods.hough_profile import HoughProfileDetector, HoughProfilePaperDetector
from stairsense.methods.pointnet import PointNetDetector, PointNetLevelledDetector

METHODS: dict[str, type] = {cls.name: cls for cls in (
    GeometricDetector, HoughProfileDetector, HoughProfilePaperDetector, PointNetDetector,
    PointNetLevelledDetector)}


def get_detector(name: str, **params) -> Detector:
    """A detector of method ``name`` built with ``params``; ValueError names the choices."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; choose from {', '.join(sorted(METHODS))}")
    return METHODS[name](**params)


__all__ = ["METHODS", "Detector", "GeometricDetector", "HoughProfileDetector",
           "HoughProfilePaperDetector", "PointNetDetector", "PointNetLevelledDetector",
           "get_detector"]
