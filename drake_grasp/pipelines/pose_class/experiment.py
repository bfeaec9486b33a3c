"""The pose-class experiment (Yu et al., Tables I-II) for the pipeline registry.

* **Table I**, recognition: a database regenerated from the run's seed (``drake-grasp dataset pose-class``,
  into ``DIR/database``: its own camera calibration and renders, segmented with the shipped colour dictionary
  as the live pipeline is) and the shipped MPCNN evaluated on its test I and test II splits
  (:meth:`PoseClassExperiment.prepare`, written to ``DIR/table1.json`` with ``DIR/confusion.png``).
* **Table II**, grasping: for each of box, screwdriver and pen, 36 single-object trials at 10 deg steps of yaw
  (each trial adds up to 10 deg more) and 24 three-object scenes with the other two as obstacles, under the
  three test illuminations in turn (:mod:`drake_grasp.pipelines.pose_class.trial`). Recognition failures (the
  target's class wrong, or no segment classified as it) and grasp failures (the object not put down within
  3 cm of the destination) are counted apart, as the paper does.

The report comes from the records (and ``table1.json``) alone, so ``--report-only`` rebuilds it.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram

from drake_grasp.campaigns.report import experiment_fields, markdown_table, median, report_tail
from drake_grasp.io import write_json
from drake_grasp.pipelines.pose_class.trial import (
    TABLE_II_OBJECTS,
    PoseTrialResult,
    PoseTrialSpec,
    pose_class_rig,
    run_trial,
)
from drake_grasp.scenarios.illumination import TEST
from drake_grasp.trials.experiment import DesignOptions
from drake_grasp.trials.skeleton import TrialExperiment
from drake_grasp.visualization.plots import bar_chart

PAPER = {"box": 3, "screwdriver": 2, "pen": 0}  # grasp failures in 60 (Table II)
PAPER_TABLE_I = {"test1": 0.055, "test2": 0.011}
SINGLE, SCENES = 36, 24  # trials per object
TABLE_I = "table1.json"
DEMO_TRIALS = [PoseTrialSpec(0, "box", "single", 20.0, "mixed"), PoseTrialSpec(1, "screwdriver", "three", 130.0,
                                                                               "sunset_raking"),
               PoseTrialSpec(2, "pen", "three", 70.0, "overhead_dim_cool")]


def paper_design(test_lights: dict[str, str] | None = None) -> list[PoseTrialSpec]:
    """The 180 trials, interleaved so that any prefix samples every object and scene kind, under the three test
    lights in turn (or a user's, ``test_lights``: name -> LightParameters' YAML text)."""
    rows = []
    for k in range(SINGLE + SCENES):
        for name in TABLE_II_OBJECTS:
            # Scenes spread evenly among the single-object trials; yaws 10 deg apart over the singles.
            scene = "three" if (k * SCENES) // (SINGLE + SCENES) != ((k + 1) * SCENES) // (SINGLE + SCENES) else "single"
            rows.append((name, scene))
    specs, counts = [], Counter()
    lights = list((test_lights or dict.fromkeys(TEST, "")).items())
    for name, scene in rows:
        n, m = counts[(name, scene)], counts[name]  # the object's n-th trial of this scene kind, m-th of all
        counts.update([(name, scene), name])
        yaw = 10.0 * n if scene == "single" else (360.0 / SCENES) * n
        light, parameters = lights[m % len(lights)]
        specs.append(PoseTrialSpec(len(specs), name, scene, yaw, light, parameters))
    return specs


class PoseClassExperiment(TrialExperiment):
    """Pose-class's experiment on the shared skeleton (:class:`~drake_grasp.trials.skeleton.TrialExperiment`)."""

    demo_trials = DEMO_TRIALS

    def paper_design(self) -> list[PoseTrialSpec]:
        return paper_design()

    def design(self, options: DesignOptions) -> list[PoseTrialSpec]:
        design = paper_design(dict(options.test_lights) or None)
        return design if options.trials is None else design[:options.trials]

    def prepare(self, out: Path, seed: int, options: DesignOptions, *, workers: int, backend: str, resume: bool,
                device: str = "cpu") -> None:
        """Table I for a whole run (not for ``--trials N``): the database from ``seed`` and the shipped MPCNN's
        error rates on it."""
        if options.trials is not None:
            return
        from drake_grasp.learning.evaluation.mpcnn import evaluate
        from drake_grasp.learning.models.pose_predictor import SHIPPED
        from drake_grasp.pipelines.pose_class.database import run_dataset

        database = out / "database"
        run_dataset(database, seed, workers=workers, backend=backend, resume=resume,
                    test_lights=dict(options.test_lights) or None)
        fields = evaluate(database, SHIPPED, plots=out / "confusion.png", device=device)
        write_json(out / TABLE_I, {"seed": seed, "checkpoint": str(SHIPPED), **fields})

    def run_trial(self, spec: PoseTrialSpec, *, seed: int, sensing: str, keep_frames: bool = False,
                  meshcat: Meshcat | None = None) -> PoseTrialResult:
        return run_trial(spec, seed, keep_frames=keep_frames, meshcat=meshcat, sensing=sensing)

    def error_result(self, spec: PoseTrialSpec, *, seed: int, sensing: str, reason: str) -> PoseTrialResult:
        return PoseTrialResult(spec, seed, "error", sensing, reason=reason)

    def trial_diagram(self, spec: PoseTrialSpec, sensing: str) -> Diagram:
        return pose_class_rig(spec.illumination, sensing, lights=spec.lights).trial.diagram

    def report(self, records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
        return summarise(records, out)


EXPERIMENT = PoseClassExperiment()


def summarise(records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
    """Table II (and Table I when the run made one) from the records alone."""
    rows, table_ii = [], []
    for name in TABLE_II_OBJECTS:
        for scene in ("single", "three"):
            own = [r for r in records if r["object"] == name and r["scene"] == scene]
            if own:
                rows.append({"object": name, "grasp": "top", "scenario": own[0]["scenario"], "scene": scene,
                             "arm": "arm", "trials": len(own), "successes": sum(r["outcome"] == "success" for r in own)})
        own = [r for r in records if r["object"] == name]
        if own:
            table_ii.append({
                "object": name, "trials": len(own),
                "recognition_failures": sum(r["recognition"] != "correct" for r in own),
                "grasp_failures": sum(r["outcome"] != "success" for r in own),
                "grasp_failures_recognised": sum(r["outcome"] != "success" and r["recognition"] == "correct"
                                                 for r in own),
                "paper_grasp_failures": PAPER[name]})
    fields: dict[str, Any] = {
        **experiment_fields("pose-class", records, rows),
        "table_ii": table_ii,
        "recognition": dict(Counter(r["recognition"] for r in records)),
        "illuminations": sorted({r["illumination"] for r in records}),
        "place_error_mm_median": median([r["place_error_mm"] for r in records if r["outcome"] == "success"]),
        # The calibration's table (every trial's the same) against the plant's.
        "table_height_error_mm": next((r["table_height_error_mm"] for r in records
                                       if r.get("table_height_error_mm") is not None), None),
    }
    table_i_body = ""
    if (out / TABLE_I).is_file():
        table_i = json.loads((out / TABLE_I).read_text())
        fields.update({k: table_i[k] for k in ("classes", "test1", "test2", "per_object")})
        table_i_body = (
            f"**Table I** (recognition; database from seed {table_i['seed']} in `database/`, the shipped MPCNN): "
            f"test I error rate {table_i['test1']['error_rate']:.2%} of {table_i['test1']['images']} images "
            f"(paper {PAPER_TABLE_I['test1']:.1%}), test II {table_i['test2']['error_rate']:.2%} of "
            f"{table_i['test2']['images']} (paper {PAPER_TABLE_I['test2']:.1%}).\n\n"
            + markdown_table(["object", "classes", "test I images", "test I error", "test II images", "test II error"],
                             [[o["object"], o["classes"], o["test1_images"], o["test1_error_rate"], o["test2_images"],
                               o["test2_error_rate"]] for o in table_i["per_object"]])
            + "\nConfusion matrix (test I): `confusion.png`.\n\n")
    labels = [f"{r['object']} ({r['scene']})" for r in rows]
    bar_chart(out / "successes.png", labels, [r["trials"] for r in rows], [r["successes"] for r in rows])
    failures = [f"trial {r['trial']} ({r['object']}, {r['scene']}, {r['illumination']}): {r['outcome']}"
                f" [recognition {r['recognition']}] {r['reason']}" for r in records if r["outcome"] != "success"]
    error = fields["estimate_error"]
    body = (f"Sensing: **{fields['sensing']}** (the camera calibrated hand-eye by the arm, colour only; positions "
            "from its rays and the table plane as the calibration measured it, "
            f"{fields['table_height_error_mm']} mm from the truth in height).\n\n" + table_i_body
            + f"**Table II** (grasping): **{fields['successes']}/{len(records)}** objects put down within 3 cm of "
              f"the destination. Outcomes: {fields['outcomes']}; recognition: {fields['recognition']}.\n\n"
            + markdown_table(["object", "trials", "recognition failures", "grasp failures",
                              "of which recognised right", "paper's grasp failures (of 60)"],
                             [[t["object"], t["trials"], t["recognition_failures"], t["grasp_failures"],
                               t["grasp_failures_recognised"], t["paper_grasp_failures"]] for t in table_ii])
            + "\n" + markdown_table(["object", "scene", "trials", "successes"],
                                    [[r["object"], r["scene"], r["trials"], r["successes"]] for r in rows])
            + f"\nPerception error against the truth over the {error['trials']} trials that found the target: "
              f"position {error['translation_mm_median']} mm median ({error['translation_mm_p95']} mm p95), yaw "
              f"(class centre vs truth) {error['rotation_deg_median']} deg median ({error['rotation_deg_p95']} "
              f"deg p95). Place error over successes: {fields['place_error_mm_median']} mm median.\n"
            + report_tail(fields["timing_s"], failures))
    return fields, body
