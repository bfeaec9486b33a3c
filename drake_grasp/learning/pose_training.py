"""Training and evaluating pose-class's MPCNN on a database made by ``drake-grasp dataset pose-class``.

Training is the paper's gradient descent (SGD, momentum 0.9 by default; ``adam`` as an option) on the train
split's crops, all classes evenly represented, with a progress bar, a checkpoint after every epoch (written
atomically, resumable with ``resume``), and the loss and accuracy curves. Checkpoints hold plain tensors and
numbers only and load with ``weights_only=True``.

Evaluation gives Table I: the error rate on test I (every image of the split) and on test II (its central
yaws), per object too. An image the segmentation missed (no crop) counts as an error: perception failed on it.
"""

from __future__ import annotations

import io
import json
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from matplotlib.figure import Figure
from torch import nn

from drake_grasp.catalogue import POSE_CLASS_OBJECTS
from drake_grasp.errors import UserError
from drake_grasp.experiments.campaign import RECORDS
from drake_grasp.grasping.pose_classes import pose_classes
from drake_grasp.io import atomic_write_bytes
from drake_grasp.learning.mpcnn import CLASSES, MPCNN
from drake_grasp.paths import models_root
from drake_grasp.progress import progress
from drake_grasp.visualization.plots import save_figure

CHECKPOINT_FORMAT = "drake_grasp/mpcnn/1"
SHIPPED = models_root() / "pose_class" / "mpcnn.pt"  # trained by `drake-grasp train pose-class` (README)


@dataclass
class Split:
    images: torch.Tensor  # (N, 1, 46, 46) float32, grey levels
    labels: torch.Tensor  # (N,) int64
    records: list[dict[str, Any]]  # the manifest lines, in order (missed images included, without a crop)
    missed: list[dict[str, Any]]


def load_split(data: Path, split: str, central_only: bool = False) -> Split:
    """The crops and classes of one split ("train", "test1"; ``central_only``: test II) of a database."""
    manifest = data / RECORDS
    if not manifest.is_file():
        raise UserError(f"{manifest}: no pose-class database here (make one with drake-grasp dataset pose-class)")
    records = []
    for number, line in enumerate(manifest.read_text().splitlines(), start=1):
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            raise UserError(f"{manifest}: line {number} is not a record") from None
        if record.get("split") == split and (record.get("central") or not central_only):
            records.append(record)
    if not records:
        raise UserError(f"{manifest}: no '{split}' images")
    images, labels, missed = [], [], []
    for record in records:
        if record.get("crop") is None:
            missed.append(record)
            continue
        crop = cv2.imread(str(data / record["crop"]), cv2.IMREAD_GRAYSCALE)
        if crop is None or crop.shape != (46, 46):
            raise UserError(f"{data / record['crop']}: not a 46x46 grey crop")
        images.append(crop)
        labels.append(int(record["class"]))
    tensor = torch.from_numpy(np.stack(images).astype(np.float32)[:, None]) if images else torch.zeros(0, 1, 46, 46)
    return Split(tensor, torch.tensor(labels, dtype=torch.int64), records, missed)


def _save(path: Path, state: dict[str, Any]) -> Path:
    buffer = io.BytesIO()
    torch.save(state, buffer)
    return atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """A checkpoint written by :func:`train` (``weights_only=True``: tensors and plain values only)."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise UserError(f"{path}: no such checkpoint") from None
    except Exception as e:  # a truncated or foreign file, or one that needs pickled objects
        raise UserError(f"{path}: not a drake-grasp MPCNN checkpoint ({type(e).__name__})") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise UserError(f"{path}: not a drake-grasp MPCNN checkpoint (format {state.get('format')!r})")
    return state


def load_model(path: str | Path) -> MPCNN:
    net = MPCNN()
    net.load_state_dict(load_checkpoint(path)["model"])
    return net.eval()


def jitter(images: torch.Tensor, generator: torch.Generator, shift_px: float = 2.0, scale: float = 0.06
           ) -> torch.Tensor:
    """The crops shifted by up to ``shift_px`` and scaled by up to ``scale`` (a segmentation's box moves by that
    much between views of one pose) and tone-mapped by a random gamma (0.63-1.6): a training augmentation beyond
    the paper's."""
    n = len(images)
    s = 1.0 + (torch.rand(n, generator=generator) * 2 - 1) * scale
    t = (torch.rand(n, 2, generator=generator) * 2 - 1) * shift_px * 2.0 / images.shape[-1]
    theta = torch.zeros(n, 2, 3)
    theta[:, 0, 0] = theta[:, 1, 1] = s
    theta[:, :, 2] = t
    grid = nn.functional.affine_grid(theta, list(images.shape), align_corners=False)
    moved = nn.functional.grid_sample(images, grid, padding_mode="border", align_corners=False)
    # Another light is, to a first order, another tone curve: a random gamma per crop.
    gamma = torch.exp((torch.rand(n, 1, 1, 1, generator=generator) * 2 - 1) * np.log(1.6))
    return 255.0 * (moved.clamp(0, 255) / 255.0) ** gamma


