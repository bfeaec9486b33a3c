"""Table I of pose-class: the MPCNN's error rate on test I (every image of the split) and on test II (its central
yaws), per object too. An image the segmentation missed (no crop) counts as an error: perception failed on it.
"""

from __future__ import annotations

__all__ = ["PLOTS", "SHIPPED", "evaluate", "summary"]

from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import torch
from matplotlib.figure import Figure

from drake_grasp.catalogue import POSE_CLASS_OBJECTS
from drake_grasp.learning.data.pose_database import load_split
from drake_grasp.learning.devices import resolve_device
from drake_grasp.learning.models.mpcnn import CLASSES
from drake_grasp.learning.models.pose_predictor import (
    SHIPPED,  # the default checkpoint, for the registry
    load_model,
)
from drake_grasp.perception.pose_classes import pose_classes
from drake_grasp.visualization.plots import save_figure

PLOTS = "confusion.png"  # evaluate's figure, in the report's folder


def evaluate(data: Path, checkpoint: Path, *, plots: Path | None = None, device: str = "cpu") -> dict[str, Any]:
    """Table I on ``data``'s test splits: error rates of test I and II, overall and per object (the MPCNN on
    ``device``: cpu, cuda or auto)."""
    where = resolve_device(device)
    net = load_model(checkpoint).to(where)
    fields: dict[str, Any] = {"classes": CLASSES}
    per_object: dict[str, dict[str, Any]] = {o: {"object": o} for o in POSE_CLASS_OBJECTS}
    confusion = np.zeros((CLASSES, CLASSES), np.int64)
    for name, central in (("test1", False), ("test2", True)):
        split = load_split(data, "test1", central_only=central)
        with torch.no_grad():
            predicted = (net(split.images.to(where)).argmax(1).cpu().numpy() if len(split.labels)
                         else np.zeros(0, int))
        labels = split.labels.numpy()
        objects = [r["object"] for r in split.records if r.get("crop") is not None]
        wrong = Counter(o for o, p, t in zip(objects, predicted, labels) if p != t)
        wrong.update(r["object"] for r in split.missed)
        images = Counter(r["object"] for r in split.records)
        errors = sum(wrong.values())
        fields[name] = {"images": len(split.records), "error_rate": round(errors / len(split.records), 5),
                        "missed_crops": len(split.missed)}
        for o in POSE_CLASS_OBJECTS:
            per_object[o][f"{name}_images"] = images[o]
            per_object[o][f"{name}_error_rate"] = round(wrong[o] / images[o], 5) if images[o] else None
        if name == "test1":
            np.add.at(confusion, (labels, predicted), 1)
    for o in POSE_CLASS_OBJECTS:
        per_object[o]["classes"] = sum(1 for c in pose_classes() if c.object == o)
    fields["per_object"] = list(per_object.values())
    if plots is not None:
        _confusion(plots, confusion)
    return fields


def summary(fields: dict[str, Any], checkpoint: Path, data: Path) -> str:
    """report.md's body of :func:`evaluate`'s fields: Table I."""
    from drake_grasp.campaigns.report import markdown_table

    rows = [[r["object"], r["classes"], r["test1_images"], r["test1_error_rate"], r["test2_images"],
             r["test2_error_rate"]] for r in fields["per_object"]]
    return (f"Checkpoint `{checkpoint}` on `{data}`: test I error rate {fields['test1']['error_rate']} "
            f"({fields['test1']['images']} images), test II {fields['test2']['error_rate']} "
            f"({fields['test2']['images']}); the paper: 5.5 % and 1.1 %.\n\n"
            + markdown_table(["object", "classes", "test I images", "test I error", "test II images", "test II error"],
                             rows) + f"\nConfusion matrix: `{PLOTS}`.\n")


def _confusion(path: Path, confusion: np.ndarray) -> None:
    fig = Figure(figsize=(6.4, 5.6), dpi=100)
    ax = fig.subplots()
    image = ax.imshow(confusion, cmap="Blues")
    ax.set(xlabel="predicted class", ylabel="true class", title="test I confusion (44 pose classes)")
    fig.colorbar(image, ax=ax)
    save_figure(fig, path)
