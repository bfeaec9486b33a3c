"""The trained-grasp experiment: the paper's 75-trial design (Tables I-II), the demo's trials, the campaign
task of one trial and the table builder, for the pipeline registry.

The design (shared/DATA.md): general validation on the tripod, 45 trials (wrench top 12, wrench side 24,
screwdriver top 6, books side 5; 30 presented to the right arm, 15 to the left) and human validation from
a hand, 30 trials (wrench top 9, wrench side 7, screwdriver top 9, books side 5; 24 right, 6 left). Books
alternate between the sticker book and the cartoon book. The report comes from the records alone
(:meth:`TrainedGraspExperiment.report`), so ``--report-only`` rebuilds it from a finished or interrupted run.

Beyond the paper (its future work), ``--dual-arm N`` adds N dual-arm trials after the design
(:mod:`drake_grasp.pipelines.trained_grasp.dual_arm`: two objects, both arms planned together, one waiting where their
paths would cross), reported apart with the waits; ``--presentations wide`` runs the wide design instead
(:mod:`drake_grasp.pipelines.trained_grasp.wide`: the whole workspace, any tilt), reported with its heat map.
"""

from __future__ import annotations

from collections import Counter
from functools import cache
from pathlib import Path
from typing import Any

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram

from drake_grasp.campaigns.report import (
    estimate_error_fields,
    failures_section,
    markdown_table,
    median,
    profile_fields,
    timing_fields,
)
from drake_grasp.grasping.taught import TaughtGrasp, load_taught_grasps
from drake_grasp.paths import models_root
from drake_grasp.pipelines.trained_grasp.dual_arm import HOLDERS, DualTrialResult, dual_design, run_dual_trial
from drake_grasp.pipelines.trained_grasp.trial import TrialResult, TrialSpec, held_objects_rig, run_trial, trial_rig
from drake_grasp.pipelines.trained_grasp.wide import wide_design, wide_fields, wide_section
from drake_grasp.trials.experiment import DesignOptions
from drake_grasp.trials.skeleton import TrialExperiment
from drake_grasp.visualization.plots import bar_chart

PAPER = {"successes": 72, "trials": 75}
# (holder, object, grasp, trials), then how many of the holder's trials go to the right arm.
_DESIGN = {
    "tripod": ([("wrench", "top", 12), ("wrench", "side", 24), ("screwdriver", "top", 6), ("books", "side", 5)], 30),
    "hand": ([("wrench", "top", 9), ("wrench", "side", 7), ("screwdriver", "top", 9), ("books", "side", 5)], 24),
}
DEMO_TRIALS = [TrialSpec(0, "wrench", "side", "tripod", "right"), TrialSpec(1, "screwdriver", "top", "hand", "right"),
               TrialSpec(2, "sticker_book", "side", "tripod", "left")]


def paper_design() -> list[TrialSpec]:
    """The 75 trials, interleaved so that any prefix samples every row; sides spread evenly per holder."""
    specs: list[TrialSpec] = []
    for holder, (rows, right) in _DESIGN.items():
        total = sum(n for *_, n in rows)
        # Each row's trials spread evenly over the holder's block, then sides spread evenly over it too.
        entries = sorted(((obj, grasp, i, (i + 0.5) / n) for obj, grasp, n in rows for i in range(n)),
                         key=lambda e: e[3])
        for k, (obj, grasp, i, _) in enumerate(entries):
            name = ("sticker_book" if i % 2 == 0 else "cartoon_book") if obj == "books" else obj
            side = "right" if (k * right) // total != ((k + 1) * right) // total else "left"
            specs.append(TrialSpec(len(specs), name, grasp, holder, side))
    return specs


@cache
def shipped_grasps() -> dict[tuple[str, str, str], TaughtGrasp]:
    """The taught grasps shipped in ``models/grasps`` (read once per process)."""
    return load_taught_grasps(models_root() / "grasps")


