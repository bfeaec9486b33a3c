"""The pipeline registry, one line per pipeline: what ``demo``, ``reproduce``, ``bench`` and the command line know
of each pipeline.

A :class:`Pipeline` names its paper, robot and scenarios and points at its
:class:`~drake_grasp.trials.experiment.Experiment`, imported only when a command runs it, so the command line
starts fast. A pipeline without an experiment yet is toured (its stations simulated) by ``demo`` and refused by
``reproduce``. :func:`register` adds a user's pipeline (a fourth one: ``docs/new_pipeline.md``).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from drake_grasp.errors import UserError

if TYPE_CHECKING:  # the registry stays light: the command line reads it before anything runs
    from drake_grasp.trials.experiment import Experiment


@dataclass(frozen=True)
class Pipeline:
    name: str
    paper: str
    robot: str
    scenarios: tuple[str, ...]
    experiment: str | None = None  # "module:attribute" of its Experiment
    dataset: str | None = None  # "module:attribute" of its dataset generator (out, seed, workers, backend, resume, limit)
    training: str | None = None  # the module of its model's train()
    evaluation: str | None = None  # the module of its model's evaluate(), summary(), PLOTS and SHIPPED checkpoint
    demo_trials: int = 3
    default_dual_arm: int = 0  # dual-arm trials a whole reproduce run adds
    presentations: tuple[str, ...] = ("paper",)  # the designs ``reproduce --presentations`` offers

    def load(self) -> Experiment | None:
        return None if self.experiment is None else _resolve(self.experiment)

    def load_dataset(self):
        """The pipeline's dataset generator, or a user error naming the pipeline."""
        if self.dataset is None:
            raise UserError(f"dataset {self.name}: not implemented yet")
        return _resolve(self.dataset)

    def load_training(self):
        """The module that trains the pipeline's model, or a user error naming the pipeline."""
        if self.training is None:
            raise UserError(f"{self.name}: no model to train yet")
        return _resolve(self.training)

    def load_evaluation(self):
        """The module that evaluates the pipeline's model, or a user error naming the pipeline."""
        if self.evaluation is None:
            raise UserError(f"{self.name}: no model to evaluate yet")
        return _resolve(self.evaluation)

    def load_or_fail(self, command: str) -> Experiment:
        experiment = self.load()
        if experiment is None:
            raise UserError(f"{command} {self.name}: not implemented yet")
        return experiment


def _resolve(reference: str) -> Any:
    """"package.module:attribute" -> the attribute, "package.module" -> the module (imported now)."""
    module, _, attribute = reference.partition(":")
    imported = importlib.import_module(module)
    return getattr(imported, attribute) if attribute else imported


PIPELINES: dict[str, Pipeline] = {p.name: p for p in (
    Pipeline("trained-grasp", "Chowdhury et al.: taught relative grasps X_OG, colour-marker and homography pose",
             "pr2", ("pr2_tripod", "pr2_hand", "pr2_dual"),
             experiment="drake_grasp.pipelines.trained_grasp.experiment:EXPERIMENT", default_dual_arm=5,
             presentations=("paper", "wide")),
    Pipeline("pose-class", "Yu et al.: K-means segmentation and an MPCNN over 44 pose classes", "lwa4d",
             ("lwa4d_table",), experiment="drake_grasp.pipelines.pose_class.experiment:EXPERIMENT",
             dataset="drake_grasp.pipelines.pose_class.database:run_dataset",
             training="drake_grasp.learning.training.mpcnn",
             evaluation="drake_grasp.learning.evaluation.mpcnn"),
    Pipeline("grasp-rectangle", "a CNN's 5-D grasp rectangles on RG-D images, a low-cost 5-DOF arm", "arm5",
             ("arm5_bench",), experiment="drake_grasp.pipelines.grasp_rectangle.experiment:EXPERIMENT",
             dataset="drake_grasp.pipelines.grasp_rectangle.dataset:run_dataset",
             training="drake_grasp.learning.training.rectangle_nets",
             evaluation="drake_grasp.learning.evaluation.rectangle_nets"),
)}


def register(entry: Pipeline) -> Pipeline:
    """Add a pipeline to the registry (a user's fourth one: ``docs/new_pipeline.md``); its name must be new."""
    if entry.name in PIPELINES:
        raise UserError(f"pipeline '{entry.name}' is already registered")
    PIPELINES[entry.name] = entry
    return entry


def pipeline(name: str) -> Pipeline:
    if name not in PIPELINES:
        raise UserError(f"unknown pipeline '{name}' (known: {', '.join(PIPELINES)})")
    return PIPELINES[name]


def names(with_experiment: bool = False) -> Sequence[str]:
    """The registered pipelines' names (``with_experiment``: only those whose experiment has landed)."""
    return [p.name for p in PIPELINES.values() if p.experiment is not None or not with_experiment]
