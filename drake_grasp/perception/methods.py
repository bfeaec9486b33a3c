"""The perception methods by name: one place that turns a pose method's name and options into an estimator,
its annotation and the object's symmetry (for scoring). The grasp-rectangle method (a trained model's grasp
rectangles) is :func:`drake_grasp.learning.models.rectangle_predictor.rectangle_detector`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Protocol

import numpy as np

from drake_grasp.catalogue import Symmetry, perception_methods
from drake_grasp.errors import UserError
from drake_grasp.perception.camera import CameraModel
from drake_grasp.perception.detections import PoseEstimate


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
