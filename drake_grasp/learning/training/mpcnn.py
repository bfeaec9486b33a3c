"""Training pose-class's MPCNN on a database made by ``drake-grasp dataset pose-class``.

The paper's gradient descent (SGD, momentum 0.9 by default; ``adam`` as an option) on the train split's crops,
all classes evenly represented, with a progress bar, a checkpoint after every epoch (written atomically,
resumable with ``resume``), and the loss and accuracy curves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from matplotlib.figure import Figure
from torch import nn

from drake_grasp.catalogue import POSE_CLASS_OBJECTS
from drake_grasp.errors import UserError
from drake_grasp.learning import checkpoints
from drake_grasp.learning.data.pose_database import TABLE, Split, load_split, read_table_height
from drake_grasp.learning.devices import autocast, resolve_device
from drake_grasp.learning.models.mpcnn import CLASSES, MPCNN
from drake_grasp.learning.models.pose_predictor import CHECKPOINT_FORMAT, load_checkpoint
from drake_grasp.perception.pose_classes import CLASS_SPAN_DEG, pose_classes
from drake_grasp.progress import progress
from drake_grasp.visualization.plots import save_figure

GREY_WEIGHTS = (0.299, 0.587, 0.114)  # ITU-R BT.601, as cv2.COLOR_RGB2GRAY


def tinted_grey(colour: torch.Tensor, generator: torch.Generator, spread: float = 0.35) -> torch.Tensor:
    """(N, 3, H, W) RGB crops -> (N, 1, H, W) grey after a random tint per crop: each channel's gain times
    exp(U(-spread, spread)), about the span of the lights' colour temperatures (2700-6500 K tints) that a
    camera's white balance leaves: a warm light darkens a blue part against a red one in the grey image."""
    gains = torch.exp((torch.rand(len(colour), 3, generator=generator) * 2 - 1) * spread)
    weights = torch.tensor(GREY_WEIGHTS)[None] * gains
    return (colour * weights[:, :, None, None]).sum(1, keepdim=True)


def yaw_jacobians(data: Path, records: list[dict[str, Any]]) -> np.ndarray:
    """(N, 2, 2): for each cropped record, d(image point)/d(table point) at the table point under its crop's centre,
    from the database's calibrated camera (``calibration/camera.yaml``) and the table's height the database
    recorded (``calibration/table.json``). It turns a yaw
    about the table's normal into the image's warp (the camera looks 35 deg down: a yaw is no image rotation).
    Identity matrices (a plain image rotation) for a crop of the table seen from above (a record's ``view``
    "table", :func:`~drake_grasp.perception.pose_classifier.crop_corners`), or without a calibrated camera, a
    recorded table height or a segment's box."""
    from drake_grasp.perception.camera import CameraModel

    jacobians = np.tile(np.eye(2), (len(records), 1, 1))
    path, table = data / "calibration" / "camera.yaml", data / "calibration" / TABLE
    if not (path.is_file() and table.is_file()):
        return jacobians
    camera, height, step = CameraModel.from_yaml(path), read_table_height(table), 0.01
    for i, record in enumerate(records):
        if not record.get("box") or record.get("view") == "table":
            continue
        x, y, w, h = record["box"]
        p = camera.ray_to_plane(np.array([[x + w / 2, y + h / 2]]), height)[0]
        if not np.all(np.isfinite(p)):
            continue
        uv, _ = camera.project(np.array([p, p + [step, 0.0, 0.0], p + [0.0, step, 0.0]]))
        jacobians[i] = np.stack([(uv[1] - uv[0]) / step, (uv[2] - uv[0]) / step], axis=1)
    return jacobians