class TrainedGraspExperiment(TrialExperiment):
    """Trained-grasp's experiment on the shared skeleton (:class:`~drake_grasp.trials.skeleton.TrialExperiment`):
    the paper's rows, then dual-arm trials; or the wide presentations."""

    demo_trials = DEMO_TRIALS

    def paper_design(self) -> list[TrialSpec]:
        return paper_design()

    def design(self, options: DesignOptions) -> list[TrialSpec]:
        if options.presentations == "wide":
            return wide_design(options.trials)
        return super().design(options) + dual_design(options.dual_arm, first_index=len(paper_design()))

    def run_trial(self, spec: TrialSpec, *, seed: int, sensing: str, keep_frames: bool = False,
                  meshcat: Meshcat | None = None) -> TrialResult | DualTrialResult:
        """One trial, single- or dual-arm."""
        run = run_dual_trial if spec.setting == "dual-arm" else run_trial
        return run(spec, seed, shipped_grasps(), keep_frames=keep_frames, meshcat=meshcat, sensing=sensing)

    def error_result(self, spec: TrialSpec, *, seed: int, sensing: str, reason: str) -> TrialResult | DualTrialResult:
        result = DualTrialResult if spec.setting == "dual-arm" else TrialResult
        return result(spec, seed, "error", sensing, reason=reason)

    def trial_diagram(self, spec: TrialSpec, sensing: str) -> Diagram:
        if spec.setting == "dual-arm":
            return held_objects_rig(HOLDERS, tuple(spec.object.split("+")), spec.scenario, None, sensing).trial.diagram
        return trial_rig(spec.holder, spec.object, None, sensing).trial.diagram

    def report(self, records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
        return summarise(records, out)


EXPERIMENT = TrainedGraspExperiment()


def _setting(record: dict[str, Any]) -> str:
    """The paper's setting of a record (version 0.1.0 wrote it as "scenario")."""
    return record.get("setting") or record["scenario"]


def recognition_fields(records: list[dict[str, Any]]) -> dict[str, Any]:
    """How often perception named the presented object (records that name one: 0.6.1 on; ``None`` as the name
    when it saw nothing): ``{"trials", "correct", "confusion": {presented: {named: count}}}``."""
    named = [r for r in records if "recognised" in r]
    confusion: dict[str, dict[str, int]] = {}
    for r in named:
        row = confusion.setdefault(r["object"], {})
        row[str(r["recognised"])] = row.get(str(r["recognised"]), 0) + 1
    return {"trials": len(named), "correct": sum(r["recognised"] == r["object"] for r in named),
            "confusion": {o: dict(sorted(row.items())) for o, row in sorted(confusion.items())}}


def recognition_line(recognition: dict[str, Any]) -> str:
    """The report's sentence on recognition (empty for records from before the robot recognised)."""
    if not recognition["trials"]:
        return ""
    wrong = {o: {n: c for n, c in row.items() if n != o} for o, row in recognition["confusion"].items()}
    wrong = {o: row for o, row in wrong.items() if row}
    return (f"Objects recognised among the known ones, not told: **{recognition['correct']}/{recognition['trials']}** "
            f"named right" + (f" (confused: {wrong})." if wrong else "."))


def summarise(records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
    """The report from the records alone: the paper's design (or, in a wide run, the wide design's rows),
    the dual-arm trials apart, and the wide design's counts, claim check and heat map."""
    dual = [r for r in records if _setting(r) == "dual-arm"]
    waits = [r.get("waits") or [] for r in dual]  # none in a record that did not plan (or predates them)
    wide = [r for r in records if r.get("presentation") == "wide"]
    paper = [r for r in records if _setting(r) != "dual-arm" and r.get("presentation") != "wide"]
    records = paper or wide

    def key(r: dict[str, Any]) -> tuple:
        return r["object"], r["grasp"], _setting(r), r["arm"]

    keys = sorted({key(r) for r in records}, key=lambda k: (k[2], k[0], k[1], str(k[3])))
    rows = [{"object": o, "grasp": g, "setting": s, "scenario": next(r["scenario"] for r in records if key(r) == k),
             "arm": a, "trials": sum(1 for r in records if key(r) == k),
             "successes": sum(1 for r in records if key(r) == k and r["outcome"] == "success")}
            for k in keys for o, g, s, a in [k]]
    successes = [r for r in records if r["outcome"] == "success"]
    fields = {
        "pipeline": "trained-grasp",
        "sensing": ", ".join(sorted({r.get("sensing", "ideal") for r in records})),
        "presentations": "paper" if paper or not wide else "wide",
        # What the planner planned against: obstacles from depth ("known holder": a record from before it was).
        "planning_scene": ", ".join(sorted({r.get("planning_scene", "known holder") for r in records})),
        # The head camera perception used: "calibrated" (the PR2's own hand-eye calibration, 0.5.0 on).
        "camera": ", ".join(sorted({r.get("camera", "simulator intrinsics") for r in records})),
        "trials": len(records),
        "successes": len(successes),
        "rows": rows,
        "outcomes": dict(Counter(r["outcome"] for r in records)),
        "arms": dict(Counter(str(r["arm"]) for r in records)),
        "timing_s": {**timing_fields(records),
                     "grasp_done_after_pose_median": median([r["grasp_done_after_pose_s"] for r in records]),
                     "planning_scene_median": median([r.get("planning_scene_s") for r in records])},
        "profile_s": profile_fields(records),
        "obstacles_median": median([r.get("obstacles") for r in records]),
        "looks": dict(sorted(Counter(r.get("looks") for r in records if r.get("looks") is not None).items())),
        "estimate_error": estimate_error_fields(records),
        "grasp_pose_error": {"translation_mm_median": median([r["translation_error_mm"] for r in successes]),
                             "rotation_deg_median": median([r["rotation_error_deg"] for r in successes])},
        "grasp_done_after_pose_max_s": max((r["grasp_done_after_pose_s"] for r in successes
                                            if r["grasp_done_after_pose_s"] is not None), default=None),
        "dual_arm": {"trials": len(dual), "successes": sum(r["outcome"] == "success" for r in dual),
                     "outcomes": dict(Counter(r["outcome"] for r in dual)),
                     "planning_median_s": median([r["planning_s"] for r in dual]),
                     "trials_waited": sum(1 for w in waits if w), "waits": sum(len(w) for w in waits)},
    }
    fields["recognition"] = recognition_fields(records)
    if wide:
        fields["wide"] = wide_fields(wide, out)
    labels = [f"{r['setting']}: {r['object']} {r['grasp']} ({r['arm']})" for r in rows]
    bar_chart(out / "successes.png", labels, [r["trials"] for r in rows], [r["successes"] for r in rows])
    table = markdown_table(["setting", "scenario", "object", "grasp", "arm", "trials", "successes"],
                           [[r["setting"], r["scenario"], r["object"], r["grasp"], r["arm"], r["trials"], r["successes"]]
                            for r in rows])
    failures = [f"trial {r['trial']} ({r['object']} {r['grasp']}, {_setting(r)}): {r['outcome']} - {r['reason']}"
                for r in records if r["outcome"] != "success"]
    timing = fields["timing_s"]
    error = fields["estimate_error"]
    body = (f"Sensing: **{fields['sensing']}**; head camera: **{fields['camera']}**; planning scene: "
            f"**{fields['planning_scene']}**. "
            f"Presentations: **{fields['presentations']}**. "
            f"**{len(successes)}/{len(records)}** successful grasps (paper: 72/75 with its own presentations). Outcomes: {fields['outcomes']}; "
            f"arms used: {fields['arms']}. " + recognition_line(fields["recognition"]) + "\n\n" + table
            + f"\nPerception error against the truth over the {error['trials']} trials that detected: "
              f"{error['translation_mm_median']} mm median ({error['translation_mm_p95']} mm p95), "
              f"{error['rotation_deg_median']} deg median ({error['rotation_deg_p95']} deg p95).\n"
            + f"Achieved vs taught object-to-wrist pose over successes: median "
              f"{fields['grasp_pose_error']['translation_mm_median']} mm, {fields['grasp_pose_error']['rotation_deg_median']} deg.\n"
              f"Perception median {timing['perception_median']} s, planning (IK + trajectories) median "
              f"{timing['planning_median']} s (of which the planning scene from depth "
              f"{timing['planning_scene_median']} s, {fields['obstacles_median']} boxes median), search looks "
              f"before the object was seen (trials: looks) {fields['looks']}, grasp done {timing['grasp_done_after_pose_median']} s (simulated) "
              f"after the pose estimate (paper: about 5 s), trial wall time median {timing['trial_wall_median']} s.\n\n"
            + failures_section(failures)
            + (f"\nDual-arm (beyond the paper: two objects, both arms planned together): "
               f"**{fields['dual_arm']['successes']}/{len(dual)}**, outcomes {fields['dual_arm']['outcomes']}; "
               f"an arm waited for the other in {fields['dual_arm']['trials_waited']} trials "
               f"({fields['dual_arm']['waits']} waits).\n"
               + "".join(f"- trial {r['trial']} ({r['object']} {r['grasp']}): {r['outcome']} {r['reason']}\n"
                         for r in dual if r["outcome"] != "success") if dual else "")
            + (wide_section(wide, fields["wide"]) if wide else "")
            + "\nRecords: `trials.jsonl`; chart: `successes.png`" + (f", heat map `{fields['wide']['map']}`" if wide else "")
            + ".\n")
    return fields, body
