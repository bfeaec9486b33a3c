"""Perception as a Drake LeafSystem: images and camera pose in, the pose estimate out."""

from __future__ import annotations

import time

from pydrake.common.value import AbstractValue, Value
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, LeafSystem, ValueProducer
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from drake_grasp.perception.camera import CameraModel, depth_with_gaps
from drake_grasp.perception.detections import PoseEstimate
from drake_grasp.perception.methods import PoseEstimator
from drake_grasp.profiling import Stopwatch


class PoseEstimatorSystem(LeafSystem):
    """Runs a pose estimator on a camera's images.

    Inputs ``color_image`` (ImageRgba8U), ``depth_image`` (ImageDepth32F), ``X_WC`` (the camera's pose as the
    robot knows it); output ``estimate`` (a :class:`PoseEstimate`: ``valid``, ``X_WO``, ``quality``, ``reason``). The estimate is computed once per new input (the
    images change at the camera's frame rate) and cached; ``latency_s`` in its details is the time the
    estimator took.
    """

    def __init__(self, estimator: PoseEstimator, camera: CameraModel, stopwatch: Stopwatch | None = None):
        super().__init__()
        self._stopwatch = stopwatch or Stopwatch()  # its seconds: "perception" (the renders its inputs pull apart)
        self._estimator = estimator
        self._camera = camera
        self._color = self.DeclareAbstractInputPort("color_image", Value(ImageRgba8U(camera.width, camera.height)))
        self._depth = self.DeclareAbstractInputPort("depth_image", Value(ImageDepth32F(camera.width, camera.height)))
        self._X_WC = self.DeclareAbstractInputPort("X_WC", Value(RigidTransform()))
        self._cache = self.DeclareCacheEntry(
            "pose estimate",
            ValueProducer(allocate=lambda: AbstractValue.Make(PoseEstimate.invalid("no image yet")),
                          calc=self._calc_estimate),
            {self.all_input_ports_ticket()},
        )
        self.DeclareAbstractOutputPort("estimate", lambda: AbstractValue.Make(PoseEstimate.invalid("")),
                                       lambda c, o: o.set_value(self._estimate(c)), {self._cache.ticket()})

    def _estimate(self, context: Context) -> PoseEstimate:
        return self._cache.Eval(context)

    def _calc_estimate(self, context: Context, value: AbstractValue) -> None:
        with self._stopwatch.measure("perception"):
            self._run(context, value)

    def _run(self, context: Context, value: AbstractValue) -> None:
        rgb = self._color.Eval(context).data[:, :, :3]
        depth = self._depth.Eval(context).data[:, :, 0]
        camera = self._camera.with_pose(self._X_WC.Eval(context))
        start = time.perf_counter()
        estimate = self._estimator.estimate(rgb, depth_with_gaps(depth), camera)
        estimate.details["latency_s"] = time.perf_counter() - start
        value.set_value(estimate)
