"""Evaluating a grasp-rectangle model on a Cornell-format folder: the rectangle metric (top-1), mean IoU and
latency per split, with a figure of its predictions. A folder none of whose images the model trained on (by
content: :mod:`~drake_grasp.learning.data.provenance`) is scored whole; one it trained on, on its splits' test
sides.
"""

from __future__ import annotations

__all__ = ["PLOTS", "SHIPPED", "evaluate", "summary", "training_accuracy"]

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from matplotlib.figure import Figure

from drake_grasp.errors import UserError
from drake_grasp.io import write_png
from drake_grasp.learning.data.cornell import (
    CornellImage,
    read_depth,
    read_rgb,
)
from drake_grasp.learning.data.provenance import image_hash
from drake_grasp.learning.data.splits import EVALUATION_SPLITS, split_images
from drake_grasp.learning.devices import resolve_device
from drake_grasp.learning.models.rectangle_nets import (
    Prediction,
)
from drake_grasp.learning.models.rectangle_predictor import (
    SHIPPED,  # the default checkpoint, for the registry
    InputGeometry,
    RectanglePredictor,
    load_checkpoint,
    model_from_state,
    rectangle_fields,
)
from drake_grasp.perception.drawing import draw_polygon, draw_rectangle, draw_text
from drake_grasp.perception.rectangles import MATCH_MAX_ANGLE, GraspRectangle, angle_difference, iou, matches_any
from drake_grasp.progress import progress
from drake_grasp.visualization.plots import save_figure


@dataclass
class _Scored:
    """One test image's top prediction against its good rectangles."""

    folder_image: tuple[str, int]
    object_id: str | None
    prediction: Prediction | None
    correct: bool
    iou: float  # the best Jaccard index with any good rectangle
    gated_iou: float  # the best among those within the metric's 30 deg
    latency_s: float
    window_px: float  # the network's window's side in the image's pixels

    def record(self) -> dict[str, Any]:
        r = self.prediction[0] if self.prediction else None
        return {"image": self.folder_image[1], "object": self.object_id, "correct": self.correct,
                "iou": round(self.iou, 4), "score": round(self.prediction[1], 4) if self.prediction else None,
                "rectangle": None if r is None else rectangle_fields(r)}


def _score(predictor: RectanglePredictor, image: CornellImage) -> tuple[_Scored, np.ndarray]:
    rgb, depth = read_rgb(image.rgb_path), read_depth(image)
    try:
        x, matrix = predictor.prepare(rgb, depth, image.focal_px)
    except ValueError as e:
        raise UserError(f"{image.rgb_path}: {e}") from None
    start = time.perf_counter()
    found = predictor.infer(x, 1)
    latency = time.perf_counter() - start
    back = cv2.invertAffineTransform(matrix)
    top = (found[0][0].transformed(back), found[0][1]) if found else None
    ious = [iou(top[0], t) for t in image.positives] if top else [0.0]
    gated = [j for j, t in zip(ious, image.positives) if top and angle_difference(top[0].theta, t.theta)
             < MATCH_MAX_ANGLE]
    return (_Scored((str(image.rgb_path.parent), image.number), image.object_id, top,
                    bool(top) and matches_any(top[0], image.positives), max(ious), max(gated, default=0.0), latency,
                    predictor.geometry.input_px / float(np.hypot(matrix[0, 0], matrix[1, 0]))),
            rgb)


