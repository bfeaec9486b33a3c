"""Colour-dictionary segmentation, pose-class's Algorithm 1 (Yu et al., Sec. II).

**Fit, once** (:meth:`ColourDictionary.fit`): the pixels of object images and background images (each resized to
100x100, under the training illuminations) are clustered by K-means (``cv2.kmeans``, m = 30 centres, Euclidean
in RGB). For each centre k, o_k counts the object pixels within T (= 30) of it and b_k the background pixels;
a centre is a *key feature* of the foreground when b_k / o_k < epsilon (step 3 of Algorithm 1).

**Per frame** (:meth:`ColourDictionary.foreground`): a pixel is foreground when its nearest centre is a key
feature and lies within T of it. The nearest-centre assignment is a look-up table over RGB quantised to 64
levels a channel, built once, so a 640x480 frame costs a few milliseconds instead of K-means' hundreds.
:func:`segment` then gives one crop per object: connected components of the foreground, with their row and
column projection vectors (the mask summed along each axis, as the paper's Fig. 3 draws them).

Beyond the paper, a dictionary may work on white-balanced frames (``white_balance``): each frame's channels
scaled so that their means are mid-grey (the grey-world assumption), which takes out most of an illumination's
intensity and colour temperature before the colours are compared. Its training images must then be cut from
frames balanced the same way (:func:`grey_world`).

The dictionary is saved as ``.npz`` (arrays only, loaded with ``allow_pickle=False``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_bytes

IMAGE_SIZE = 100  # px: each training image is resized to this square (the paper's 100x100)
LEVELS = 64  # RGB quantisation of the look-up table, per channel
GREY = 110.0  # the mean each channel of a white-balanced frame is scaled to


def grey_world(rgb: np.ndarray) -> np.ndarray:
    """``rgb`` (HxWx3+ uint8) with each channel scaled so its mean over the frame is GREY (a black frame is
    left as it is)."""
    colour = rgb[:, :, :3].astype(np.float32)
    means = colour.reshape(-1, 3).mean(axis=0)
    gains = np.where(means > 1.0, GREY / np.maximum(means, 1.0), 1.0)
    return np.clip(colour * gains, 0, 255).astype(np.uint8)


@dataclass
class ColourDictionary:
    centres: np.ndarray  # (m, 3) float32 RGB
    key: np.ndarray  # (m,) bool: foreground key features
    threshold: float = 30.0  # T
    white_balance: bool = False  # frames balanced by grey_world before assignment (and the training images cut so)
    object_hits: np.ndarray | None = None  # (m,) o_k
    background_hits: np.ndarray | None = None  # (m,) b_k

    def __post_init__(self) -> None:
        self.centres = np.asarray(self.centres, np.float32).reshape(-1, 3)
        self.key = np.asarray(self.key, bool).reshape(-1)
        if len(self.key) != len(self.centres):
            raise ValueError(f"{len(self.centres)} centres but {len(self.key)} key flags")
        self._table = self._lookup_table()

    @classmethod
    def fit(cls, object_images: list[np.ndarray], background_images: list[np.ndarray], *, m: int = 30,
            threshold: float = 30.0, epsilon: float = 0.01, seed: int = 0, attempts: int = 3,
            white_balance: bool = False) -> ColourDictionary:
        """Algorithm 1 on RGB images (HxWx3 uint8, any size: resized to 100x100); with ``white_balance`` they
        must come from frames balanced by :func:`grey_world`."""
        if not object_images or not background_images:
            raise ValueError("the colour dictionary needs object images and background images")
        objects, background = _pixels(object_images), _pixels(background_images)
        samples = np.concatenate([objects, background])
        if len(samples) < m:
            raise ValueError(f"{len(samples)} pixels cannot make {m} clusters")
        cv2.setRNGSeed(seed)
        criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 0.1)
        _, _, centres = cv2.kmeans(samples, m, None, criteria, attempts, cv2.KMEANS_PP_CENTERS)
        object_hits = (_distances(objects, centres) < threshold).sum(axis=0)
        background_hits = (_distances(background, centres) < threshold).sum(axis=0)
        key = (object_hits > 0) & (background_hits < epsilon * object_hits)
        return cls(centres, key, threshold, white_balance, object_hits, background_hits)

    def _lookup_table(self) -> np.ndarray:
        """(LEVELS, LEVELS, LEVELS) bool: whether a quantised colour is foreground."""
        step = 256 // LEVELS
        axis = (np.arange(LEVELS, dtype=np.float32) + 0.5) * step
        grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
        distances = _distances(grid, self.centres)
        nearest = np.argmin(distances, axis=1)
        within = distances[np.arange(len(grid)), nearest] < self.threshold
        return (self.key[nearest] & within).reshape(LEVELS, LEVELS, LEVELS)

    def foreground(self, rgb: np.ndarray) -> np.ndarray:
        """HxW bool foreground mask of an RGB frame (HxWx3 or HxWx4 uint8)."""
        if rgb.ndim != 3 or rgb.shape[2] < 3 or rgb.dtype != np.uint8:
            raise ValueError(f"foreground needs an HxWx3 uint8 image, got {rgb.shape} {rgb.dtype}")
        if self.white_balance:
            rgb = grey_world(rgb)
        q = rgb[:, :, :3] >> int(np.log2(256 // LEVELS))
        return self._table[q[:, :, 0], q[:, :, 1], q[:, :, 2]]

    def save(self, path: str | Path) -> Path:
        import io

        buffer = io.BytesIO()
        np.savez(buffer, centres=self.centres, key=self.key, threshold=np.float32(self.threshold),
                 white_balance=np.bool_(self.white_balance))
        return atomic_write_bytes(Path(path), buffer.getvalue())

    @classmethod
    def load(cls, path: str | Path) -> ColourDictionary:
        try:
            with np.load(path, allow_pickle=False) as data:
                return cls(data["centres"], data["key"], float(data["threshold"]),
                           bool(data["white_balance"]) if "white_balance" in data else False)
        except (OSError, KeyError, ValueError) as e:
            raise UserError(f"{path}: not a colour dictionary ({e})") from None


@dataclass
class Segment:
    """One object's crop: its bounding box (x, y, w, h), pixel count, centroid (u, v), its mask in the box and
    the box's projection vectors (foreground pixels per column and per row)."""

    box: tuple[int, int, int, int]
    pixels: int
    centroid_uv: tuple[float, float]
    mask: np.ndarray
    column_projection: np.ndarray
    row_projection: np.ndarray