@dataclass
class YawLabels:
    """What relabels a training crop turned by a yaw: each crop's yaw, and its object's first class, number of
    lying classes and upright flag (an upright class keeps its label whatever the yaw)."""
    yaw_deg: torch.Tensor  # (N,) float64
    first: torch.Tensor  # (N,) int64
    lying: torch.Tensor  # (N,) int64
    upright: torch.Tensor  # (N,) bool

    @classmethod
    def of(cls, records: list[dict[str, Any]]) -> YawLabels:
        firsts = {o: min(c.index for c in pose_classes() if c.object == o) for o in POSE_CLASS_OBJECTS}
        lying = {o: sum(1 for c in pose_classes() if c.object == o and not c.upright) for o in POSE_CLASS_OBJECTS}
        return cls(torch.tensor([float(r["yaw_deg"]) for r in records], dtype=torch.float64),
                   torch.tensor([firsts[r["object"]] for r in records]),
                   torch.tensor([lying[r["object"]] for r in records]),
                   torch.tensor([bool(r.get("upright")) for r in records]))

    def labels(self, index: torch.Tensor, delta_deg: torch.Tensor, given: torch.Tensor) -> torch.Tensor:
        """The classes of crops ``index`` turned by ``delta_deg`` (``given``: their classes unturned)."""
        yaw = self.yaw_deg[index] + delta_deg.double()
        k = torch.floor(yaw / CLASS_SPAN_DEG).long() % self.lying[index]
        return torch.where(self.upright[index], given, self.first[index] + k)


def jitter(images: torch.Tensor, generator: torch.Generator, shift_px: float = 2.0, scale: float = 0.06,
           turn: torch.Tensor | None = None, photometric: bool = True) -> torch.Tensor:
    """The crops warped and re-lit, a training augmentation beyond the paper's:

    * shifted by up to ``shift_px`` and scaled by up to ``scale`` (a segmentation's box moves by that much
      between views of one pose), and, with ``turn`` ((N, 2, 2) image warps), turned as that warp says (a yaw
      about the table's normal, see :func:`train`);
    * tone-mapped by a random gamma (0.63-1.6): another light is, to a first order, another tone curve;
    * with ``photometric``: a linear shading ramp across the crop (up to +/-25 %, a light from one side),
      a Gaussian blur (sigma up to 0.8 px, half the crops) and grey-level noise (sigma up to 4 % of the crop's
      own spread: read noise weighs more in a darker frame). (A global gain or contrast would change nothing:
      the network normalises each crop.)"""
    n, size = len(images), images.shape[-1]
    s = 1.0 + (torch.rand(n, generator=generator) * 2 - 1) * scale
    t = (torch.rand(n, 2, generator=generator) * 2 - 1) * shift_px * 2.0 / size
    theta = torch.zeros(n, 2, 3)
    linear = torch.eye(2).expand(n, 2, 2) if turn is None else turn.float()
    theta[:, :, :2] = linear * s[:, None, None]
    theta[:, :, 2] = t
    grid = nn.functional.affine_grid(theta, list(images.shape), align_corners=False)
    moved = nn.functional.grid_sample(images, grid, padding_mode="border", align_corners=False).clamp(0, 255)
    gamma = torch.exp((torch.rand(n, 1, 1, 1, generator=generator) * 2 - 1) * np.log(1.6))
    out = 255.0 * (moved / 255.0) ** gamma
    if not photometric:
        return out
    ramp_dir = torch.rand(n, generator=generator) * 2 * np.pi
    coords = torch.linspace(-1.0, 1.0, size)
    ramp = (torch.cos(ramp_dir)[:, None, None] * coords[None, None, :]
            + torch.sin(ramp_dir)[:, None, None] * coords[None, :, None])[:, None]
    out = out * (1.0 + 0.25 * torch.rand(n, 1, 1, 1, generator=generator) * ramp)
    sigma = 0.8 * torch.rand(n, generator=generator) * (torch.rand(n, generator=generator) < 0.5)
    taps = torch.arange(-2, 3, dtype=torch.float32)
    kernel = torch.exp(-taps[None] ** 2 / (2 * sigma[:, None].clamp(min=1e-3) ** 2))
    kernel = kernel / kernel.sum(1, keepdim=True)  # (n, 5), separable
    padded = nn.functional.pad(out, (2, 2, 2, 2), mode="replicate")
    rows = nn.functional.conv2d(padded.transpose(0, 1), kernel[:, None, None, :], groups=n)
    out = nn.functional.conv2d(rows, kernel[:, None, :, None], groups=n).transpose(0, 1)
    spread = out.std(dim=(2, 3), keepdim=True)
    noise = torch.randn(out.shape, generator=generator) * spread * 0.04 * torch.rand(n, 1, 1, 1, generator=generator)
    return out + noise