def train(data: Path, out: Path, *, epochs: int = 60, optimizer: str = "sgd", lr: float = 0.01,
          momentum: float = 0.9, batch: int = 32, seed: int = 0, resume: bool = False, augment: bool = True
          ) -> dict[str, Any]:
    """Train the MPCNN on ``data``'s train split; ``out`` is the checkpoint (curves beside it)."""
    if epochs < 1:
        raise UserError(f"--epochs must be at least 1 (got {epochs})")
    if optimizer not in ("sgd", "adam"):
        raise UserError(f"--optimizer must be sgd or adam (got '{optimizer}')")
    split = load_split(data, "train")
    torch.manual_seed(seed)
    net = MPCNN()
    step = (torch.optim.SGD(net.parameters(), lr=lr, momentum=momentum) if optimizer == "sgd"
            else torch.optim.Adam(net.parameters(), lr=lr))
    history: dict[str, list[float]] = {"loss": [], "accuracy": []}
    first = 0
    if resume and out.is_file():
        state = load_checkpoint(out)
        if "optimizer" not in state:
            raise UserError(f"{out}: a shipped model without its optimizer's state: train to another --out to resume")
        net.load_state_dict(state["model"])
        step.load_state_dict(state["optimizer"])
        history, first = state["history"], int(state["epoch"])
    loss_fn = nn.CrossEntropyLoss()
    generator = torch.Generator().manual_seed(seed)
    for epoch in progress(range(first, epochs), desc="epochs", unit="epoch", initial=first, total=epochs):
        net.train()
        order = torch.randperm(len(split.labels), generator=generator)
        total, correct, count = 0.0, 0, 0
        for start in range(0, len(order), batch):
            index = order[start:start + batch]
            images = jitter(split.images[index], generator) if augment else split.images[index]
            logits = net(images)
            loss = loss_fn(logits, split.labels[index])
            step.zero_grad()
            loss.backward()
            step.step()
            total += loss.item() * len(index)
            correct += int((logits.argmax(1) == split.labels[index]).sum())
            count += len(index)
        history["loss"].append(total / count)
        history["accuracy"].append(correct / count)
        _save(out, {"format": CHECKPOINT_FORMAT, "model": net.state_dict(), "optimizer": step.state_dict(),
                    "epoch": epoch + 1, "history": history, "classes": CLASSES})
    _curves(out.with_suffix(".curves.png"), history)
    return {"checkpoint": str(out), "epochs": epochs, "train_images": len(split.labels),
            "train_missed": len(split.missed), "final_loss": round(history["loss"][-1], 5),
            "final_train_accuracy": round(history["accuracy"][-1], 5), "optimizer": optimizer, "augment": augment}


def evaluate(data: Path, checkpoint: Path, *, plots: Path | None = None) -> dict[str, Any]:
    """Table I on ``data``'s test splits: error rates of test I and II, overall and per object."""
    net = load_model(checkpoint)
    fields: dict[str, Any] = {"classes": CLASSES}
    per_object: dict[str, dict[str, Any]] = {o: {"object": o} for o in POSE_CLASS_OBJECTS}
    confusion = np.zeros((CLASSES, CLASSES), np.int64)
    for name, central in (("test1", False), ("test2", True)):
        split = load_split(data, "test1", central_only=central)
        with torch.no_grad():
            predicted = net(split.images).argmax(1).numpy() if len(split.labels) else np.zeros(0, int)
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


def _curves(path: Path, history: dict[str, list[float]]) -> None:
    fig = Figure(figsize=(7.0, 3.2), dpi=100)
    loss, accuracy = fig.subplots(1, 2)
    loss.plot(history["loss"])
    loss.set(xlabel="epoch", ylabel="cross-entropy", title="training loss")
    accuracy.plot(history["accuracy"])
    accuracy.set(xlabel="epoch", ylabel="accuracy", title="training accuracy", ylim=(0, 1.02))
    save_figure(fig, path)


def _confusion(path: Path, confusion: np.ndarray) -> None:
    fig = Figure(figsize=(6.4, 5.6), dpi=100)
    ax = fig.subplots()
    image = ax.imshow(confusion, cmap="Blues")
    ax.set(xlabel="predicted class", ylabel="true class", title="test I confusion (44 pose classes)")
    fig.colorbar(image, ax=ax)
    save_figure(fig, path)
