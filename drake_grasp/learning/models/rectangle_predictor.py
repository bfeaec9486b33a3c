"""Running a trained grasp-rectangle model: its checkpoint, its input geometry and the predictor.

Input geometry (:class:`InputGeometry`, stored in every checkpoint so the predictor reproduces it): a square
window of the image, resized to the network's input. The paper's archs take its RG-D image of the centre 320x320
window resized to 224 (sec. V-A): a window in pixels, so a model knows the camera it was trained through. The
compact model's window is a size in millimetres instead (``pixel_mm``): the image resampled so that one input pixel
is 1.82 mm on the surface the camera looks at (its median depth over the focal length), which is what the bench's
camera, 105 cm up at 577 px, sees; so any camera's images, nearer or further, wider or narrower, reach it at one
scale. Its input is RGB plus the height above a surface fitted to the window's depth, 224 px (408 mm) about the
image's centre.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from torch import nn

from drake_grasp.learning import checkpoints
from drake_grasp.learning.data.cornell import (
    input_transform,
    rgd_image,
)
from drake_grasp.learning.models.rectangle_nets import (
    Prediction,
    build,
)
from drake_grasp.paths import models_root
from drake_grasp.perception.detections import RectangleDetection
from drake_grasp.perception.grasp_rectangles import RectangleGraspDetector
from drake_grasp.perception.rectangles import GraspRectangle

CHECKPOINT_FORMAT = "drake_grasp/grasp_rectangle/2"  # 2: provenance by content hash; a window in millimetres


SHIPPED = models_root() / "grasp_rectangle" / "compact.pt"  # trained by `drake-grasp train grasp-rectangle` (README)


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
    by the depth, 0.5-2.5 m over 0-255); then each channel less ``mean`` over ``std`` (colours in 0-1). With
    ``pixel_mm`` the window is ``input_px`` times that many millimetres on the surface the camera sees, whatever
    the camera (``crop_px`` is then unused): the image's own millimetres a pixel come from its depth and focal
    length (:meth:`image_pixel_mm`)."""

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
    pixel_mm: float | None = None

    def image_pixel_mm(self, depth: np.ndarray, focal_px: float | None) -> float | None:
        """Millimetres a pixel of an image on the surface about its window's centre: the median depth of the
        square of half the image's shorter side there, over ``focal_px``; None for a window in pixels."""
        if self.pixel_mm is None:
            return None
        if focal_px is None or not focal_px > 0:
            raise ValueError(f"a window in millimetres needs the camera's focal length (got {focal_px})")
        rows, cols = depth.shape
        x, y = self.centre_of((rows, cols))
        half = min(rows, cols) // 4
        patch = np.asarray(depth)[max(0, int(y) - half):int(y) + half, max(0, int(x) - half):int(x) + half]
        valid = patch[np.isfinite(patch) & (patch > 0)]
        if valid.size == 0:
            raise ValueError("no depth about the image's centre to scale its window by")
        return 1000.0 * float(np.median(valid)) / focal_px

    def crop_of(self, image_pixel_mm: float | None) -> float:
        """The window's side in the image's pixels."""
        if self.pixel_mm is None:
            return float(self.crop_px)
        if image_pixel_mm is None:
            raise ValueError("a window in millimetres needs the image's millimetres a pixel")
        return self.input_px * self.pixel_mm / image_pixel_mm

    def centre_of(self, image_shape: tuple[int, int]) -> tuple[float, float]:
        """The window's centre (x, y) in an image of ``image_shape`` (rows, columns)."""
        rows, cols = image_shape
        return self.centre if self.centre is not None else ((cols - 1) / 2, (rows - 1) / 2)

    def matrix(self, image_shape: tuple[int, int], *, image_pixel_mm: float | None = None,
               shift: tuple[float, float] = (0.0, 0.0), angle: float = 0.0, scale: float = 1.0,
               mirror: bool = False) -> np.ndarray:
        """2x3 pixel map from a full image (rows, columns) to the input: the window (for a window in millimetres,
        of an image of ``image_pixel_mm``) shifted by ``shift`` (dx, dy, image pixels), turned by ``angle`` rad
        counter-clockwise on screen and scaled by ``scale`` about its centre, mirrored left-right with ``mirror``,
        resized (pixel edges kept, as ``cv2.resize`` does)."""
        return input_transform(image_shape, shift, angle, crop_px=self.crop_of(image_pixel_mm),
                               input_px=self.input_px, centre=self.centre_of(image_shape), scale=scale, mirror=mirror)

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


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """A checkpoint written by :func:`train` (``weights_only=True``: tensors and plain values only)."""
    return checkpoints.load_checkpoint(path, CHECKPOINT_FORMAT, "grasp-rectangle")


def model_from_state(state: dict[str, Any]) -> nn.Module:
    net = build(state["arch"], state["config"])
    net.load_state_dict(state["model"])
    return net.eval()