def segment(rgb: np.ndarray, dictionary: ColourDictionary, min_pixels: int = 150, close_px: int = 3,
            roi: np.ndarray | None = None) -> list[Segment]:
    """The objects in a frame, largest first: connected components of the foreground (closed by ``close_px``
    to bridge an object's specular highlights and thin parts) of at least ``min_pixels``, within the ``roi``
    mask (HxW bool: e.g. the table's free area as the calibrated camera sees it) when one is given."""
    mask = dictionary.foreground(rgb).astype(np.uint8)
    if roi is not None:
        mask &= roi.astype(np.uint8)
    if close_px > 0:
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((close_px, close_px), np.uint8))
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    segments = []
    for i in 1 + np.argsort(-stats[1:, cv2.CC_STAT_AREA], kind="stable"):
        x, y, w, h, area = (int(v) for v in stats[i])
        if area < min_pixels:
            break
        own = labels[y:y + h, x:x + w] == i
        segments.append(Segment((x, y, w, h), area, (float(centroids[i][0]), float(centroids[i][1])), own,
                                own.sum(axis=0), own.sum(axis=1)))
    return segments


def _pixels(images: list[np.ndarray]) -> np.ndarray:
    return np.concatenate([cv2.resize(np.ascontiguousarray(image[:, :, :3]), (IMAGE_SIZE, IMAGE_SIZE),
                                      interpolation=cv2.INTER_AREA).reshape(-1, 3) for image in images]
                          ).astype(np.float32)


def _distances(pixels: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """(N, m) Euclidean distances in RGB (D(s, k) of Algorithm 1)."""
    squared = (np.sum(pixels ** 2, axis=1)[:, None] - 2.0 * pixels @ centres.T + np.sum(centres ** 2, axis=1)[None])
    return np.sqrt(np.maximum(squared, 0.0))
