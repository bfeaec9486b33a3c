"""The experiment skeleton the pipelines share: one trial with or without its files, the error record of a
trial that raised, the paper's design cut to its first N trials, the demo's trials, the trial diagram's Graphviz.

A pipeline's experiment subclasses :class:`TrialExperiment` and gives what is its own: ``demo_trials``,
:meth:`~TrialExperiment.paper_design`, :meth:`~TrialExperiment.run_trial`, :meth:`~TrialExperiment.error_result`,
:meth:`~TrialExperiment.trial_diagram` and :meth:`~TrialExperiment.report` (the
:class:`~drake_grasp.trials.experiment.Experiment` protocol is then complete).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram

from drake_grasp.campaigns.campaign import Output, Spec
from drake_grasp.trials.experiment import DesignOptions, TrialOptions
from drake_grasp.trials.runner import TrialFigures, recorded_output
from drake_grasp.visualization.meshcat import new_meshcat

# How deep diagram.dot draws the trial diagram: 2 opens the station, so the plant, the scene graph, the cameras
# and the drivers show beside the perception, grasp-transform, IK, trajectory and planner blocks.
DIAGRAM_DEPTH = 2


class TrialExperiment:
    """The shared skeleton of a pipeline's experiment (see the module's docstring)."""

    demo_trials: Sequence[Spec] = ()  # the demo's trials, cycled

    def paper_design(self) -> list[Spec]:
        """The paper's experiment, every trial, in an order whose every prefix samples every row."""
        raise NotImplementedError

    def run_trial(self, spec: Spec, *, seed: int, sensing: str, keep_frames: bool = False,
                  meshcat: Meshcat | None = None) -> TrialFigures:
        """One trial end to end; with ``keep_frames`` the annotated frames too, drawn in ``meshcat``."""
        raise NotImplementedError

    def error_result(self, spec: Spec, *, seed: int, sensing: str, reason: str) -> TrialFigures:
        """The result of a trial that raised ``reason``."""
        raise NotImplementedError

    def trial_diagram(self, spec: Spec, sensing: str) -> Diagram:
        """The diagram ``spec``'s trial runs in."""
        raise NotImplementedError

    def report(self, records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
        """The report's fields and markdown body from the records alone."""
        raise NotImplementedError

    def design(self, options: DesignOptions) -> list[Spec]:
        design = self.paper_design()
        return design if options.trials is None else design[:options.trials]

    def demo_design(self, trials: int) -> list[Spec]:
        return [replace(self.demo_trials[i % len(self.demo_trials)], trial=i) for i in range(trials)]

    def trial(self, spec: Spec, options: TrialOptions) -> Output:
        """One trial as the campaign runs it; with ``keep_files`` its Meshcat recording and annotated frames."""
        if not options.keep_files:
            return Output(self.run_trial(spec, seed=options.seed, sensing=options.sensing).record())
        meshcat = options.live or new_meshcat()
        result = self.run_trial(spec, seed=options.seed, sensing=options.sensing, keep_frames=True, meshcat=meshcat)
        return recorded_output(spec.trial, spec.object, result.record(), result.frames, meshcat)

    def failed(self, spec: Spec, reason: str, seed: int, sensing: str) -> dict[str, Any]:
        return self.error_result(spec, seed=seed, sensing=sensing, reason=reason).record()

    def diagram_dot(self, spec: Spec, sensing: str) -> str:
        return self.trial_diagram(spec, sensing).GetGraphvizString(max_depth=DIAGRAM_DEPTH)