def evaluate(data: Path, checkpoint: Path, *, plots: Path | None = None, split: str | None = None,
             samples: int = 8, device: str = "cpu") -> dict[str, Any]:
    """The rectangle metric (top-1) and mean Jaccard index of ``checkpoint`` on ``data``, with the forward pass
    plus decoding's latency per image: on every image of a folder the model trained on none of (``split`` None or
    "all"), else on the test side of its image-wise and object-wise splits (``split``: only that one). The
    top-level ``images``, ``accuracy``, ``mean_iou`` and ``latency_ms`` are "all"'s or the object-wise split's
    (the image-wise one's when the folder has no object ids, or ``split``'s). ``plots``: accuracy against the
    Jaccard threshold, and ``samples`` annotated test images of each split in ``predictions/`` beside it.
    ``device``: where the model runs (cpu, cuda, auto)."""
    state = load_checkpoint(checkpoint)
    predictor = RectanglePredictor(model_from_state(state), InputGeometry.from_dict(state["geometry"]), top_k=1,
                                   device=resolve_device(device))
    data = Path(data)
    seen = set(state["trained_images"])
    trained = {im.number for im in split_images(data, "all")[1] if image_hash(im) in seen}
    trained_here = bool(trained)
    wanted = [split] if split else ["image", "object"] if trained_here else ["all"]
    scored: dict[tuple[str, int], _Scored] = {}
    results: dict[str, Any] = {}
    for kind in wanted:
        try:
            test = split_images(data, kind)[1]
        except UserError as e:
            if split is not None or kind != "object":
                raise
            results[kind] = {"skipped": str(e)}
            continue
        test = [im for im in test if im.positives]
        if not test:
            raise UserError(f"{data}: no test image with a good rectangle in its {kind}-wise split")
        rows = []
        for n, im in enumerate(progress(test, desc=f"{kind}-wise test", unit="image")):
            key, rgb = (str(im.rgb_path.parent), im.number), None
            if key not in scored:
                scored[key], rgb = _score(predictor, im)
            if plots is not None and n < samples:
                _annotate(plots.parent / "predictions" / f"{kind}_pcd{im.number:04d}.png",
                          read_rgb(im.rgb_path) if rgb is None else rgb, im, scored[key], predictor.geometry)
            rows.append(scored[key])
        latency = 1000 * np.array([r.latency_s for r in rows])
        results[kind] = {
            "images": len(rows), "objects": len({r.object_id for r in rows}),
            "accuracy": round(sum(r.correct for r in rows) / len(rows), 5),
            "mean_iou": round(float(np.mean([r.iou for r in rows])), 5),
            "latency_ms": {"median": round(float(np.median(latency)), 3),
                           "p95": round(float(np.percentile(latency, 95)), 3)},
            "seen_in_training": sum(im.number in trained for im in test),
            "accuracy_by_jaccard": {f"{t:.2f}": round(float(np.mean([r.gated_iou > t for r in rows])), 5)
                                    for t in np.arange(0.1, 0.65, 0.05)},
            "per_image": [r.record() for r in rows]}
    headline = split or ("all" if "all" in results else "object" if "images" in results.get("object", {})
                         else "image")
    if plots is not None:
        _accuracy_plot(plots, {k: v for k, v in results.items() if "images" in v})
    top = results[headline]
    return {"arch": state["arch"], "trained_split": state["split"]["kind"], "trained_on_this_folder": trained_here,
            "split": headline, "images": top["images"], "accuracy": top["accuracy"], "mean_iou": top["mean_iou"],
            "latency_ms": top["latency_ms"], **results}