@contextmanager
def torch_threads(threads: int | None) -> Iterator[None]:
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
                 threads: int | None = 1, device: torch.device = torch.device("cpu")):
        self.device = device
        self.net = net.eval().to(device)
        self.geometry = geometry
        self.top_k = top_k
        self.min_score = min_score
        self.threads = threads

    def prepare(self, rgb: np.ndarray, depth: np.ndarray,
                focal_px: float | None = None) -> tuple[torch.Tensor, np.ndarray]:
        """The network's (1, C, S, S) input of an image and the image -> input pixel map (``focal_px``: the
        camera's, for a window in millimetres)."""
        rgb, depth = np.asarray(rgb), np.asarray(depth)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be HxWx3 uint8, got {rgb.shape} {rgb.dtype}")
        if depth.shape != rgb.shape[:2]:
            raise ValueError(f"depth {depth.shape} is not the size of rgb {rgb.shape[:2]}")
        matrix = self.geometry.matrix(rgb.shape[:2], image_pixel_mm=self.geometry.image_pixel_mm(depth, focal_px))
        x = self.geometry.normalise(*self.geometry.warp(rgb, depth, matrix))
        return torch.from_numpy(x)[None], matrix

    def infer(self, x: torch.Tensor, top_k: int | None = None) -> list[Prediction]:
        """Forward pass and decoding of one prepared input: rectangles in the input's pixels, best first."""
        with torch.inference_mode(), torch_threads(self.threads):
            output = self.net(x.to(self.device))[0].float().cpu()
        return self.net.decode(output, top_k=top_k or self.top_k, min_score=self.min_score)

    def predict(self, rgb: np.ndarray, depth: np.ndarray, *, focal_px: float | None = None,
                top_k: int | None = None) -> list[Prediction]:
        """Grasp rectangles of one camera image (``rgb`` HxWx3 uint8, ``depth`` HxW float32 metres, NaN = no
        return; ``focal_px`` its camera's) in its pixels with their scores, best first (up to ``top_k``, the
        predictor's by default)."""
        x, matrix = self.prepare(rgb, depth, focal_px)
        back = cv2.invertAffineTransform(matrix)
        return [(r.transformed(back), score) for r, score in self.infer(x, top_k)]

    def latency(self, rgb: np.ndarray, depth: np.ndarray, *, focal_px: float | None = None,
                repeats: int = 20) -> dict[str, float]:
        """Median milliseconds of the input's preparation and of the forward pass plus decoding, on ``rgb``,
        ``depth`` (after one untimed run)."""
        x, _ = self.prepare(rgb, depth, focal_px)
        self.infer(x)
        prepare, infer = [], []
        for _ in range(repeats):
            start = time.perf_counter()
            x, _ = self.prepare(rgb, depth, focal_px)
            middle = time.perf_counter()
            self.infer(x)
            prepare.append(middle - start)
            infer.append(time.perf_counter() - middle)
        return {"prepare_ms_median": round(1000 * float(np.median(prepare)), 3),
                "forward_decode_ms_median": round(1000 * float(np.median(infer)), 3)}


def load_predictor(checkpoint: str | Path = SHIPPED, *, top_k: int = 5, min_score: float = 0.0) -> RectanglePredictor:
    """The predictor of a checkpoint written by :func:`train` (the shipped compact model by default)."""
    state = load_checkpoint(checkpoint)
    return RectanglePredictor(model_from_state(state), InputGeometry.from_dict(state["geometry"]), top_k=top_k,
                              min_score=min_score)


def rectangle_fields(r: GraspRectangle) -> dict[str, float]:
    return {"x": round(r.x, 2), "y": round(r.y, 2), "theta": round(r.theta, 4), "w": round(r.opening, 2),
            "h": round(r.jaw, 2)}


def rectangle_json(prediction: Prediction) -> dict[str, float]:
    """``{"x", "y", "theta", "w", "h", "score"}`` of a prediction (pixels, theta in rad; w the opening, h the
    jaw, as Cornell's), as ``perceive`` prints it."""
    return {**rectangle_fields(prediction[0]), "score": round(prediction[1], 4)}


def rectangle_detector(checkpoint: Path | None = None, *, top_k: int = 5,
                       min_score: float = 0.1) -> RectangleGraspDetector:
    """The grasp-rectangle method: grasp-rectangle's perception block's detector with ``checkpoint``'s model (the
    shipped compact one by default), looking anywhere in the frame: up to ``top_k`` rectangles scoring at least
    ``min_score``."""
    return RectangleGraspDetector(load_predictor(checkpoint or SHIPPED), top_k=top_k, min_score=min_score)


def rectangles_json(detection: RectangleDetection) -> dict[str, Any]:
    """``{"valid", "rectangles": [{"x", "y", "theta", "w", "h", "score"}]}`` (pixels, theta in rad, w the opening
    and h the jaw as Cornell's), as ``perceive`` prints a grasp-rectangle detection."""
    out: dict[str, Any] = {"valid": detection.valid, "rectangles": [
        rectangle_json((r, s)) for r, s in zip(detection.rectangles, detection.details.get("scores", []))]}
    if not detection.valid:
        out["reason"] = detection.reason
    return out
