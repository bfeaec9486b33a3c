"""Dual-arm trained grasping, the paper's future work: two objects presented at once (``pr2_dual``: a tripod
in front of the right arm, a hand in front of the left), each seen by the head camera, each grasped with its
taught grasp by its own arm, both arms planned together and checked against each other along the whole motion.

A trial is a :class:`~drake_grasp.pipelines.trained_grasp.trial.TrialSpec` whose ``object`` and ``grasp`` name
the pair ("wrench+screwdriver", "top+top"), ``holder`` "tripod+hand" and ``side`` "both"; it succeeds when
both objects are held after the lift, each within the single-arm tolerance of its taught grasp. Where the
arms' paths would cross, one waits (:func:`~drake_grasp.planning.motion_systems.run_together`); the record lists the
waits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat

from drake_grasp.catalogue import ARMS
from drake_grasp.grasping.taught import TaughtGrasp
from drake_grasp.pipelines.trained_grasp.trial import (
    ROBOT,
    TaughtObject,
    TaughtTask,
    TrialResult,
    TrialSpec,
    fill_common,
    held_objects_rig,
    present,
    score_hold,
    search_looks,
)
from drake_grasp.trials.runner import TrialRun, conclude

HOLDERS = ("tripod", "hand")  # hold 0 (tripod) for the right arm (ARMS[0]), hold 1 (hand) for the left
LATERAL = (0.10, 0.22)  # m: both objects within the head camera's view when it looks straight ahead
# (right object, grasp), (left object, grasp), cycled through by the design. Two of the same tool would carry
# the same marker colours at the same span: vision could not tell which is which.
PAIRS = [(("wrench", "top"), ("screwdriver", "top")), (("screwdriver", "top"), ("wrench", "side")),
         (("wrench", "side"), ("screwdriver", "top")), (("screwdriver", "top"), ("wrench", "top"))]


@dataclass
class DualTrialResult(TrialResult):
    """A dual-arm trial's result: the single-arm fields, the plan's ``waits`` and where the arm planned first
    stood while the other was planned (``standing``: "approach", "to_pregrasp" or "lift"; None: it did not plan)."""

    waits: list[dict[str, Any]] | None = None
    standing: str | None = None

    def record(self) -> dict[str, Any]:
        return {**super().record(), "waits": self.waits, "standing": self.standing}


def dual_design(trials: int, first_index: int = 0) -> list[TrialSpec]:
    """``trials`` dual-arm trials cycling through :data:`PAIRS`, numbered from ``first_index``."""
    specs = []
    for k in range(trials):
        (right, right_grasp), (left, left_grasp) = PAIRS[k % len(PAIRS)]
        specs.append(TrialSpec(first_index + k, f"{right}+{left}", f"{right_grasp}+{left_grasp}", "+".join(HOLDERS),
                               "both"))
    return specs


def run_dual_trial(spec: TrialSpec, seed: int, grasps: dict[tuple[str, str, str], TaughtGrasp], *,
                   keep_frames: bool = False, meshcat: Meshcat | None = None, sensing: str = "realistic"
                   ) -> DualTrialResult:
    """One dual-arm trial; ``grasps`` keyed by (object, grasp, arm)."""
    start = time.perf_counter()
    objects, kinds = spec.object.split("+"), spec.grasp.split("+")
    missing = [f"{o} {g} ({arm} arm)" for o, g, arm in zip(objects, kinds, ARMS) if (o, g, arm) not in grasps]
    if missing:
        return DualTrialResult(spec, seed, "no_taught_grasp", sensing,
                               reason=f"no taught grasp for {', '.join(missing)}")
    taught = [grasps[(o, g, arm)] for o, g, arm in zip(objects, kinds, ARMS)]
    rig = held_objects_rig(HOLDERS, tuple(objects), spec.scenario, meshcat, sensing)
    rng = np.random.default_rng([seed, spec.trial])
    trial = TrialRun(rig.trial, (seed, spec.trial))
    X_WO_true0 = [present(rig, trial, i, rng, objects[i], ARMS[i], taught[i].X_OG, LATERAL) for i in range(2)]
    # Each object by its own arm; the trajectory block plans them in turn and runs them together.
    trial.set_task(TaughtTask.told([TaughtObject({ARMS[i]: taught[i]}, rig.methods[i].symmetry, rig.instances[i])
                                    for i in range(2)]))
    outcome = trial.run(rig.station.robots[ROBOT].home, search_looks(rig.station), keep_frames)
    result = DualTrialResult(spec, seed, "planning_failed", sensing)
    fill_common(result, outcome, X_WO_true0, [m.symmetry for m in rig.methods])
    if outcome.status.plan is not None:
        result.waits = outcome.status.plan.info.get("waits", [])
        result.standing = outcome.status.plan.info.get("standing")

    def score() -> dict[str, Any]:
        """Both arms' holds; the trial's outcome the first arm's failure, if any."""
        scores = [score_hold(rig.station, trial.context, i, ARMS[i], X_WO_true0[i], taught[i].X_OG,
                             rig.methods[i].symmetry, outcome) for i in range(2)]
        failed = [(arm, s) for arm, s in zip(ARMS, scores) if s[0] != "success"]
        return {"arm": "both", "outcome": failed[0][1][0] if failed else "success",
                "reason": (str(outcome.contact) if outcome.contact is not None else
                           "; ".join(f"{arm} arm: {s[1]}" for arm, s in failed)),
                "translation_error_mm": max(s[2] for s in scores), "rotation_error_deg": max(s[3] for s in scores)}

    return conclude(result, outcome, score, started=start, keep_frames=keep_frames)
