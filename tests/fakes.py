"""Test doubles of detection methods for the detect, eval and bench commands: fixed labels
and timings, so that the scores they get follow from the truth alone."""

from stairsense.types import FirstStep, StairModel, StairReport


class ConstantDetector:
    """Reports ``label`` for every frame, with fixed geometry, confidence and timings."""

    name, label, confidence = "fake-up", "up", 0.8
    total_ms, stage_ms = 2.0, 1.5  # timing_ms "total" and "fake_stage"

    def detect(self, frame):
        stairs = None if self.label == "none" else StairModel(
            self.label, num_steps=3, riser_height_m=0.17, tread_depth_m=0.28, width_m=1.0,
            first_step=FirstStep(distance_m=2.0, heading_deg=0.0, rise_m=0.17))
        return StairReport(label=self.label, method=self.name, stairs=stairs,
                           confidence=self.confidence, source=frame.source, frame=frame.index,
                           timing_ms={"total": self.total_ms, "fake_stage": self.stage_ms})


class ConstantNoneDetector(ConstantDetector):
    name, label, confidence = "fake-none", "none", 0.6
