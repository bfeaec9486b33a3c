"""Training, evaluating and running the grasp-rectangle models (:mod:`drake_grasp.learning.rectangle_models`) on
Cornell-format folders (``drake-grasp dataset grasp-rectangle``'s, Cornell's own, or any other tool's).

Input geometry (:class:`InputGeometry`, stored in every checkpoint so the predictor reproduces it): a square
window of the image, resized to the network's input. The paper's archs take its RG-D image of the centre 320x320
window resized to 224 (sec. V-A). The compact model takes RGB plus the height above the window's median depth from
a 224x224 window at full resolution, centred on the span of its training rectangles: the bench's camera, 105 cm
up, sees a 1-4 cm opening as 6-23 pixels, which the paper's downscale would shrink to 4-16, and the bench's
presented area lies above the image's centre.

Splits: each folder is split image-wise or object-wise (:func:`split_images`) with a fixed seed, so training
(its train side, object-wise by default) and evaluation (the test side) agree; the checkpoint records the split,
its seed and fraction and the folders it trained on, and evaluation counts the test images it trained on.

Training: online augmentation (a turn of 0-360 deg, a shift, a small scale change and a left-right mirror,
labels moved by the same pixel map; colour gain and noise; depth noise, tilt and holes), SGD with momentum 0.9
(the paper's, the default of its archs) or AdamW (the compact model's default), the learning rate decayed to
zero along a cosine, a checkpoint after every epoch (atomic, ``weights_only`` loading, resumable), a progress
bar and the loss curves.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from matplotlib.figure import Figure
from torch import nn

from drake_grasp.errors import UserError
from drake_grasp.learning import checkpoints
from drake_grasp.grasping.rectangles import MATCH_MAX_ANGLE, GraspRectangle, angle_difference, iou, matches_any
from drake_grasp.io import write_png
from drake_grasp.learning.cornell import (
    CornellImage,
    find_cornell,
    image_wise_split,
    input_transform,
    object_wise_split,
    read_depth,
    read_rgb,
    rgd_image,
)
from drake_grasp.learning.rectangle_models import ARCHS, Prediction, build, load_backbone_state_dict, parameter_count
from drake_grasp.paths import models_root
from drake_grasp.progress import progress
from drake_grasp.visualization.images import draw_polygon, draw_rectangle, draw_text
from drake_grasp.visualization.plots import save_figure

CHECKPOINT_FORMAT = "drake_grasp/grasp_rectangle/1"
SHIPPED = models_root() / "grasp_rectangle" / "compact.pt"  # trained by `drake-grasp train grasp-rectangle` (README)
SPLITS = ("image", "object")
EVALUATION_SPLITS = (*SPLITS, "all")  # "all": every image, the test of a folder no training came from
SPLIT_SEED = 0  # the splits' shuffle, the same for training and evaluation
TEST_FRACTION = 0.2
IMAGENET_MEAN, IMAGENET_STD = (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)


SURFACE_BAND_M = (-0.006, 0.02)  # m about the fitted surface a depth counts as the background's (objects are nearer)


def background_surface(depth: np.ndarray, valid: np.ndarray, iterations: int = 3) -> np.ndarray:
    """HxW float32: the quadratic surface d(u, v) fitted by least squares to the valid depths of a window (every
    4th pixel), refitted on those within SURFACE_BAND_M of it, so that what stands on the surface is left out."""
    rows, cols = depth.shape
    v, u = np.mgrid[0:rows:4, 0:cols:4]
    sample = valid[::4, ::4]
    if sample.sum() < 6:
        return np.full(depth.shape, np.median(depth[valid]) if valid.any() else 0.0, np.float32)

    def basis(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        x, y = u / cols * 2 - 1, v / rows * 2 - 1
        return np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=-1)

    A, d = basis(u[sample], v[sample]), depth[::4, ::4][sample]
    keep = np.ones(len(d), bool)
    for _ in range(iterations):
        coefficients = np.linalg.lstsq(A[keep], d[keep], rcond=None)[0]
        residual = d - A @ coefficients
        inside = (residual > SURFACE_BAND_M[0]) & (residual < SURFACE_BAND_M[1])
        if inside.sum() < 6:
            break
        keep = inside
    v_all, u_all = np.mgrid[0:rows, 0:cols]
    return (basis(u_all.astype(np.float32), v_all.astype(np.float32)) @ coefficients.astype(np.float32)).astype(
        np.float32)


@dataclass(frozen=True)
class InputGeometry:
    """How a camera image becomes a network input: the ``crop_px`` square about ``centre``, resized to
    ``input_px``, as ``channels``: "rgbh" (RGB and the height above the window's median depth in units of
    ``depth_scale_m``, no depth (NaN, inf, 0) counting as that median) or "rgd" (the paper's RG-D: blue replaced
    by the depth, 0.5-2.5 m over 0-255); then each channel less ``mean`` over ``std`` (colours in 0-1)."""

    crop_px: int
    input_px: int
    channels: str
    mean: tuple[float, ...]
    std: tuple[float, ...]
    depth_scale_m: float = 0.1
    centre: tuple[float, float] | None = None  # px (x, y) of the window's centre; None: the image's
    # "rgbh"'s reference the heights are measured from: "median" (the window's median depth) or "surface" (a
    # quadratic surface fitted to the window's depth, robust to the objects on it: a tilted camera's plane, or the
    # bowl of a depth taken as each point's range, as the reference loaders read Cornell's clouds, come out flat)
    reference: str = "median"

    def centre_of(self, image_shape: tuple[int, int]) -> tuple[float, float]:
        """The window's centre (x, y) in an image of ``image_shape`` (rows, columns)."""
        rows, cols = image_shape
        return self.centre if self.centre is not None else ((cols - 1) / 2, (rows - 1) / 2)

    def matrix(self, image_shape: tuple[int, int], *, shift: tuple[float, float] = (0.0, 0.0), angle: float = 0.0,
               scale: float = 1.0, mirror: bool = False) -> np.ndarray:
        """2x3 pixel map from a full image (rows, columns) to the input: the window shifted by ``shift``
        (dx, dy), turned by ``angle`` rad counter-clockwise on screen and scaled by ``scale`` about its centre,
        mirrored left-right with ``mirror``, resized (pixel edges kept, as ``cv2.resize`` does)."""
        return input_transform(image_shape, shift, angle, crop_px=self.crop_px, input_px=self.input_px,
                               centre=self.centre_of(image_shape), scale=scale, mirror=mirror)

    def warp(self, rgb: np.ndarray, depth: np.ndarray, matrix: np.ndarray,
             size: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The colour (HxWx3, 0-1 float32) and depth (metres, NaN = none) of the input under ``matrix`` (its top-left
        ``size`` square; all of it by default); what lies past the image's edge repeats its edge."""
        size = (size or self.input_px,) * 2
        colour = cv2.warpAffine(rgb, matrix, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        depth = cv2.warpAffine(np.asarray(depth, np.float32), matrix, size, flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_REPLICATE)
        return colour.astype(np.float32) / 255.0, depth

    def normalise(self, colour: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """(C, S, S) float32 network input from :meth:`warp`'s colour and depth."""
        if self.channels == "rgd":
            rgd = rgd_image(np.rint(np.clip(colour, 0, 1) * 255).astype(np.uint8), depth)
            image = rgd.astype(np.float32) / 255.0
        else:
            valid = np.isfinite(depth) & (depth > 0)
            reference = background_surface(depth, valid) if self.reference == "surface" else np.float32(
                np.median(depth[::4, ::4][valid[::4, ::4]]) if valid[::4, ::4].any() else 0.0)
            height = (reference - np.where(valid, depth, reference)) / self.depth_scale_m
            image = np.dstack([colour, np.clip(height, -0.5, 2.0)])
        image = (image - np.asarray(self.mean, np.float32)) / np.asarray(self.std, np.float32)
        return np.ascontiguousarray(image.transpose(2, 0, 1), dtype=np.float32)

    @property
    def in_channels(self) -> int:
        return 3 if self.channels == "rgd" else 4

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> InputGeometry:
        centre = values.get("centre")
        return cls(**{**values, "mean": tuple(values["mean"]), "std": tuple(values["std"]),
                      "centre": None if centre is None else tuple(centre)})

    def centred_on(self, rectangles: Sequence[GraspRectangle]) -> InputGeometry:
        """This geometry with its window centred on the span of ``rectangles``' centres (on whole pixels)."""
        xs, ys = np.array([r.x for r in rectangles]), np.array([r.y for r in rectangles])
        c = (self.crop_px - 1) / 2
        return replace(self, centre=tuple(float(np.round((v.min() + v.max()) / 2 - c) + c) for v in (xs, ys)))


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
    centre_on_labels: bool = False  # the window centred on the span of the training rectangles, else the image's
    config: dict[str, Any] = field(default_factory=dict)


_RGD = InputGeometry(320, 224, "rgd", IMAGENET_MEAN, IMAGENET_STD)
RECIPES: dict[str, Recipe] = {
    "compact": Recipe(InputGeometry(224, 224, "rgbh", (0.5, 0.5, 0.5, 0.0), (0.25, 0.25, 0.25, 1.0),
                                    reference="surface"),
                      "adam", 2e-3, 40, 16, 24.0, train_px=128, centre_on_labels=True),
    # The paper's (sec. V-B): SGD with momentum 0.9, learning rate 1e-4, batch 64, 50 (VGG-16) and 30 epochs.
    "vgg16": Recipe(_RGD, "sgd", 1e-4, 50, 64, 50.0),
    "resnet50": Recipe(_RGD, "sgd", 1e-4, 30, 64, 50.0),
}


def split_images(folder: Path, split: str, *, seed: int = SPLIT_SEED,
                 test_fraction: float = TEST_FRACTION) -> tuple[list[CornellImage], list[CornellImage]]:
    """(train, test) of a Cornell folder's images: ``split`` "image" (shuffled) or "object" (no object on both
    sides; the folder needs object ids, Cornell's z.txt), shuffled by ``seed``; "all": none to train, all to test."""
    if split not in EVALUATION_SPLITS:
        raise UserError(f"--split must be one of {', '.join(EVALUATION_SPLITS)} (got '{split}')")
    if split == "all":
        return [], find_cornell(folder)
    splitter = image_wise_split if split == "image" else object_wise_split
    return splitter(find_cornell(folder), np.random.default_rng(seed), test_fraction)


@dataclass
class _Window:
    """A training image held in memory: the part of it any augmented input can reach (about 1 MB for the compact
    model's geometry)."""

    rgb: np.ndarray  # uint8
    depth: np.ndarray  # float32 metres, NaN = none
    offset: tuple[float, float]  # (x, y) of the window's top-left pixel in the image
    shape: tuple[int, int]  # the whole image's (rows, columns)
    positives: tuple[GraspRectangle, ...]
    negatives: tuple[GraspRectangle, ...]


MAX_TURN_SCALE = 0.05  # augmentation: scale by up to this fraction either way


def _window(image: CornellImage, geometry: InputGeometry, max_shift_px: float) -> _Window:
    rgb, depth = read_rgb(image.rgb_path), read_depth(image)
    if depth.shape != rgb.shape[:2]:
        raise UserError(f"{image.rgb_path}: the colour image is {rgb.shape[1]}x{rgb.shape[0]}, its depth "
                        f"{depth.shape[1]}x{depth.shape[0]}")
    rows, cols = rgb.shape[:2]
    side = int(np.ceil(geometry.crop_px * np.sqrt(2) * (1 + MAX_TURN_SCALE) + 2 * max_shift_px)) + 2
    x0, y0 = (int(np.floor(v - (side - 1) / 2)) for v in geometry.centre_of((rows, cols)))
    move = np.array([[1.0, 0.0, -x0], [0.0, 1.0, -y0]])
    rgb = cv2.warpAffine(rgb, move, (side, side), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
    depth = cv2.warpAffine(depth, move, (side, side), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
    return _Window(rgb, depth, (float(x0), float(y0)), (rows, cols), image.positives, image.negatives)


def _augmented(window: _Window, geometry: InputGeometry, recipe: Recipe,
               rng: np.random.Generator) -> tuple[np.ndarray, list[GraspRectangle], list[GraspRectangle]]:
    """One random training input of an image and its good and bad rectangles in the input's pixels: the whole
    input, or (``recipe.train_px`` smaller than it) a square of that side around one of the good ones, for speed."""
    shift = recipe.max_shift_px
    matrix = geometry.matrix(window.shape, shift=tuple(rng.uniform(-shift, shift, 2)),
                             angle=float(rng.uniform(0, 2 * np.pi)),
                             scale=float(np.exp(rng.uniform(-MAX_TURN_SCALE, MAX_TURN_SCALE))),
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


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """A checkpoint written by :func:`train` (``weights_only=True``: tensors and plain values only)."""
    return checkpoints.load_checkpoint(path, CHECKPOINT_FORMAT, "grasp-rectangle")


def _model(state: dict[str, Any]) -> nn.Module:
    net = build(state["arch"], state["config"])
    net.load_state_dict(state["model"])
    return net.eval()


@contextmanager
def _torch_threads(threads: int | None) -> Iterator[None]:
    """torch's intra-op threads set to ``threads`` for a while (None: left as they are)."""
    before = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)


class RectanglePredictor:
    """A trained model with its input geometry: camera images in, grasp rectangles in the image's pixels out.

    The forward pass runs on ``threads`` torch threads (one by default: on a busy machine two threads wait for
    each other, 13 ms a frame on one against 30 ms median, 180 ms p90, on two; 7 ms on two when idle)."""

    def __init__(self, net: nn.Module, geometry: InputGeometry, *, top_k: int = 5, min_score: float = 0.0,
                 threads: int | None = 1):
        self.net = net.eval()
        self.geometry = geometry
        self.top_k = top_k
        self.min_score = min_score
        self.threads = threads

    def prepare(self, rgb: np.ndarray, depth: np.ndarray) -> tuple[torch.Tensor, np.ndarray]:
        """The network's (1, C, S, S) input of an image and the image -> input pixel map."""
        rgb, depth = np.asarray(rgb), np.asarray(depth)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be HxWx3 uint8, got {rgb.shape} {rgb.dtype}")
        if depth.shape != rgb.shape[:2]:
            raise ValueError(f"depth {depth.shape} is not the size of rgb {rgb.shape[:2]}")
        matrix = self.geometry.matrix(rgb.shape[:2])
        x = self.geometry.normalise(*self.geometry.warp(rgb, depth, matrix))
        return torch.from_numpy(x)[None], matrix

    def infer(self, x: torch.Tensor, top_k: int | None = None) -> list[Prediction]:
        """Forward pass and decoding of one prepared input: rectangles in the input's pixels, best first."""
        with torch.inference_mode(), _torch_threads(self.threads):
            output = self.net(x)[0]
        return self.net.decode(output, top_k=top_k or self.top_k, min_score=self.min_score)

    def predict(self, rgb: np.ndarray, depth: np.ndarray, *, top_k: int | None = None) -> list[Prediction]:
        """Grasp rectangles of one camera image (``rgb`` HxWx3 uint8, ``depth`` HxW float32 metres, NaN = no
        return) in its pixels with their scores, best first (up to ``top_k``, the predictor's by default)."""
        x, matrix = self.prepare(rgb, depth)
        back = cv2.invertAffineTransform(matrix)
        return [(r.transformed(back), score) for r, score in self.infer(x, top_k)]

    def latency(self, rgb: np.ndarray, depth: np.ndarray, *, repeats: int = 20) -> dict[str, float]:
        """Median milliseconds of the input's preparation and of the forward pass plus decoding, on ``rgb``,
        ``depth`` (after one untimed run)."""
        x, _ = self.prepare(rgb, depth)
        self.infer(x)
        prepare, infer = [], []
        for _ in range(repeats):
            start = time.perf_counter()
            x, _ = self.prepare(rgb, depth)
            middle = time.perf_counter()
            self.infer(x)
            prepare.append(middle - start)
            infer.append(time.perf_counter() - middle)
        return {"prepare_ms_median": round(1000 * float(np.median(prepare)), 3),
                "forward_decode_ms_median": round(1000 * float(np.median(infer)), 3)}


def load_predictor(checkpoint: str | Path = SHIPPED, *, top_k: int = 5, min_score: float = 0.0) -> RectanglePredictor:
    """The predictor of a checkpoint written by :func:`train` (the shipped compact model by default)."""
    state = load_checkpoint(checkpoint)
    return RectanglePredictor(_model(state), InputGeometry.from_dict(state["geometry"]), top_k=top_k,
                              min_score=min_score)


def _collate(targets: list[dict[str, np.ndarray]]) -> dict[str, torch.Tensor]:
    return {k: torch.from_numpy(np.stack([t[k] for t in targets])) for k in targets[0]}


def train(data: Path | Sequence[Path], out: Path, *, arch: str = "compact", epochs: int | None = None,
          optimizer: str | None = None, lr: float | None = None, momentum: float = 0.9, batch: int | None = None,
          seed: int = 0, resume: bool = False, split: str = "object", backbone: Path | None = None,
          weight_decay: float = 1e-4, threads: int | None = None) -> dict[str, Any]:
    """Train ``arch`` (:data:`~drake_grasp.learning.rectangle_models.ARCHS`) on the train side of ``split`` of
    each folder of ``data`` (pooled); ``out`` is the checkpoint (its curves beside it). Options left None take
    the arch's :data:`RECIPES`. ``backbone``: a torchvision-style state_dict for a paper arch's backbone
    (:func:`~drake_grasp.learning.rectangle_models.load_backbone_state_dict`). ``threads``: torch's threads
    while training (None: torch's default; on a machine whose cores are busy with other work, 1 is several times
    faster than more)."""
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
    net = build(arch, {"in_channels": geometry.in_channels, **recipe.config})
    if backbone is not None:
        if net.kind != "two_head":
            raise UserError(f"--backbone loads a VGG-16 or ResNet-50 state_dict: not for --arch {arch}")
        load_backbone_state_dict(net, backbone)
    images = [im for folder in folders for im in split_images(folder, split)[0] if im.positives]
    if recipe.centre_on_labels and images:
        geometry = geometry.centred_on([r for im in images for r in im.positives])
    windows = [_window(im, geometry, recipe.max_shift_px)
               for im in progress(images, desc="loading", unit="image")]
    if len(windows) < batch:
        raise UserError(f"--data: {len(windows)} training images with a good rectangle, fewer than a batch of {batch}")
    step = (torch.optim.SGD(net.parameters(), lr=lr, momentum=momentum, weight_decay=weight_decay)
            if optimizer == "sgd" else torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay))
    total_steps = epochs * (len(windows) // batch)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        step, lambda i: float(0.5 * (1.0 + np.cos(np.pi * min(i, total_steps) / total_steps))))
    trained_on = [str(f.resolve()) for f in folders]
    history: dict[str, list[float]] = {}
    first = 0
    if resume and out.is_file():
        state = load_checkpoint(out)
        if "optimizer" not in state:
            raise UserError(f"{out}: a shipped model without its optimizer's state: train to another --out to resume")
        if (state["arch"], state["data"], state["split"]["kind"]) != (arch, trained_on, split):
            raise UserError(f"{out}: trained as --arch {state['arch']} --split {state['split']['kind']} on "
                            f"{' '.join(state['data'])}: resume with the same")
        net.load_state_dict(state["model"])
        step.load_state_dict(state["optimizer"])
        schedule.load_state_dict(state["schedule"])
        history, first = state["history"], int(state["epoch"])
    about = {"format": CHECKPOINT_FORMAT, "arch": arch,
             "config": {"in_channels": geometry.in_channels, **recipe.config}, "geometry": geometry.as_dict(), "epochs": epochs, "data": trained_on,
             "split": {"kind": split, "seed": SPLIT_SEED, "test_fraction": TEST_FRACTION},
             "train_images": len(windows), "seed": seed,
             "recipe": {"optimizer": optimizer, "lr": lr, "momentum": momentum, "batch": batch,
                        "weight_decay": weight_decay, "max_shift_px": recipe.max_shift_px, "train_px": recipe.train_px,
                        "backbone": None if backbone is None else str(backbone)}}

    def save(epoch: int) -> None:
        checkpoints.save_checkpoint(out, {**about, "model": net.state_dict(), "optimizer": step.state_dict(),
                    "schedule": schedule.state_dict(), "epoch": epoch + 1, "history": history})

    with _torch_threads(threads):
        _epochs(net, step, schedule, windows, geometry, recipe, history, first=first, epochs=epochs, batch=batch,
                seed=seed, save=save)
    _curves(out.with_suffix(".curves.png"), history)
    return {"checkpoint": str(out), "arch": arch, "parameters": parameter_count(net), "epochs": epochs,
            "split": split, "train_images": len(windows), "final_loss": round(history["loss"][-1], 5),
            "optimizer": optimizer, "lr": lr, "batch": batch, "geometry": geometry.as_dict()}


def _epochs(net: nn.Module, step: torch.optim.Optimizer, schedule: torch.optim.lr_scheduler.LRScheduler,
            windows: list[_Window], geometry: InputGeometry, recipe: Recipe, history: dict[str, list[float]], *,
            first: int, epochs: int, batch: int, seed: int, save: Callable[[int], None]) -> None:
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
            loss, parts = net.loss(net(torch.from_numpy(np.stack(inputs))), _collate(targets))
            step.zero_grad()
            loss.backward()
            step.step()
            schedule.step()
            for k, v in {"loss": loss.item(), **parts}.items():
                sums[k] = sums.get(k, 0.0) + v
        for k, v in sums.items():
            history.setdefault(k, []).append(v / batches)
        save(epoch)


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

    def record(self) -> dict[str, Any]:
        r = self.prediction[0] if self.prediction else None
        return {"image": self.folder_image[1], "object": self.object_id, "correct": self.correct,
                "iou": round(self.iou, 4), "score": round(self.prediction[1], 4) if self.prediction else None,
                "rectangle": None if r is None else _rectangle_json(r)}


def _rectangle_json(r: GraspRectangle) -> dict[str, float]:
    return {"x": round(r.x, 2), "y": round(r.y, 2), "theta": round(r.theta, 4), "w": round(r.opening, 2),
            "h": round(r.jaw, 2)}


def rectangle_json(prediction: Prediction) -> dict[str, float]:
    """``{"x", "y", "theta", "w", "h", "score"}`` of a prediction (pixels, theta in rad; w the opening, h the
    jaw, as Cornell's), as ``perceive`` prints it."""
    return {**_rectangle_json(prediction[0]), "score": round(prediction[1], 4)}


def _score(predictor: RectanglePredictor, image: CornellImage) -> tuple[_Scored, np.ndarray]:
    rgb, depth = read_rgb(image.rgb_path), read_depth(image)
    x, matrix = predictor.prepare(rgb, depth)
    start = time.perf_counter()
    found = predictor.infer(x, 1)
    latency = time.perf_counter() - start
    back = cv2.invertAffineTransform(matrix)
    top = (found[0][0].transformed(back), found[0][1]) if found else None
    ious = [iou(top[0], t) for t in image.positives] if top else [0.0]
    gated = [j for j, t in zip(ious, image.positives) if top and angle_difference(top[0].theta, t.theta)
             < MATCH_MAX_ANGLE]
    return (_Scored((str(image.rgb_path.parent), image.number), image.object_id, top,
                    bool(top) and matches_any(top[0], image.positives), max(ious), max(gated, default=0.0), latency),
            rgb)


def evaluate(data: Path, checkpoint: Path, *, plots: Path | None = None, split: str | None = None,
             samples: int = 8) -> dict[str, Any]:
    """The rectangle metric (top-1) and mean Jaccard index of ``checkpoint`` on the test side of ``data``'s
    image-wise and object-wise splits (``split``: only that one), with the forward pass plus decoding's latency
    per image. The top-level ``images``, ``accuracy``, ``mean_iou`` and ``latency_ms`` are the object-wise split's
    (the image-wise one's when the folder has no object ids, or ``split``'s). ``plots``: accuracy against the
    Jaccard threshold, and ``samples`` annotated test images of each split in ``predictions/`` beside it."""
    state = load_checkpoint(checkpoint)
    predictor = RectanglePredictor(_model(state), InputGeometry.from_dict(state["geometry"]), top_k=1)
    data = Path(data)
    wanted = [split] if split else list(EVALUATION_SPLITS)
    scored: dict[tuple[str, int], _Scored] = {}
    results: dict[str, Any] = {}
    trained_here = str(data.resolve()) in state["data"]
    trained = ({im.number for im in split_images(data, state["split"]["kind"], seed=state["split"]["seed"],
                                                 test_fraction=state["split"]["test_fraction"])[0]}
               if trained_here else set())
    for kind in wanted:
        try:
            train_side, test = split_images(data, kind)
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
    headline = split or ("object" if "images" in results.get("object", {}) else "image")
    if plots is not None:
        _accuracy_plot(plots, {k: v for k, v in results.items() if "images" in v})
    top = results[headline]
    return {"arch": state["arch"], "trained_split": state["split"]["kind"], "trained_on_this_folder": trained_here,
            "split": headline, "images": top["images"], "accuracy": top["accuracy"], "mean_iou": top["mean_iou"],
            "latency_ms": top["latency_ms"], **results}


def training_accuracy(checkpoint: Path, *, limit: int | None = 300) -> dict[str, float | int]:
    """The rectangle metric (top-1) and mean Jaccard index of ``checkpoint`` on the images it was trained on (the
    train sides of its folders' splits; at most ``limit``, spread over them): Table II's train columns."""
    state = load_checkpoint(checkpoint)
    predictor = RectanglePredictor(_model(state), InputGeometry.from_dict(state["geometry"]), top_k=1)
    images = [im for folder in state["data"] for im in split_images(
        Path(folder), state["split"]["kind"], seed=state["split"]["seed"],
        test_fraction=state["split"]["test_fraction"])[0] if im.positives]
    if limit is not None and len(images) > limit:
        images = images[::len(images) // limit][:limit]
    rows = [_score(predictor, im)[0] for im in progress(images, desc="training images", unit="image")]
    return {"images": len(rows), "accuracy": round(sum(r.correct for r in rows) / len(rows), 5),
            "mean_iou": round(float(np.mean([r.iou for r in rows])), 5)}


def summary(fields: dict[str, Any], checkpoint: Path, data: Path) -> str:
    """report.md's body of :func:`evaluate`'s fields."""
    from drake_grasp.experiments.report import markdown_table

    rows = [[k, v["images"], v["objects"], v["accuracy"], v["mean_iou"], v["latency_ms"]["median"],
             v["seen_in_training"]] for k, v in fields.items() if k in EVALUATION_SPLITS and "images" in v]
    skipped = "".join(f"\n{k}-wise split skipped: {v['skipped']}\n" for k, v in fields.items()
                      if k in EVALUATION_SPLITS and "skipped" in v)
    return (f"Checkpoint `{checkpoint}` ({fields['arch']}, trained on the {fields['trained_split']}-wise split) on "
            f"`{data}`: rectangle-metric accuracy (top-1) {fields['accuracy']:.1%} over {fields['images']} test "
            f"images of the {fields['split']}-wise split, mean Jaccard index {fields['mean_iou']:.3f}, forward pass "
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
    side = min(geometry.crop_px, rows, cols)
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


def _curves(path: Path, history: dict[str, list[float]]) -> None:
    fig = Figure(figsize=(6.4, 3.6), dpi=100)
    ax = fig.subplots()
    for k, values in history.items():
        ax.plot(range(1, len(values) + 1), values, label=k, linewidth=2 if k == "loss" else 1)
    ax.set(xlabel="epoch", ylabel="loss", title="training loss (the sum and its parts)", yscale="log")
    ax.legend(fontsize=8)
    save_figure(fig, path)