def _yaw_warps(jacobians: torch.Tensor, delta_deg: torch.Tensor) -> torch.Tensor:
    """(N, 2, 2) sampling matrices that turn each crop's object by ``delta_deg`` about the table's normal:
    a point moves by J R(delta) J^-1, so the output samples the input at J R(-delta) J^-1."""
    a = torch.deg2rad(-delta_deg.double())
    c, s = torch.cos(a), torch.sin(a)
    rotation = torch.stack([torch.stack([c, -s], -1), torch.stack([s, c], -1)], -2)
    return jacobians @ rotation @ torch.linalg.inv(jacobians)


def _pooled_train_split(folders: list[Path], *, colour: bool) -> tuple[Split, torch.Tensor]:
    """The train splits of ``folders`` as one, with each cropped record's yaw warp (:func:`yaw_jacobians`);
    colour crops only where every database has them."""
    splits = [load_split(d, "train", colour=colour) for d in folders]
    jacobians = np.concatenate([yaw_jacobians(d, [r for r in s.records if r.get("crop") is not None])
                                for d, s in zip(folders, splits)])
    colours = [s.colour for s in splits]
    pooled = Split(torch.cat([s.images for s in splits]), torch.cat([s.labels for s in splits]),
                   [r for s in splits for r in s.records], [r for s in splits for r in s.missed],
                   torch.cat(colours) if all(c is not None for c in colours) else None)
    return pooled, torch.from_numpy(jacobians)


