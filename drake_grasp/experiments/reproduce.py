"""``drake-grasp reproduce trained-grasp``: the paper's 75-trial experiment (Tables I-II) from measurement.

The design (shared/DATA.md): general validation on the tripod, 45 trials (wrench top 12, wrench side 24,
screwdriver top 6, books side 5; 30 presented to the right arm, 15 to the left) and human validation from
a hand, 30 trials (wrench top 9, wrench side 7, screwdriver top 9, books side 5; 24 right, 6 left). Books
alternate between the sticker book and the cartoon book. The trials run through the campaign runner
(``campaign.py``: workers, Ray, records in ``trials.jsonl``, ``--resume``); the report comes from the records
alone (``summarise``), so ``--report-only`` rebuilds it from a finished or interrupted run.

Beyond the paper (its future work), ``--dual-arm N`` adds N dual-arm trials after the design
(:mod:`drake_grasp.experiments.dual_arm`: two objects, both arms planned together), reported apart.
"""

from __future__ import annotations

from collections import Counter
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from drake_grasp.errors import UserError
from drake_grasp.experiments.campaign import RECORDS, Output, load_records, run_campaign
from drake_grasp.visualization.plots import bar_chart
from drake_grasp.experiments.report import markdown_table
from drake_grasp.experiments.dual_arm import dual_design, run_dual_trial
from drake_grasp.experiments.trained_grasp import TrialResult, TrialSpec, run_trial
from drake_grasp.grasping.taught import TaughtGrasp, load_taught_grasps
from drake_grasp.paths import models_root

# The record fields that measure the computer, not the trial: they differ between runs of the same trial.
TIMING_FIELDS = ("wall_time_s", "perception_s", "planning_s")

# (holder, object, grasp, trials), then how many of the holder's trials go to the right arm.
_DESIGN = {
    "tripod": ([("wrench", "top", 12), ("wrench", "side", 24), ("screwdriver", "top", 6), ("books", "side", 5)], 30),
    "hand": ([("wrench", "top", 9), ("wrench", "side", 7), ("screwdriver", "top", 9), ("books", "side", 5)], 24),
}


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


def grasp_trial(spec: TrialSpec, seed: int, grasps: dict[tuple[str, str, str], TaughtGrasp]) -> Output:
    """The campaign task of one trained-grasp trial (single- or dual-arm)."""
    run = run_dual_trial if spec.scenario == "dual-arm" else run_trial
    return Output(run(spec, seed, grasps).record())


def failed_trial(spec: TrialSpec, reason: str, seed: int) -> dict[str, Any]:
    """The record of a trial that raised."""
    return TrialResult(spec, seed, "error", reason=reason).record()


def run_reproduce(pipeline: str, out: Path, trials: int | None, seed: int, resume: bool, workers: int = 1,
                  backend: str = "local", report_only: bool = False, dual_arm: int = 0) -> tuple[dict[str, Any], str]:
    """Run the design's missing trials (all of them without ``resume``; none with ``report_only``), then
    build the report from the records; ``dual_arm`` dual-arm trials follow the design."""
    if pipeline != "trained-grasp":
        raise UserError(f"reproduce {pipeline}: not implemented yet")
    design = paper_design()
    if trials is not None:
        if trials < 1:
            raise UserError(f"--trials must be at least 1 (got {trials})")
        design = design[:trials]
    if dual_arm < 0:
        raise UserError(f"--dual-arm must be at least 0 (got {dual_arm})")
    design += dual_design(dual_arm, first_index=len(paper_design()))
    if report_only:
        done = load_records(out / RECORDS, design, {"seed": seed})
        if not done:
            raise UserError(f"{out / RECORDS}: no records of this design with seed {seed} to report")
        return summarise([done[spec.trial] for spec in design if spec.trial in done], out)
    grasps = load_taught_grasps(models_root() / "grasps")
    records = run_campaign(partial(grasp_trial, seed=seed, grasps=grasps), design, out,
                           partial(failed_trial, seed=seed), workers=workers, backend=backend, resume=resume,
                           expect={"seed": seed})
    return summarise(records, out)


def _median(values: list[float | None]) -> float | None:
    values = [v for v in values if v is not None]
    return round(float(np.median(values)), 4) if values else None


