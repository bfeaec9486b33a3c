"""Grasp-rectangle perception (paper 002): a network predicts 5-D grasp rectangles on the camera's colour and depth
frame; the best ones, within the region the robot can reach, are its detection.

The network is any :class:`RectanglePredictor` (:func:`drake_grasp.learning.training.rectangle_nets.load_predictor`
loads a trained one): colour and depth in, scored rectangles in full-image pixels out. Nothing here reads the
simulator; the region of interest is the robot's reachable bench as the calibrated camera sees it.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import RectangleDetection
from drake_grasp.perception.drawing import draw_rectangle, draw_text
from drake_grasp.perception.rectangles import GraspRectangle


class RectanglePredictor(Protocol):
    def predict(self, rgb: np.ndarray, depth: np.ndarray, *,
                focal_px: float | None = None) -> list[tuple[GraspRectangle, float]]: ...


class RectangleGraspDetector:
    """The perception block's estimator: the predictor's rectangles (best first) whose centres fall in ``roi``
    (HxW bool; None: anywhere) and score at least ``min_score``, at most ``top_k`` of them; invalid when none."""

    def __init__(self, predictor: RectanglePredictor, *, roi: np.ndarray | None = None, top_k: int = 5,
                 min_score: float = 0.1):
        self.predictor = predictor
        self.roi = roi
        self.top_k = top_k
        self.min_score = min_score

    def _inside(self, rectangle: GraspRectangle) -> bool:
        if self.roi is None:
            return True
        row, col = int(round(rectangle.y)), int(round(rectangle.x))
        return 0 <= row < self.roi.shape[0] and 0 <= col < self.roi.shape[1] and bool(self.roi[row, col])

    def estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> RectangleDetection:
        predicted = self.predictor.predict(np.ascontiguousarray(rgb[:, :, :3]), depth,
                                           focal_px=camera.focal_px)
        kept = [(r, s) for r, s in predicted if s >= self.min_score and self._inside(r)][:self.top_k]
        if not kept:
            best = f" (best score {predicted[0][1]:.2f})" if predicted else ""
            return RectangleDetection.invalid(f"no grasp rectangle in the workspace{best}",
                                              predicted=len(predicted))
        return RectangleDetection(valid=True, quality=float(kept[0][1]), rectangles=[r for r, _ in kept],
                                  details={"scores": [round(float(s), 4) for _, s in kept],
                                           "predicted": len(predicted)})


def annotate(rgb: np.ndarray, detection: RectangleDetection, camera: CameraModel, *, row: int = 0) -> np.ndarray:
    """The detection's rectangles drawn on ``rgb`` (the best thicker), and on caption row ``row`` its score or why
    it is invalid."""
    out = np.ascontiguousarray(rgb[:, :, :3]).copy()
    rectangles = getattr(detection, "rectangles", [])
    for k, rectangle in reversed(list(enumerate(rectangles))):
        draw_rectangle(out, rectangle.corners(), thickness=2 if k == 0 else 1)
    text = f"best score {detection.quality:.2f}" if detection.valid else f"no grasp: {detection.reason}"
    return draw_text(out, text, row)