def training_accuracy(checkpoint: Path, *, limit: int | None = 300) -> dict[str, float | int]:
    """The rectangle metric (top-1) and mean Jaccard index of ``checkpoint`` on the images it was trained on (the
    train sides of its folders' splits, where they were when it trained; at most ``limit``, spread over them):
    Table II's train columns."""
    state = load_checkpoint(checkpoint)
    predictor = RectanglePredictor(model_from_state(state), InputGeometry.from_dict(state["geometry"]), top_k=1)
    images = [im for folder in state["data"] for im in split_images(
        Path(folder["folder"]), state["split"]["kind"], seed=state["split"]["seed"],
        test_fraction=state["split"]["test_fraction"])[0] if im.positives]
    if limit is not None and len(images) > limit:
        images = images[::len(images) // limit][:limit]
    rows = [_score(predictor, im)[0] for im in progress(images, desc="training images", unit="image")]
    return {"images": len(rows), "accuracy": round(sum(r.correct for r in rows) / len(rows), 5),
            "mean_iou": round(float(np.mean([r.iou for r in rows])), 5)}


def summary(fields: dict[str, Any], checkpoint: Path, data: Path) -> str:
    """report.md's body of :func:`evaluate`'s fields."""
    from drake_grasp.campaigns.report import markdown_table

    rows = [[k, v["images"], v["objects"], v["accuracy"], v["mean_iou"], v["latency_ms"]["median"],
             v["seen_in_training"]] for k, v in fields.items() if k in EVALUATION_SPLITS and "images" in v]
    skipped = "".join(f"\n{k}-wise split skipped: {v['skipped']}\n" for k, v in fields.items()
                      if k in EVALUATION_SPLITS and "skipped" in v)
    which = ("all of them: the model trained on none" if fields["split"] == "all"
             else f"the test side of the {fields['split']}-wise split")
    return (f"Checkpoint `{checkpoint}` ({fields['arch']}, trained on the {fields['trained_split']}-wise split) on "
            f"`{data}`: rectangle-metric accuracy (top-1) {fields['accuracy']:.1%} over {fields['images']} test "
            f"images ({which}), mean Jaccard index {fields['mean_iou']:.3f}, forward pass "
            f"plus decoding {fields['latency_ms']['median']:.1f} ms an image (median, CPU). The paper: 78.2 % "
            "(VGG-16) and 83.3 % (ResNet-50) on Cornell.\n\n"
            + markdown_table(["split", "test images", "objects", "accuracy", "mean IoU", "latency ms",
                              "test images trained on"], rows)
            + skipped + "\nAccuracy against the Jaccard threshold: `predictions.png`; sample predictions in "
            "`predictions/` (the good rectangles' jaws red, the prediction yellow).\n")


PLOTS = "predictions.png"  # evaluate's figure, in the report's folder


def _annotate(path: Path, rgb: np.ndarray, image: CornellImage, scored: _Scored, geometry: InputGeometry) -> None:
    """The network's window of the image, enlarged to at least 448 px, with the good rectangles (jaws red,
    opening sides blue) and the prediction (yellow)."""
    rows, cols = rgb.shape[:2]
    side = min(int(round(scored.window_px)), rows, cols)
    x, y = geometry.centre_of((rows, cols))
    left, top = (int(np.clip(round(v - (side - 1) / 2), 0, n - side)) for v, n in ((x, cols), (y, rows)))
    f = max(1, int(np.ceil(448 / side)))
    canvas = cv2.resize(rgb[top:top + side, left:left + side], (side * f, side * f), interpolation=cv2.INTER_NEAREST)

    def placed(r: GraspRectangle) -> np.ndarray:
        return (r.corners() - [left - 0.5, top - 0.5]) * f - 0.5

    for r in image.positives:
        draw_rectangle(canvas, placed(r), thickness=1)
    if scored.prediction:
        draw_polygon(canvas, placed(scored.prediction[0]), thickness=2)
    verdict = "match" if scored.correct else "no match"
    score = f", score {scored.prediction[1]:.2f}" if scored.prediction else ""
    write_png(path, draw_text(canvas, f"pcd{image.number:04d}: {verdict}, IoU {scored.iou:.2f}{score}"))


def _accuracy_plot(path: Path, results: dict[str, Any]) -> None:
    fig = Figure(figsize=(5.6, 3.6), dpi=100)
    ax = fig.subplots()
    for kind, r in results.items():
        thresholds = [float(t) for t in r["accuracy_by_jaccard"]]
        ax.plot(thresholds, list(r["accuracy_by_jaccard"].values()), marker="o", label=f"{kind}-wise ({r['images']})")
    ax.axvline(0.25, color="grey", linestyle=":", label="the metric's 0.25")
    ax.set(xlabel="Jaccard index above", ylabel="top-1 accuracy (angle within 30 deg)", ylim=(0, 1.02),
           title="rectangle metric against its Jaccard threshold")
    ax.legend(fontsize=8)
    save_figure(fig, path)