def summarise(records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
    """The report from the records alone: the paper's design, and the dual-arm trials apart."""
    dual = [r for r in records if r["scenario"] == "dual-arm"]
    records = [r for r in records if r["scenario"] != "dual-arm"]
    keys = sorted({(r["object"], r["grasp"], r["scenario"], r["arm"]) for r in records},
                  key=lambda k: (k[2], k[0], k[1], str(k[3])))
    rows = [{"object": o, "grasp": g, "scenario": s, "arm": a,
             "trials": sum(1 for r in records if (r["object"], r["grasp"], r["scenario"], r["arm"]) == (o, g, s, a)),
             "successes": sum(1 for r in records if (r["object"], r["grasp"], r["scenario"], r["arm"]) == (o, g, s, a)
                              and r["outcome"] == "success")} for o, g, s, a in keys]
    successes = [r for r in records if r["outcome"] == "success"]
    fields = {
        "pipeline": "trained-grasp",
        "trials": len(records),
        "successes": len(successes),
        "rows": rows,
        "outcomes": dict(Counter(r["outcome"] for r in records)),
        "arms": dict(Counter(str(r["arm"]) for r in records)),
        "timing_s": {"perception_median": _median([r["perception_s"] for r in records]),
                     "planning_median": _median([r["planning_s"] for r in records]),
                     "trial_wall_median": _median([r["wall_time_s"] for r in records]),
                     "grasp_done_after_pose_median": _median([r["grasp_done_after_pose_s"] for r in records])},
        "grasp_pose_error": {"translation_mm_median": _median([r["translation_error_mm"] for r in successes]),
                             "rotation_deg_median": _median([r["rotation_error_deg"] for r in successes])},
        "grasp_done_after_pose_max_s": max((r["grasp_done_after_pose_s"] for r in successes
                                            if r["grasp_done_after_pose_s"] is not None), default=None),
        "dual_arm": {"trials": len(dual), "successes": sum(r["outcome"] == "success" for r in dual),
                     "outcomes": dict(Counter(r["outcome"] for r in dual)),
                     "planning_median_s": _median([r["planning_s"] for r in dual])},
    }
    labels = [f"{r['scenario']}: {r['object']} {r['grasp']} ({r['arm']})" for r in rows]
    bar_chart(out / "successes.png", labels, [r["trials"] for r in rows], [r["successes"] for r in rows])
    table = markdown_table(["scenario", "object", "grasp", "arm", "trials", "successes"],
                           [[r["scenario"], r["object"], r["grasp"], r["arm"], r["trials"], r["successes"]] for r in rows])
    failures = [f"trial {r['trial']} ({r['object']} {r['grasp']}, {r['scenario']}): {r['outcome']} - {r['reason']}"
                for r in records if r["outcome"] != "success"]
    timing = fields["timing_s"]
    body = (f"**{len(successes)}/{len(records)}** successful grasps (paper: 72/75). Outcomes: {fields['outcomes']}; "
            f"arms used: {fields['arms']}.\n\n" + table
            + f"\nAchieved vs taught object-to-wrist pose over successes: median "
              f"{fields['grasp_pose_error']['translation_mm_median']} mm, {fields['grasp_pose_error']['rotation_deg_median']} deg.\n"
              f"Perception median {timing['perception_median']} s, planning (IK + trajectories) median "
              f"{timing['planning_median']} s, grasp done {timing['grasp_done_after_pose_median']} s (simulated) "
              f"after the pose estimate (paper: about 5 s), trial wall time median {timing['trial_wall_median']} s.\n\n"
            + ("Failures:\n\n" + "\n".join(f"- {f}" for f in failures) + "\n" if failures else "No failures.\n")
            + (f"\nDual-arm (beyond the paper: two objects, both arms planned together): "
               f"**{fields['dual_arm']['successes']}/{len(dual)}**, outcomes {fields['dual_arm']['outcomes']}.\n"
               + "".join(f"- trial {r['trial']} ({r['object']} {r['grasp']}): {r['outcome']} {r['reason']}\n"
                         for r in dual if r["outcome"] != "success") if dual else "")
            + "\nRecords: `trials.jsonl`; chart: `successes.png`.\n")
    return fields, body
