"""The grasp-rectangle experiment (paper 002, Tables II-III) for the pipeline registry.

* **Table II**, detection: a Cornell-format dataset regenerated from the run's seed (``drake-grasp dataset
  grasp-rectangle`` into ``DIR/dataset``: every family's shapes and the paper's five objects, none of which any
  shipped model saw) and every shipped model scored on all of it with the rectangle metric
  (:meth:`GraspRectangleExperiment.prepare`, written to ``DIR/table2.json``), apart for the held-out instances
  (new shapes of the families it trained on), the held-out families (shapes of families it never saw) and the
  paper's objects, beside what each was trained on and the compute it took.
* **Table III**, picking: each of the paper's five objects picked ten times, alone on the bench anywhere in the
  arm's reach at any yaw (:mod:`drake_grasp.pipelines.grasp_rectangle.trial`); with ``--objects A.sdf ...`` a
  user's objects instead, each dropped onto the bench and left to settle, rows named by the files' stems.

The report comes from the records (and ``table2.json``) alone, so ``--report-only`` rebuilds it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram

from drake_grasp.campaigns.report import experiment_fields, markdown_table, median, report_tail
from drake_grasp.io import write_json
from drake_grasp.pipelines.grasp_rectangle.trial import (
    MODELS,
    SIMULATED,
    TABLE_III_OBJECTS,
    RectangleTrialResult,
    RectangleTrialSpec,
    grasp_rectangle_rig,
    grasp_rectangle_station,
    run_trial,
)
from drake_grasp.trials.experiment import DesignOptions
from drake_grasp.trials.skeleton import TrialExperiment
from drake_grasp.visualization.plots import bar_chart

PICKS = 10  # per object (Table III)
PAPER_PICKS = {"screwdriver": 9, "marker": 10, "tape_roll": 7, "bottle_cap": 8, "glue_stick": 9}  # of 10 (Table III): 43/50
PAPER_TABLE_II = {"vgg16": {"train_iou": 0.48, "train_accuracy": 0.844, "iou": 0.45, "accuracy": 0.782},
                  "resnet50": {"train_iou": 0.62, "train_accuracy": 0.92, "iou": 0.52, "accuracy": 0.833}}
TABLE_II = "table2.json"
MANIFEST = MODELS / "models.json"  # the shipped models and how each was trained
DEMO_TRIALS = [RectangleTrialSpec(0, "screwdriver", 30.0), RectangleTrialSpec(1, "tape_roll", 0.0),
               RectangleTrialSpec(2, "glue_stick", 120.0)]


def paper_design(files: tuple[str, ...] = ()) -> list[RectangleTrialSpec]:
    """The 50 picks (of the paper's five, or PICKS of each of a user's object ``files``), interleaved so that any
    prefix samples every object; an object's n-th pick at 36 n deg (the trial adds up to 36 deg more)."""
    names = tuple(Path(f).stem for f in files) or TABLE_III_OBJECTS
    return [RectangleTrialSpec(k * len(names) + i, name, 36.0 * k, files) for k in range(PICKS)
            for i, name in enumerate(names)]


