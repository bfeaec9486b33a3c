"""The experiment base every pipeline fills in: the sensing modes, the design's and trials' options and the
:class:`Experiment` protocol (the trial design, the campaign task of one trial, the table builder with the
paper's figures, the demo's trials). The pipelines register theirs in :mod:`drake_grasp.pipelines.registry`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:  # the registry stays light: the command line reads it before anything runs
    from drake_grasp.campaigns.campaign import Output, Spec


SENSING = ("realistic", "ideal")


@dataclass(frozen=True)
class DesignOptions:
    """Options of a pipeline's experiment design (each pipeline reads those it has)."""

    trials: int | None = None  # the first N trials of the design (None: all)
    dual_arm: int = 0  # trained-grasp: dual-arm trials after the design
    presentations: str = "paper"  # trained-grasp: "paper" (the experimenters') or "wide" (the whole workspace)
    # pose-class: a user's test lights, (name, YAML text of its LightParameters) each (none: the shipped three)
    test_lights: tuple[tuple[str, str], ...] = ()
    # grasp-rectangle: a user's object files (SDFormat or URDF) to pick in place of the paper's five (none: those)
    objects: tuple[str, ...] = ()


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
                resume: bool, device: str = "cpu") -> None: ...