def train(data: Path | Sequence[Path], out: Path, *, epochs: int = 150, optimizer: str = "adam", lr: float = 0.001,
          momentum: float = 0.9, batch: int = 32, seed: int = 0, resume: bool = False, augment: bool = True,
          turn_deg: float = 3.0, shift_px: float = 2.0, tint_spread: float = 0.35, weight_decay: float = 1e-4,
          label_smoothing: float = 0.05, arch: str = "mpcnn", device: str = "cpu") -> dict[str, Any]:
    """Train the MPCNN on the train split of ``data`` (a database, or several made from different seeds: their
train splits pooled); ``out`` is the checkpoint (curves beside it).

    The default recipe (beyond the paper's plain SGD): Adam, its learning rate decayed to zero along a cosine
    over the ``epochs``, weight decay ``weight_decay`` and label smoothing ``label_smoothing`` (the training set
    is 1320 crops for 522 k weights), and :func:`jitter` on every batch. With ``augment``, each crop is also
    turned by a random yaw of up to ``turn_deg`` about the table's normal (through the calibrated camera's
    warp of the table plane, :func:`yaw_jacobians`) and relabelled with the class of its turned yaw (the
    manifest records each training image's yaw): the train split's views 5 deg apart then show the classes'
    edges, which otherwise fall half-way between a class's last view (25 deg into it) and the next class's
    first (30 deg), so test I's views 27 and 29 deg into a class would go to the next one. ``device``: cpu, cuda
    or auto (the augmentation stays on the CPU; each batch goes to the device)."""
    where = resolve_device(device)
    if arch != "mpcnn":
        raise UserError(f"--arch: pose-class trains the MPCNN only (--arch mpcnn), not '{arch}'")
    if epochs < 1:
        raise UserError(f"--epochs must be at least 1 (got {epochs})")
    if optimizer not in ("sgd", "adam"):
        raise UserError(f"--optimizer must be sgd or adam (got '{optimizer}')")
    folders = [Path(data)] if isinstance(data, (str, Path)) else [Path(d) for d in data]
    if not folders:
        raise UserError("--data: no database given")
    split, jacobians = _pooled_train_split(folders, colour=augment)
    cropped = [r for r in split.records if r.get("crop") is not None]
    yaws = YawLabels.of(cropped)
    torch.manual_seed(seed)
    net = MPCNN().to(where)
    step = (torch.optim.SGD(net.parameters(), lr=lr, momentum=momentum, weight_decay=weight_decay)
            if optimizer == "sgd" else torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay))
    batches = -(-len(split.labels) // batch)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        step, lambda i: float(0.5 * (1.0 + np.cos(np.pi * min(i, epochs * batches) / (epochs * batches)))))
    history: dict[str, list[float]] = {"loss": [], "accuracy": []}
    first = 0
    if resume and out.is_file():
        state = load_checkpoint(out)
        if "optimizer" not in state:
            raise UserError(f"{out}: a shipped model without its optimizer's state: train to another --out to resume")
        net.load_state_dict(state["model"])
        step.load_state_dict(state["optimizer"])
        if "schedule" in state:
            schedule.load_state_dict(state["schedule"])
        history, first = state["history"], int(state["epoch"])
    loss_fn = nn.CrossEntropyLoss(label_smoothing=label_smoothing)
    generator = torch.Generator().manual_seed(seed)
    for epoch in progress(range(first, epochs), desc="epochs", unit="epoch", initial=first, total=epochs):
        net.train()
        order = torch.randperm(len(split.labels), generator=generator)
        total, correct, count = 0.0, 0, 0
        for start in range(0, len(order), batch):
            index = order[start:start + batch]
            labels = split.labels[index]
            if augment:
                delta = (torch.rand(len(index), generator=generator, dtype=torch.float64) * 2 - 1) * turn_deg
                labels = yaws.labels(index, delta, labels)
                grey = split.images[index] if split.colour is None else tinted_grey(split.colour[index], generator,
                                                                                        tint_spread)
                images = jitter(grey, generator, shift_px=shift_px, turn=_yaw_warps(jacobians[index], delta))
            else:
                images = split.images[index]
            images, labels = images.to(where), labels.to(where)
            with autocast(where):
                logits = net(images).float()
            loss = loss_fn(logits, labels)
            step.zero_grad()
            loss.backward()
            step.step()
            schedule.step()
            total += loss.item() * len(index)
            correct += int((logits.argmax(1) == labels).sum())
            count += len(index)
        history["loss"].append(total / count)
        history["accuracy"].append(correct / count)
        checkpoints.save_checkpoint(out, {"format": CHECKPOINT_FORMAT, "model": net.state_dict(), "optimizer": step.state_dict(),
                    "schedule": schedule.state_dict(), "epoch": epoch + 1, "history": history, "classes": CLASSES})
    _curves(out.with_suffix(".curves.png"), history)
    return {"checkpoint": str(out), "epochs": epochs, "train_images": len(split.labels),
            "train_missed": len(split.missed), "final_loss": round(history["loss"][-1], 5),
            "final_train_accuracy": round(history["accuracy"][-1], 5), "optimizer": optimizer, "lr": lr,
            "augment": augment, "tint": split.colour is not None, "turn_deg": turn_deg if augment else 0.0,
            "shift_px": shift_px if augment else 0.0, "tint_spread": tint_spread if augment else 0.0,
            "weight_decay": weight_decay, "label_smoothing": label_smoothing}


def _curves(path: Path, history: dict[str, list[float]]) -> None:
    fig = Figure(figsize=(7.0, 3.2), dpi=100)
    loss, accuracy = fig.subplots(1, 2)
    loss.plot(history["loss"])
    loss.set(xlabel="epoch", ylabel="cross-entropy", title="training loss")
    accuracy.plot(history["accuracy"])
    accuracy.set(xlabel="epoch", ylabel="accuracy", title="training accuracy", ylim=(0, 1.02))
    save_figure(fig, path)
