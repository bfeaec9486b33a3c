"""Which known object a frame shows: every known object's pose method on the frame, the best valid estimate.

A robot that has been taught several objects is not told which one it is shown. Each object's method looks
for its own evidence (a tool's two colour markers at its own span; a book's cover, matched by homography), so
a method fails on another object's frame; where several find theirs, the highest ``quality`` wins. The estimate
names the object it recognised (``details["object"]``) and every method's answer (``details["recognition"]``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import PoseEstimate
from drake_grasp.perception.methods import PoseMethod


class Recogniser:
    """A pose estimator over ``methods`` (one per known object, by their ``object_name``)."""

    def __init__(self, methods: Sequence[PoseMethod]):
        names = [m.object_name for m in methods]
        if not names or len(set(names)) != len(names):
            raise UserError(f"recognition needs known objects of distinct names (got: {', '.join(names) or 'none'})")
        self.methods = {m.object_name: m for m in methods}

    def estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> PoseEstimate:
        answers = {name: method.estimator.estimate(rgb, depth, camera) for name, method in self.methods.items()}
        said = {name: round(float(e.quality), 4) if e.valid else e.reason for name, e in answers.items()}
        valid = {name: e for name, e in answers.items() if e.valid}
        if not valid:
            return PoseEstimate.invalid("no known object: " + "; ".join(f"{n}: {r}" for n, r in said.items()),
                                        recognition=said)
        name = max(valid, key=lambda n: valid[n].quality)
        best = valid[name]
        return PoseEstimate(True, best.quality, "", {**best.details, "object": name, "recognition": said}, best.X_WO)

    def annotate(self, rgb: np.ndarray, estimate: PoseEstimate, camera: CameraModel, *, row: int = 0) -> np.ndarray:
        """The recognised object's method's drawing, captioned on ``row`` (the first method's when nothing was
        recognised)."""
        method = self.methods.get(estimate.details.get("object"), next(iter(self.methods.values())))
        return method.annotate(rgb, estimate, camera, row=row)
