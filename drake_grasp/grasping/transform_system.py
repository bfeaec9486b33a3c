"""The grasp-transform block as a LeafSystem.

``request`` (:class:`PlanRequest`, or None while the planner waits) -> ``targets`` (:class:`GraspTargets`, a
:class:`PlanFailure`, or None). What to grasp and how (the trial's task: e.g. the taught grasps X_OG of the
object and the arms that may take it) is an abstract parameter of the system's context, set per trial with
:meth:`GraspTransformSystem.set_task`, so one diagram serves every trial.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem

from drake_grasp.grasping.targets import GraspTransform


class GraspTransformSystem(LeafSystem):
    def __init__(self, transform: GraspTransform):
        super().__init__()
        self._transform = transform
        self._request = self.DeclareAbstractInputPort("request", AbstractValue.Make(None))
        self._task = self.DeclareAbstractParameter(AbstractValue.Make(None))
        self.DeclareAbstractOutputPort("targets", lambda: AbstractValue.Make(None), self._calc)

    @property
    def transform(self) -> GraspTransform:
        return self._transform

    def set_task(self, context: Context, task: object) -> None:
        """The trial's task into this system's ``context``."""
        context.get_mutable_abstract_parameter(self._task).set_value(task)

    def task(self, context: Context) -> object:
        return context.get_abstract_parameter(self._task).get_value()

    def _calc(self, context: Context, output: AbstractValue) -> None:
        request = self._request.Eval(context)
        output.set_value(None if request is None else self._transform.targets(request, self.task(context)))
