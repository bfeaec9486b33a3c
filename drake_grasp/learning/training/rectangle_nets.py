"""Training the grasp-rectangle models (:mod:`drake_grasp.learning.models.rectangle_nets`) on Cornell-format folders
(``drake-grasp dataset grasp-rectangle``'s, Cornell's own, or any other tool's).

Training: online augmentation (a turn of 0-360 deg, a shift, a small scale change and a left-right mirror,
labels moved by the same pixel map; colour gain and noise; depth noise, tilt and holes), SGD with momentum 0.9
(the paper's, the default of its archs) or AdamW (the compact model's default), the learning rate decayed to
zero along a cosine, a checkpoint after every epoch (atomic, ``weights_only`` loading, resumable), a progress
bar and the loss curves. The checkpoint records the split (:func:`~drake_grasp.learning.data.splits.split_images`),
its seed and fraction, and what it trained on by content (:mod:`~drake_grasp.learning.data.provenance`: every
training image's hash, each folder's seed and hash, the shape families), so evaluation knows the test images it
trained on wherever they lie.

A window in millimetres (the compact model's) is trained on every folder's images resampled to its scale by their
depth and their camera's focal length (the folder's ``camera.yaml``, else Cornell's Kinect), with a scale change of
up to 15 % either way on top for what a median depth and a focal length get wrong.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from matplotlib.figure import Figure
from torch import nn

from drake_grasp.errors import UserError
from drake_grasp.learning import checkpoints
from drake_grasp.learning.data.cornell import (
    CornellImage,
    input_transform,
    read_depth,
    read_rgb,
)
from drake_grasp.learning.data.provenance import folder_record, image_families, image_hash
from drake_grasp.learning.data.splits import SPLIT_SEED, SPLITS, TEST_FRACTION, split_images
from drake_grasp.learning.devices import autocast, resolve_device
from drake_grasp.learning.models.rectangle_nets import (
    ARCHS,
    build,
    load_backbone_state_dict,
    parameter_count,
)
from drake_grasp.learning.models.rectangle_predictor import (
    CHECKPOINT_FORMAT,
    IMAGENET_MEAN,
    IMAGENET_STD,
    InputGeometry,
    load_checkpoint,
    torch_threads,
)
from drake_grasp.perception.rectangles import GraspRectangle
from drake_grasp.progress import progress
from drake_grasp.visualization.plots import save_figure


@dataclass(frozen=True)
class Recipe:
    """An arch's defaults: its input geometry, optimiser, learning rate, epochs, batch, largest shift and the side
    of its training inputs (None: the whole input; a fully convolutional model can train on parts of it)."""

    geometry: InputGeometry
    optimizer: str
    lr: float
    epochs: int
    batch: int
    max_shift_px: float
    train_px: int | None = None
    max_scale: float = 0.05  # augmentation: scale by up to this fraction either way
    config: dict[str, Any] = field(default_factory=dict)


_RGD = InputGeometry(320, 224, "rgd", IMAGENET_MEAN, IMAGENET_STD)


BENCH_PIXEL_MM = 1.82  # mm a pixel of the arm5 bench's camera on its bench (105 cm at 577.3 px)


RECIPES: dict[str, Recipe] = {
    "compact": Recipe(InputGeometry(224, 224, "rgbh", (0.5, 0.5, 0.5, 0.0), (0.25, 0.25, 0.25, 1.0),
                                    reference="surface", pixel_mm=BENCH_PIXEL_MM),
                      "adam", 2e-3, 40, 16, 24.0, train_px=128, max_scale=0.15),
    # The paper's (sec. V-B): SGD with momentum 0.9, learning rate 1e-4, batch 64, 50 (VGG-16) and 30 epochs.
    "vgg16": Recipe(_RGD, "sgd", 1e-4, 50, 64, 50.0),
    "resnet50": Recipe(_RGD, "sgd", 1e-4, 30, 64, 50.0),
}


@dataclass
class _Window:
    """A training image held in memory: the part of it any augmented input can reach (about 1 MB for the compact
    model's geometry), on the window's scale (a window in millimetres: resampled to it; else the image's pixels)."""

    rgb: np.ndarray  # uint8
    depth: np.ndarray  # float32 metres, NaN = none
    offset: tuple[float, float]  # (x, y) of the window's top-left pixel in the (resampled) image
    shape: tuple[float, float]  # the (resampled) image's (rows, columns)
    centre: tuple[float, float]  # the input window's centre (x, y) there
    crop: float  # the input window's side there
    positives: tuple[GraspRectangle, ...]  # there
    negatives: tuple[GraspRectangle, ...]


def _window(image: CornellImage, geometry: InputGeometry, recipe: Recipe) -> _Window:
    rgb, depth = read_rgb(image.rgb_path), read_depth(image)
    if depth.shape != rgb.shape[:2]:
        raise UserError(f"{image.rgb_path}: the colour image is {rgb.shape[1]}x{rgb.shape[0]}, its depth "
                        f"{depth.shape[1]}x{depth.shape[0]}")
    rows, cols = rgb.shape[:2]
    try:
        pixel_mm = geometry.image_pixel_mm(depth, image.focal_px)
    except ValueError as e:
        raise UserError(f"{image.rgb_path}: {e}") from None
    k = 1.0 if pixel_mm is None else pixel_mm / geometry.pixel_mm  # window pixels an image pixel
    crop = geometry.crop_of(pixel_mm) * k
    x, y = (k * (v + 0.5) - 0.5 for v in geometry.centre_of((rows, cols)))
    side = int(np.ceil(crop * np.sqrt(2) * (1 + recipe.max_scale) + 2 * recipe.max_shift_px)) + 2
    x0, y0 = (int(np.floor(v - (side - 1) / 2)) for v in (x, y))
    scale = np.array([[k, 0.0, (k - 1) / 2], [0.0, k, (k - 1) / 2]])
    move = scale - np.array([[0.0, 0.0, x0], [0.0, 0.0, y0]])
    flags = cv2.INTER_NEAREST if k == 1.0 else cv2.INTER_LINEAR
    rgb = cv2.warpAffine(rgb, move, (side, side), flags=flags, borderMode=cv2.BORDER_REPLICATE)
    depth = cv2.warpAffine(depth, move, (side, side), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
    return _Window(rgb, depth, (float(x0), float(y0)), (rows * k, cols * k), (x, y), crop,
                   tuple(r.transformed(scale) for r in image.positives),
                   tuple(r.transformed(scale) for r in image.negatives))


def _augmented(window: _Window, geometry: InputGeometry, recipe: Recipe,
               rng: np.random.Generator) -> tuple[np.ndarray, list[GraspRectangle], list[GraspRectangle]]:
    """One random training input of an image and its good and bad rectangles in the input's pixels: the whole
    input, or (``recipe.train_px`` smaller than it) a square of that side around one of the good ones, for speed."""
    shift = recipe.max_shift_px
    matrix = input_transform(window.shape, tuple(rng.uniform(-shift, shift, 2)), float(rng.uniform(0, 2 * np.pi)),
                             crop_px=window.crop, input_px=geometry.input_px, centre=window.centre,
                             scale=float(np.exp(rng.uniform(-recipe.max_scale, recipe.max_scale))),
                             mirror=bool(rng.random() < 0.5))
    rectangles = [r.transformed(matrix) for r in window.positives]
    negatives = [r.transformed(matrix) for r in window.negatives]
    size = recipe.train_px or geometry.input_px
    if size < geometry.input_px:  # a corner on the networks' coarsest grid, 8 px
        around = rectangles[int(rng.integers(len(rectangles)))]
        left, top = (float(np.clip(c - size / 2 + rng.uniform(-size / 4, size / 4), 0, geometry.input_px - size)
                           // 8 * 8) for c in (around.x, around.y))
        matrix = matrix - np.array([[0.0, 0.0, left], [0.0, 0.0, top]])
        rectangles = [r.translated(-left, -top) for r in rectangles]
        negatives = [r.translated(-left, -top) for r in negatives]
    local = matrix.copy()
    local[:, 2] += matrix[:, :2] @ np.array(window.offset)
    colour, depth = geometry.warp(window.rgb, window.depth, local, size=size)
    gain = np.exp(rng.uniform(-0.25, 0.25) + rng.uniform(-0.1, 0.1, 3)).astype(np.float32)
    colour = colour * gain + np.float32(rng.uniform(-0.04, 0.04))
    colour += rng.standard_normal(colour.shape, dtype=np.float32) * np.float32(rng.uniform(0, 0.02))
    ramp = (np.arange(size, dtype=np.float32) - size / 2) / geometry.input_px
    tilt = rng.uniform(-0.004, 0.004, 2).astype(np.float32)
    depth = depth + tilt[0] * ramp[None, :] + tilt[1] * ramp[:, None]
    depth += rng.standard_normal(depth.shape, dtype=np.float32) * np.float32(rng.uniform(0, 0.002))
    depth[rng.random(depth.shape, dtype=np.float32) < rng.uniform(0, 0.01)] = np.nan
    return geometry.normalise(np.clip(colour, 0, 1), depth), rectangles, negatives


def _collate(targets: list[dict[str, np.ndarray]]) -> dict[str, torch.Tensor]:
    return {k: torch.from_numpy(np.stack([t[k] for t in targets])) for k in targets[0]}


def train(data: Path | Sequence[Path], out: Path, *, arch: str = "compact", epochs: int | None = None,
          optimizer: str | None = None, lr: float | None = None, momentum: float = 0.9, batch: int | None = None,
          seed: int = 0, resume: bool = False, split: str = "object", backbone: Path | None = None,
          weight_decay: float = 1e-4, threads: int | None = None, device: str = "cpu") -> dict[str, Any]:
    """Train ``arch`` (:data:`~drake_grasp.learning.models.rectangle_nets.ARCHS`) on the train side of ``split`` of
    each folder of ``data`` (pooled); ``out`` is the checkpoint (its curves beside it). Options left None take
    the arch's :data:`RECIPES`. ``backbone``: a torchvision-style state_dict for a paper arch's backbone
    (:func:`~drake_grasp.learning.models.rectangle_nets.load_backbone_state_dict`). ``threads``: torch's threads
    while training (None: torch's default; on a machine whose cores are busy with other work, 1 is several times
    faster than more). ``device``: cpu, cuda or auto (mixed precision on a GPU)."""
    where = resolve_device(device)
    if arch not in ARCHS:
        raise UserError(f"--arch: unknown grasp-rectangle model '{arch}' (known: {', '.join(ARCHS)})")
    if split not in SPLITS:
        raise UserError(f"--split: a model trains on the image-wise or object-wise split's train side (got '{split}')")
    recipe = RECIPES[arch]
    epochs = recipe.epochs if epochs is None else epochs
    optimizer = optimizer or recipe.optimizer
    lr = recipe.lr if lr is None else lr
    batch = recipe.batch if batch is None else batch
    if epochs < 1:
        raise UserError(f"--epochs must be at least 1 (got {epochs})")
    if batch < 2:
        raise UserError(f"--batch must be at least 2 (got {batch}): the models normalise over a batch")
    if optimizer not in ("sgd", "adam"):
        raise UserError(f"--optimizer must be sgd or adam (got '{optimizer}')")
    if threads is not None and threads < 1:
        raise UserError(f"--threads must be at least 1 (got {threads})")
    folders = [Path(data)] if isinstance(data, (str, Path)) else [Path(d) for d in data]
    if not folders:
        raise UserError("--data: no folder given")
    geometry = recipe.geometry
    torch.manual_seed(seed)
    net = build(arch, {"in_channels": geometry.in_channels, **recipe.config}).to(where)
    if backbone is not None:
        if net.kind != "two_head":
            raise UserError(f"--backbone loads a VGG-16 or ResNet-50 state_dict: not for --arch {arch}")
        load_backbone_state_dict(net, backbone)
    by_folder = [[im for im in split_images(folder, split)[0] if im.positives] for folder in folders]
    images = [im for own in by_folder for im in own]
    windows = [_window(im, geometry, recipe) for im in progress(images, desc="loading", unit="image")]
    hashes = [[image_hash(im) for im in own] for own in by_folder]
    if len(windows) < batch:
        raise UserError(f"--data: {len(windows)} training images with a good rectangle, fewer than a batch of {batch}")
    step = (torch.optim.SGD(net.parameters(), lr=lr, momentum=momentum, weight_decay=weight_decay)
            if optimizer == "sgd" else torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay))
    total_steps = epochs * (len(windows) // batch)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        step, lambda i: float(0.5 * (1.0 + np.cos(np.pi * min(i, total_steps) / total_steps))))
    trained_on = [folder_record(f, own) for f, own in zip(folders, hashes)]
    shown = [image_families(folder) for folder in folders]  # image -> families, for a drake-grasp dataset
    families = sorted({f for of_folder, own in zip(shown, by_folder) for im in own
                       for f in of_folder.get(im.number, [])})
    history: dict[str, list[float]] = {}
    first = 0
    if resume and out.is_file():
        state = load_checkpoint(out)
        if "optimizer" not in state:
            raise UserError(f"{out}: a shipped model without its optimizer's state: train to another --out to resume")
        if (state["arch"], [d["sha256"] for d in state["data"]], state["split"]["kind"]) != (
                arch, [d["sha256"] for d in trained_on], split):
            raise UserError(f"{out}: trained as --arch {state['arch']} --split {state['split']['kind']} on "
                            f"{' '.join(d['folder'] for d in state['data'])} (by content): resume with the same")
        net.load_state_dict(state["model"])
        step.load_state_dict(state["optimizer"])
        schedule.load_state_dict(state["schedule"])
        history, first = state["history"], int(state["epoch"])
    about = {"format": CHECKPOINT_FORMAT, "arch": arch,
             "config": {"in_channels": geometry.in_channels, **recipe.config}, "geometry": geometry.as_dict(), "epochs": epochs, "data": trained_on,
             "split": {"kind": split, "seed": SPLIT_SEED, "test_fraction": TEST_FRACTION},
             "train_images": len(windows), "trained_images": [h for own in hashes for h in own],
             "families": families, "seed": seed,
             "recipe": {"optimizer": optimizer, "lr": lr, "momentum": momentum, "batch": batch,
                        "weight_decay": weight_decay, "max_shift_px": recipe.max_shift_px, "train_px": recipe.train_px,
                        "max_scale": recipe.max_scale,
                        "backbone": None if backbone is None else str(backbone)}}

    def save(epoch: int) -> None:
        checkpoints.save_checkpoint(out, {**about, "model": net.state_dict(), "optimizer": step.state_dict(),
                    "schedule": schedule.state_dict(), "epoch": epoch + 1, "history": history})

    with torch_threads(threads):
        _epochs(net, step, schedule, windows, geometry, recipe, history, first=first, epochs=epochs, batch=batch,
                seed=seed, save=save, device=where)
    _curves(out.with_suffix(".curves.png"), history)
    return {"checkpoint": str(out), "arch": arch, "parameters": parameter_count(net), "epochs": epochs,
            "split": split, "train_images": len(windows), "final_loss": round(history["loss"][-1], 5),
            "optimizer": optimizer, "lr": lr, "batch": batch, "geometry": geometry.as_dict(), "device": where.type}


def _epochs(net: nn.Module, step: torch.optim.Optimizer, schedule: torch.optim.lr_scheduler.LRScheduler,
            windows: list[_Window], geometry: InputGeometry, recipe: Recipe, history: dict[str, list[float]], *,
            first: int, epochs: int, batch: int, seed: int, save: Callable[[int], None],
            device: torch.device = torch.device("cpu")) -> None:
    """Epochs ``first`` .. ``epochs`` - 1 of training, each on every image once, augmented (the last incomplete
    batch dropped), its mean losses appended to ``history`` and ``save(epoch)`` called after it."""
    batches = len(windows) // batch
    for epoch in progress(range(first, epochs), desc="epochs", unit="epoch", initial=first, total=epochs):
        net.train()
        rng = np.random.default_rng([seed, epoch])
        torch.manual_seed(seed * 100_003 + epoch)
        order = rng.permutation(len(windows))
        sums: dict[str, float] = {}
        for b in progress(range(batches), desc=f"epoch {epoch + 1}", unit="batch", leave=False):
            inputs, targets = [], []
            for i in order[b * batch:(b + 1) * batch]:
                x, rectangles, negatives = _augmented(windows[i], geometry, recipe, rng)
                inputs.append(x)
                targets.append(net.encode(rectangles, x.shape[-1], rng, negatives))
            with autocast(device):
                output = net(torch.from_numpy(np.stack(inputs)).to(device))
            loss, parts = net.loss(output.float(), {k: v.to(device) for k, v in _collate(targets).items()})
            step.zero_grad()
            loss.backward()
            step.step()
            schedule.step()
            for k, v in {"loss": loss.item(), **parts}.items():
                sums[k] = sums.get(k, 0.0) + v
        for k, v in sums.items():
            history.setdefault(k, []).append(v / batches)
        save(epoch)


def _curves(path: Path, history: dict[str, list[float]]) -> None:
    fig = Figure(figsize=(6.4, 3.6), dpi=100)
    ax = fig.subplots()
    for k, values in history.items():
        ax.plot(range(1, len(values) + 1), values, label=k, linewidth=2 if k == "loss" else 1)
    ax.set(xlabel="epoch", ylabel="loss", title="training loss (the sum and its parts)", yscale="log")
    ax.legend(fontsize=8)
    save_figure(fig, path)
