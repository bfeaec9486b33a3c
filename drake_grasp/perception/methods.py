"""The perception methods by name: one place that turns a pose method's name and options into an estimator,
its annotation and the object's symmetry (for scoring), and the grasp-rectangle method (a trained model's grasp
rectangles, :func:`rectangle_method`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np

from drake_grasp.catalogue import Symmetry, perception_methods
from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import PoseEstimate, RectangleDetection


class PoseEstimator(Protocol):
    def estimate(self, rgb: np.ndarray, depth: np.ndarray, camera: CameraModel) -> PoseEstimate: ...


@dataclass
class PoseMethod:
    name: str
    object_name: str
    estimator: PoseEstimator
    annotate: Callable[[np.ndarray, PoseEstimate, CameraModel], np.ndarray]
    symmetry: Symmetry


def make_method(method: str, object_name: str | None = None, texture: str | Path | None = None,
                size: tuple[float, float] | None = None, plane_offset_m: float = 0.0) -> PoseMethod:
    """``method`` for ``object_name`` (a shipped object), or for a user's planar ``texture`` of ``size``
    (width, height in metres) registered as a cover ``plane_offset_m`` above the object's frame."""
    if method == "color-markers":
        from drake_grasp.perception.markers import ColorMarkerPoseEstimator, MarkerTool, annotate

        if texture is not None:
            raise UserError("--texture registers a planar object: use it with --method homography")
        tool = MarkerTool.for_object(object_name or "wrench")
        return PoseMethod(method, tool.name, ColorMarkerPoseEstimator(tool), annotate, tool.symmetry)
    if method == "homography":
        from drake_grasp.perception.homography import HomographyPoseEstimator, PlanarTarget, annotate

        if texture is not None:
            if size is None:
                raise UserError("--texture needs --size WIDTH HEIGHT (metres)")
            target = PlanarTarget.from_file(texture, *size, name=object_name, plane_offset_m=plane_offset_m)
        else:
            target = PlanarTarget.for_object(object_name or "sticker_book")
        return PoseMethod(method, target.name, HomographyPoseEstimator(target), annotate, "none")
    raise UserError(f"unknown method '{method}' (known: {', '.join(perception_methods())})")


@dataclass
class RectangleMethod:
    """grasp-rectangle's perception on one frame: a trained model's best grasp rectangles (image pixels) that
    score at least the predictor's ``min_score``; valid when there is one."""

    predictor: Any  # drake_grasp.learning.rectangle_training.RectanglePredictor

    def detect(self, rgb: np.ndarray, depth: np.ndarray) -> RectangleDetection:
        found = self.predictor.predict(rgb, depth)
        if not found:
            return RectangleDetection.invalid(f"no grasp rectangle scores {self.predictor.min_score} or more")
        return RectangleDetection(valid=True, quality=found[0][1], rectangles=[r for r, _ in found],
                                  details={"scores": [s for _, s in found]})

    def to_json(self, detection: RectangleDetection) -> dict[str, Any]:
        """``{"valid", "rectangles": [{"x", "y", "theta", "w", "h", "score"}]}`` as ``perceive`` prints it."""
        from drake_grasp.learning.rectangle_training import rectangle_json

        out: dict[str, Any] = {"valid": detection.valid, "rectangles": [
            rectangle_json((r, s)) for r, s in zip(detection.rectangles, detection.details.get("scores", []))]}
        if not detection.valid:
            out["reason"] = detection.reason
        return out

    def annotate(self, rgb: np.ndarray, detection: RectangleDetection) -> np.ndarray:
        """The frame with the rectangles drawn, the best thickest."""
        from drake_grasp.visualization.images import draw_rectangle, draw_text

        image = rgb.copy()
        for k, r in reversed(list(enumerate(detection.rectangles))):
            draw_rectangle(image, r.corners(), thickness=2 if k == 0 else 1)
        return draw_text(image, f"{len(detection.rectangles)} grasp rectangles" if detection.valid
                         else detection.reason)


def rectangle_method(checkpoint: Path | None = None, *, top_k: int = 5, min_score: float = 0.1) -> RectangleMethod:
    """The grasp-rectangle method with ``checkpoint``'s model (the shipped compact one by default): up to
    ``top_k`` rectangles scoring at least ``min_score``."""
    from drake_grasp.learning.rectangle_training import SHIPPED, load_predictor

    return RectangleMethod(load_predictor(checkpoint or SHIPPED, top_k=top_k, min_score=min_score))
