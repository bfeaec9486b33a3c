"""The pipeline registry: what ``demo``, ``reproduce``, ``bench`` and the command line know of each pipeline.

A :class:`Pipeline` names its paper, robot and scenarios and points at its :class:`Experiment` (the trial design,
the campaign task of one trial, the table builder with the paper's figures, the demo's trials), imported only
when a command runs it, so the command line starts fast. A pipeline without an experiment yet is toured
(its stations simulated) by ``demo`` and refused by ``reproduce``.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from drake_grasp.errors import UserError

if TYPE_CHECKING:  # the registry stays light: the command line reads it before anything runs
    from drake_grasp.experiments.campaign import Output, Spec

SENSING = ("realistic", "ideal")


@dataclass(frozen=True)
class DesignOptions:
    """Options of a pipeline's experiment design (each pipeline reads those it has)."""

    trials: int | None = None  # the first N trials of the design (None: all)
    dual_arm: int = 0  # trained-grasp: dual-arm trials after the design
    presentations: str = "paper"  # trained-grasp: "paper" (the experimenters') or "wide" (the whole workspace)


@dataclass(frozen=True)
class TrialOptions:
    """How each trial of a campaign runs."""

    seed: int = 0
    sensing: str = "realistic"  # "realistic" | "ideal"
    keep_files: bool = False  # recordings and annotated frames (demo)
    live: Any = None  # a Meshcat to draw in (demo --meshcat), this process only


class Experiment(Protocol):
    """A pipeline's experiment: every method works from plain records, so reports rebuild from files."""

    def design(self, options: DesignOptions) -> list[Spec]: ...

    def demo_design(self, trials: int) -> list[Spec]: ...

    def trial(self, spec: Spec, options: TrialOptions) -> Output: ...

    def failed(self, spec: Spec, reason: str, seed: int, sensing: str) -> dict[str, Any]: ...

    def diagram_dot(self, spec: Spec, sensing: str) -> str: ...

    def report(self, records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]: ...


class PreparedExperiment(Experiment, Protocol):
    """An experiment with work before its trials (pose-class: Table I's database and evaluation), which
    ``reproduce`` runs first (not with ``--report-only``)."""

    def prepare(self, out: Path, seed: int, options: DesignOptions, *, workers: int, backend: str,
                resume: bool) -> None: ...


@dataclass(frozen=True)
class Pipeline:
    name: str
    paper: str
    robot: str
    scenarios: tuple[str, ...]
    experiment: str | None = None  # "module:attribute" of its Experiment
    dataset: str | None = None  # "module:attribute" of its dataset generator (out, seed, workers, backend, resume, limit)
    learning: str | None = None  # the module of its model's train(), evaluate() and SHIPPED checkpoint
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

    def load_learning(self):
        """The module that trains and evaluates the pipeline's model, or a user error naming the pipeline."""
        if self.learning is None:
            raise UserError(f"{self.name}: no model to train or evaluate yet")
        return _resolve(self.learning)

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
             experiment="drake_grasp.experiments.trained_grasp_experiment:EXPERIMENT", default_dual_arm=5,
             presentations=("paper", "wide")),
    Pipeline("pose-class", "Yu et al.: K-means segmentation and an MPCNN over 44 pose classes", "lwa4d",
             ("lwa4d_table",), experiment="drake_grasp.experiments.pose_class_experiment:EXPERIMENT",
             dataset="drake_grasp.experiments.pose_database:run_dataset",
             learning="drake_grasp.learning.pose_training"),
    Pipeline("grasp-rectangle", "a CNN's 5-D grasp rectangles on RG-D images, a low-cost 5-DOF arm", "arm5",
             ("arm5_bench",), experiment="drake_grasp.experiments.grasp_rectangle_experiment:EXPERIMENT",
             dataset="drake_grasp.experiments.rectangle_dataset:run_dataset",
             learning="drake_grasp.learning.rectangle_training"),
)}


def pipeline(name: str) -> Pipeline:
    if name not in PIPELINES:
        raise UserError(f"unknown pipeline '{name}' (known: {', '.join(PIPELINES)})")
    return PIPELINES[name]


def names(with_experiment: bool = False) -> Sequence[str]:
    """The registered pipelines' names (``with_experiment``: only those whose experiment has landed)."""
    return [p.name for p in PIPELINES.values() if p.experiment is not None or not with_experiment]
