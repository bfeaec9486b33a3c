"""The perception methods by name: one place that turns a pose method's name and options into an estimator,
its annotation and the object's symmetry (for scoring), and the grasp-rectangle method (a trained model's grasp
rectangles, :func:`rectangle_detector`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np

from drake_grasp.catalogue import Symmetry, perception_methods
from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import PoseEstimate, RectangleDetection
from drake_grasp.perception.grasp_rectangles import RectangleGraspDetector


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



def rectangle_detector(checkpoint: Path | None = None, *, top_k: int = 5,
                       min_score: float = 0.1) -> RectangleGraspDetector:
    """The grasp-rectangle method: grasp-rectangle's perception block's detector with ``checkpoint``'s model (the
    shipped compact one by default), looking anywhere in the frame: up to ``top_k`` rectangles scoring at least
    ``min_score``."""
    from drake_grasp.learning.rectangle_training import SHIPPED, load_predictor

    return RectangleGraspDetector(load_predictor(checkpoint or SHIPPED), top_k=top_k, min_score=min_score)


def rectangles_json(detection: RectangleDetection) -> dict[str, Any]:
    """``{"valid", "rectangles": [{"x", "y", "theta", "w", "h", "score"}]}`` (pixels, theta in rad, w the opening
    and h the jaw as Cornell's), as ``perceive`` prints a grasp-rectangle detection."""
    from drake_grasp.learning.rectangle_training import rectangle_json

    out: dict[str, Any] = {"valid": detection.valid, "rectangles": [
        rectangle_json((r, s)) for r, s in zip(detection.rectangles, detection.details.get("scores", []))]}
    if not detection.valid:
        out["reason"] = detection.reason
    return out
