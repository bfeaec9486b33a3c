"""``drake-grasp reproduce PIPELINE``: a paper's experiment from measurement, for any registered pipeline.

The pipeline's experiment (:mod:`drake_grasp.trials.experiment`) gives the trial design and the table
builder; the trials run through the campaign runner (``campaign.py``: workers, Ray, records in
``trials.jsonl``, ``--resume``); the report comes from the records alone, so ``--report-only`` rebuilds it
from a finished or interrupted run.
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path
from typing import Any

from drake_grasp.campaigns.campaign import RECORDS, load_records, run_campaign
from drake_grasp.campaigns.report import markdown_table, write_report
from drake_grasp.errors import UserError
from drake_grasp.pipelines.registry import names, pipeline
from drake_grasp.scenarios.illumination import read_light_set
from drake_grasp.trials.experiment import SENSING, DesignOptions, TrialOptions
from drake_grasp.visualization.stills import robot_stills

# The record fields that measure the computer, not the trial: they differ between runs of the same trial.
TIMING_FIELDS = ("wall_time_s", "perception_s", "planning_s", "planning_scene_s", "profile_s")


def run_reproduce(name: str, out: Path, *, trials: int | None = None, seed: int = 0, resume: bool = False,
                  workers: int = 1, backend: str = "local", report_only: bool = False, dual_arm: int | None = None,
                  sensing: str = "realistic", presentations: str = "paper", device: str = "cpu",
                  test_lights: Path | None = None, objects: tuple[str, ...] = ()) -> tuple[dict[str, Any], str]:
    """Run the design's missing trials (all of them without ``resume``; none with ``report_only``), then
    build the report from the records. ``dual_arm``: extra dual-arm trials (default: the pipeline's, with the
    whole paper design; none with ``trials`` or wide ``presentations``); ``test_lights``: a light set file that
    replaces pose-class's test lights; ``objects``: a user's object files grasp-rectangle picks in place of the
    paper's five."""
    experiment = pipeline(name).load_or_fail("reproduce")
    if trials is not None and trials < 1:
        raise UserError(f"--trials must be at least 1 (got {trials})")
    if presentations not in pipeline(name).presentations:
        raise UserError(f"--presentations {presentations}: {name} offers {', '.join(pipeline(name).presentations)}")
    if dual_arm is None:
        dual_arm = pipeline(name).default_dual_arm if trials is None and presentations == "paper" else 0
    if dual_arm < 0:
        raise UserError(f"--dual-arm must be at least 0 (got {dual_arm})")
    if sensing not in SENSING:
        raise UserError(f"--sensing must be one of {', '.join(SENSING)} (got '{sensing}')")
    lights: tuple[tuple[str, str], ...] = ()
    if test_lights is not None:
        if name != "pose-class":
            raise UserError(f"--test-lights is pose-class's (got {name})")
        lights = tuple(read_light_set(test_lights).items())
    if objects and name != "grasp-rectangle":
        raise UserError(f"--objects is grasp-rectangle's (got {name})")
    options = DesignOptions(trials=trials, dual_arm=dual_arm, presentations=presentations, test_lights=lights,
                            objects=tuple(str(Path(f).resolve()) for f in objects))
    design = experiment.design(options)
    expect = {"seed": seed, "sensing": sensing}
    if report_only:
        done = load_records(out / RECORDS, design, expect)
        if not done:
            raise UserError(f"{out / RECORDS}: no records of this design with seed {seed} and {sensing} sensing "
                            "to report")
        records = [done[spec.trial] for spec in design if spec.trial in done]
    else:
        if hasattr(experiment, "prepare"):  # a PreparedExperiment
            experiment.prepare(out, seed, options, workers=workers, backend=backend, resume=resume, device=device)
        records = run_campaign(partial(experiment.trial, options=TrialOptions(seed=seed, sensing=sensing)), design,
                               out, partial(experiment.failed, seed=seed, sensing=sensing), workers=workers, backend=backend,
                               resume=resume, expect=expect)
    fields, body = experiment.report(records, out)
    return {"pipeline": name, "sensing": sensing, **fields}, body


# The papers' headline grasping figures, beside ours in ``reproduce all``'s table.
PAPER_SUCCESSES = {"trained-grasp": "72/75", "pose-class": "175/180", "grasp-rectangle": "43/50"}


def run_reproduce_all(out: Path, *, trials: int | None = None, seed: int = 0, resume: bool = False, workers: int = 1,
                      backend: str = "local", report_only: bool = False, sensing: str = "realistic",
                      device: str = "cpu") -> tuple[dict[str, Any], str]:
    """Every pipeline's experiment in turn, each into ``out/<pipeline>`` with its own report (as ``reproduce
    <pipeline>`` writes it), then one table of their headline figures beside the papers' and a still of each
    robot (``out/robots.png``)."""
    results: dict[str, dict[str, Any]] = {}
    for name in names(with_experiment=True):
        started = time.perf_counter()
        fields, body = run_reproduce(name, out / name, trials=trials, seed=seed, resume=resume, workers=workers,
                                     backend=backend, report_only=report_only, dual_arm=None, sensing=sensing,
                                     device=device)
        results[name] = write_report(out / name, "reproduce", seed, started, fields, body)
    rows = []
    for name, report in results.items():
        extra = []
        if "test1" in report:
            extra.append(f"Table I error: test I {report['test1']['error_rate']:.2%}, test II "
                         f"{report['test2']['error_rate']:.2%}")
        if report.get("dual_arm", {}).get("trials"):
            extra.append(f"dual-arm {report['dual_arm']['successes']}/{report['dual_arm']['trials']}")
        for model in report.get("table_ii", []):
            if "accuracy" in model:
                extra.append(f"{model.get('arch', 'model')} rectangle metric {model['accuracy']:.1%}")
        rows.append({"pipeline": name, "successes": report["successes"], "trials": report["trials"],
                     "paper": PAPER_SUCCESSES.get(name), "outcomes": report["outcomes"], "more": "; ".join(extra),
                     "report": f"{name}/report.md"})
    table = markdown_table(["pipeline", "grasps (ours)", "paper", "outcomes", "more", "report"],
                           [[r["pipeline"], f"{r['successes']}/{r['trials']}", r["paper"], r["outcomes"], r["more"],
                             f"`{r['report']}`"] for r in rows])
    stills = robot_stills(out / "robots.png")
    return {"pipeline": "all", "sensing": sensing, "pipelines": rows, "robots": stills.name}, (
        f"Every pipeline's experiment, sensing **{sensing}**, seed {seed}:\n\n{table}\n\n"
        f"Each pipeline's charts are in its folder; a still of each robot: `{stills.name}`.")
