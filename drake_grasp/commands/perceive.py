"""``drake-grasp perceive``: one perception method on recorded frames and a calibrated camera."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from drake_grasp.catalogue import RECTANGLE_METHOD
from drake_grasp.errors import UserError
from drake_grasp.io import write_png
from drake_grasp.perception.camera import CameraModel, read_depth, read_rgb
from drake_grasp.perception.methods import make_method


def run_perceive(method: str, *, rgb: Path, depth: Path, camera: Path, object_name: str | None = None,
                 texture: Path | None = None, size: tuple[float, float] | None = None,
                 checkpoint: Path | None = None, annotate_to: Path | None = None) -> dict[str, Any]:
    """Run ``method`` on the frames ``rgb`` and ``depth`` seen by the camera of ``camera`` (CAMERA.yaml); the
    result as ``perceive`` prints it (the method's JSON plus ``latency_ms``); the detection drawn into
    ``annotate_to`` when given."""
    model = CameraModel.from_yaml(camera)
    colour, depth_m = read_rgb(rgb), read_depth(depth)
    for path, image in ((rgb, colour), (depth, depth_m)):
        if image.shape[:2] != (model.height, model.width):
            raise UserError(f"{path}: image is {image.shape[1]}x{image.shape[0]}, "
                            f"the camera {camera} is {model.width}x{model.height}")
    if method == RECTANGLE_METHOD:
        from drake_grasp.learning.models.rectangle_predictor import rectangle_detector, rectangles_json
        from drake_grasp.perception.grasp_rectangles import annotate

        if object_name or texture:
            raise UserError(f"--object and --texture are pose methods' options, not {RECTANGLE_METHOD}'s")
        estimator, to_json, extra = rectangle_detector(checkpoint), rectangles_json, {}
    else:
        if checkpoint:
            raise UserError(f"--checkpoint is {RECTANGLE_METHOD}'s option, not {method}'s")
        pose_method = make_method(method, object_name, texture, size)
        estimator, annotate, extra = pose_method.estimator, pose_method.annotate, {"object": pose_method.object_name}

        def to_json(estimate):
            return estimate.to_json()
    start = time.perf_counter()
    detection = estimator.estimate(colour, depth_m, model)
    result = to_json(detection) | {"latency_ms": round((time.perf_counter() - start) * 1000, 3), **extra}
    if annotate_to is not None:
        write_png(annotate_to, annotate(colour, detection, model))
    return result