class GraspRectangleExperiment(TrialExperiment):
    """Grasp-rectangle's experiment on the shared skeleton (:class:`~drake_grasp.trials.skeleton.TrialExperiment`);
    a demo pick streams its joint angles to a simulated microcontroller."""

    demo_trials = DEMO_TRIALS

    def paper_design(self) -> list[RectangleTrialSpec]:
        return paper_design()

    def design(self, options: DesignOptions) -> list[RectangleTrialSpec]:
        files = tuple(str(Path(f).resolve()) for f in options.objects)
        if files:  # the files' one-line errors (a missing file, a clashing name, an OBJ without normals) up front
            grasp_rectangle_station("ideal", files=files)
        design = paper_design(files)
        return design if options.trials is None else design[:options.trials]

    def prepare(self, out: Path, seed: int, options: DesignOptions, *, workers: int, backend: str, resume: bool,
                device: str = "cpu") -> None:
        """Table II for a whole run of the paper's design (not for ``--trials N`` or a user's ``--objects``): the
        dataset from ``seed`` and every shipped model's rectangle-metric accuracy on it."""
        if options.trials is not None or options.objects:
            return
        from drake_grasp.pipelines.grasp_rectangle.dataset import run_dataset

        dataset = out / "dataset"
        run_dataset(dataset, seed, workers=workers, backend=backend, resume=resume)
        write_json(out / TABLE_II, {"seed": seed, "dataset": str(dataset), "models": table_ii(dataset, out, device)})

    def run_trial(self, spec: RectangleTrialSpec, *, seed: int, sensing: str, keep_frames: bool = False,
                  meshcat: Meshcat | None = None) -> RectangleTrialResult:
        return run_trial(spec, seed, keep_frames=keep_frames, meshcat=meshcat, sensing=sensing,
                         serial=SIMULATED if keep_frames else None)

    def error_result(self, spec: RectangleTrialSpec, *, seed: int, sensing: str, reason: str) -> RectangleTrialResult:
        return RectangleTrialResult(spec, seed, "error", sensing, reason=reason)

    def trial_diagram(self, spec: RectangleTrialSpec, sensing: str) -> Diagram:
        return grasp_rectangle_rig(sensing, files=spec.files).trial.diagram

    def report(self, records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
        return summarise(records, out)


EXPERIMENT = GraspRectangleExperiment()


KINDS = ("held_out_instances", "held_out_families", "paper_objects")  # Table II's columns, by what an image shows


def image_kind(families: list[str], trained: set[str]) -> str:
    """An image's Table II column: the paper's objects (family ``shipped``), else a family the model never trained
    on, else new instances of its families."""
    return "paper_objects" if "shipped" in families else "held_out_families" if set(families) - trained \
        else "held_out_instances"


def table_ii(dataset: Path, out: Path, device: str = "cpu") -> list[dict[str, Any]]:
    """Every shipped model (``models/grasp_rectangle/models.json``: what each was trained on, with what compute,
    its accuracy on its own training images) scored on every image of ``dataset`` (a dataset from a fresh seed),
    and apart on each of :data:`KINDS`."""
    from drake_grasp.learning.data.provenance import image_families
    from drake_grasp.learning.evaluation.rectangle_nets import evaluate
    from drake_grasp.learning.models.rectangle_predictor import load_checkpoint

    families = image_families(dataset)
    rows = []
    for entry in json.loads(MANIFEST.read_text())["models"]:
        checkpoint = MANIFEST.parent / entry["checkpoint"]
        trained = set(load_checkpoint(checkpoint)["families"])
        fields = evaluate(dataset, checkpoint, plots=out / f"table2_{checkpoint.stem}.png", split="all",
                          device=device)
        by_kind: dict[str, list[dict[str, Any]]] = {kind: [] for kind in KINDS}
        for record in fields["all"]["per_image"]:
            by_kind[image_kind(families[record["image"]], trained)].append(record)
        rows.append({**{k: entry[k] for k in ("arch", "parameters", "trained_on", "compute", "train_accuracy",
                                              "train_mean_iou")},
                     "checkpoint": entry["checkpoint"], "trained_families": sorted(trained),
                     "images": fields["images"], "accuracy": fields["accuracy"], "mean_iou": fields["mean_iou"],
                     "seen_in_training": fields["all"]["seen_in_training"],
                     "latency_ms": fields["latency_ms"]["median"],
                     **{kind: {"images": len(own), "accuracy": round(sum(r["correct"] for r in own) / len(own), 5)
                               if own else None,
                               "mean_iou": round(sum(r["iou"] for r in own) / len(own), 5) if own else None}
                        for kind, own in by_kind.items()}})
    return rows


def summarise(records: list[dict[str, Any]], out: Path) -> tuple[dict[str, Any], str]:
    """Table III (and Table II when the run made one) from the records alone."""
    rows = []
    for name in dict.fromkeys(r["object"] for r in sorted(records, key=lambda r: r["trial"])):
        own = [r for r in records if r["object"] == name]
        rows.append({"object": name, "grasp": "top", "scenario": own[0]["scenario"], "arm": "arm",
                     "trials": len(own), "successes": sum(r["outcome"] == "success" for r in own),
                     "paper_successes_of_10": PAPER_PICKS.get(name)})
    paper = all(r["object"] in TABLE_III_OBJECTS for r in rows)
    fields: dict[str, Any] = {
        **experiment_fields("grasp-rectangle", records, rows),
        "drop_error_mm_median": median([r["drop_error_mm"] for r in records if r["outcome"] == "success"]),
    }
    table_ii_body = ""
    if (out / TABLE_II).is_file():
        table_ii = json.loads((out / TABLE_II).read_text())
        fields["table_ii"] = table_ii["models"]
        table_ii_body = (
            f"**Table II** (detection; every image of the dataset from seed {table_ii['seed']} in `dataset/`, none "
            "seen by any model; rectangle metric, top-1; images in brackets):\n\n"
            + markdown_table(["model", "parameters", "train accuracy", "held-out instances", "held-out families",
                              "paper's objects", "all", "mean IoU", "latency ms", "trained on", "compute"],
                             [[m["arch"], m["parameters"], m["train_accuracy"],
                               *(f"{m[k]['accuracy']} ({m[k]['images']})" for k in KINDS), m["accuracy"],
                               m["mean_iou"], m["latency_ms"], m["trained_on"], m["compute"]]
                              for m in table_ii["models"]])
            + "\nHeld-out instances: new shapes of the families a model trained on; held-out families: shapes of "
              "the families it never saw (" + "; ".join(f"{m['arch']} trained on {', '.join(m['trained_families'])}"
                                                        for m in table_ii["models"]) + ").\n"
            + "\nThe paper (Cornell, its split): " + "; ".join(
                f"{arch} train {p['train_accuracy']:.1%} (IoU {p['train_iou']}), test {p['accuracy']:.1%} (IoU {p['iou']})"
                for arch, p in PAPER_TABLE_II.items()) + ".\n\n")
    bar_chart(out / "successes.png", [r["object"] for r in rows], [r["trials"] for r in rows],
              [r["successes"] for r in rows])
    failures = [f"trial {r['trial']} ({r['object']}, yaw {r['yaw_deg']:.0f} deg): {r['outcome']} {r['reason']}"
                for r in records if r["outcome"] != "success"]
    error = fields["estimate_error"]
    body = (f"Sensing: **{fields['sensing']}** (the overhead camera calibrated, colour and depth).\n\n"
            + table_ii_body
            + f"**Table III** (picking): **{fields['successes']}/{len(records)}** picks dropped at the drop place "
              + ("(the paper: 43/50)" if paper else "(a user's objects, each dropped onto the bench and left to "
                 "settle; the paper's figure is for its own five)")
            + f". Outcomes: {fields['outcomes']}.\n\n"
            + markdown_table(["object", "picks", "successes", "paper (of 10)"],
                             [[r["object"], r["trials"], r["successes"], r["paper_successes_of_10"] or "-"]
                              for r in rows])
            + f"\nThe planned grasp against the object as it lay, over the {error['trials']} planned picks: centre "
              f"{error['translation_mm_median']} mm from its axis"
              + ("" if paper else " (a user's object: from its centre of mass; no angle)")
              + f" median ({error['translation_mm_p95']} mm p95), "
              f"closing direction {error['rotation_deg_median']} deg from across it median "
              f"({error['rotation_deg_p95']} deg p95). Drop error over successes: {fields['drop_error_mm_median']} "
              f"mm median.\n"
            + report_tail(fields["timing_s"], failures))
    return fields, body
