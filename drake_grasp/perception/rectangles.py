"""Grasp rectangles, the 5-D grasp representation of the grasp-rectangle pipeline (Cornell format).

A :class:`GraspRectangle` is (x, y, theta, opening, jaw) in image pixels: its centre (x a column, y a row, OpenCV's
convention), the angle theta of the *opening* direction (the way the fingers close) from the image's +x axis,
counter-clockwise as seen on the screen (towards -y) and folded into (-pi/2, pi/2] (a rectangle turned half
over is the same grasp), the opening ``opening`` (the distance between the jaws, along theta; Cornell's and the
papers' w) and ``jaw`` (the jaws' width, across theta; h). Corners come in Cornell's order: p0 -> p1 runs along
the opening (length ``opening``), p1 -> p2 along a jaw (length ``jaw``), as the ``pcdXXXXcpos.txt`` files list
them four lines a rectangle. This module is the one place rectangle maths lives: the 5-D <-> corners conversion,
the label transforms that follow an image warp, the rectangle metric (paper sec. VIII) and the 20 angle bins of the
classifier (paper sec. V-B); deprojection joins it with the grasp-rectangle pipeline.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

MATCH_MAX_ANGLE = np.radians(30.0)  # rad, a match turns less than this from the truth (paper sec. VIII, 1.)
MATCH_MIN_IOU = 0.25  # a match overlaps the truth by a Jaccard index above this (paper sec. VIII, 2.)
ANGLE_BINS = 20  # the classifier's angle classes over 180 deg, 9 deg each (paper sec. V-B)


MAX_PIXELS = 1e9  # px: a rectangle's centre or size beyond this is no image's (and its corners would overflow)


def fold_angle(theta: float) -> float:
    """``theta`` folded into (-pi/2, pi/2]: a grasp rectangle is the same turned by pi."""
    folded = (theta + np.pi / 2) % np.pi - np.pi / 2
    return float(np.pi / 2 if np.isclose(folded, -np.pi / 2) else folded)


@dataclass(frozen=True)
class GraspRectangle:
    x: float  # px, column of the centre
    y: float  # px, row of the centre
    theta: float  # rad, the opening direction from +x, counter-clockwise on screen, in (-pi/2, pi/2]
    opening: float  # px, between the jaws (along theta)
    jaw: float  # px, each jaw's width (across theta)

    def __post_init__(self) -> None:
        values = np.array([self.x, self.y, self.theta, self.opening, self.jaw], float)
        if not np.all(np.isfinite(values)):
            raise ValueError(f"grasp rectangle with a non-finite value: {values.tolist()}")
        if self.opening < 0 or self.jaw < 0:
            raise ValueError(f"grasp rectangle with a negative size: opening {self.opening}, jaw {self.jaw}")
        if np.max(np.abs(values)) > MAX_PIXELS:
            raise ValueError(f"grasp rectangle beyond any image (a value over {MAX_PIXELS:g} px): {values.tolist()}")
        object.__setattr__(self, "theta", fold_angle(self.theta))

    @property
    def opening_axis(self) -> np.ndarray:
        """Unit vector (dx, dy) in pixels along the opening (y down, so counter-clockwise is -dy)."""
        return np.array([np.cos(self.theta), -np.sin(self.theta)])

    def corners(self) -> np.ndarray:
        """4x2 (x, y) corners in Cornell's order: p0 -> p1 along the opening, p1 -> p2 along a jaw."""
        d = self.opening_axis
        n = np.array([-d[1], d[0]])  # across the opening
        c = np.array([self.x, self.y])
        half_w, half_h = self.opening / 2, self.jaw / 2
        return np.array([c - half_w * d - half_h * n, c + half_w * d - half_h * n,
                         c + half_w * d + half_h * n, c - half_w * d + half_h * n])

    @classmethod
    def from_corners(cls, corners: np.ndarray) -> GraspRectangle:
        """From 4x2 (x, y) corners in Cornell's order."""
        p = np.asarray(corners, float)
        if p.shape != (4, 2) or not np.all(np.isfinite(p)):
            raise ValueError(f"a grasp rectangle needs 4 finite (x, y) corners, got shape {p.shape}")
        along, across = p[1] - p[0], p[2] - p[1]
        centre = p.mean(axis=0)
        return cls(float(centre[0]), float(centre[1]), float(np.arctan2(-along[1], along[0])),
                   float(np.linalg.norm(along)), float(np.linalg.norm(across)))

    def transformed(self, matrix: np.ndarray) -> GraspRectangle:
        """The rectangle under a 2x3 pixel map ``[A | t]`` (as ``cv2.warpAffine`` takes it) that is a similarity:
        a turn, a uniform scale and a shift (a reflection allowed). The corners are mapped and the rectangle rebuilt,
        so the opening and the jaw scale with the image."""
        m = np.asarray(matrix, float)
        if m.shape != (2, 3):
            raise ValueError(f"a pixel map is 2x3, got shape {m.shape}")
        gram = m[:, :2].T @ m[:, :2]
        if not np.allclose(gram, gram[0, 0] * np.eye(2), atol=1e-9 * max(1.0, gram[0, 0])) or gram[0, 0] <= 0:
            raise ValueError(f"a rectangle stays a rectangle only under a similarity, not {m[:, :2].tolist()}")
        p = self.corners()
        return GraspRectangle.from_corners(p @ m[:, :2].T + m[:, 2])

    def translated(self, dx: float, dy: float) -> GraspRectangle:
        """Shifted by (dx, dy) px with its image; a crop whose top-left corner is (left, top) is
        ``translated(-left, -top)``."""
        return self.transformed(np.array([[1.0, 0.0, dx], [0.0, 1.0, dy]]))

    def rotated(self, angle: float, centre: tuple[float, float]) -> GraspRectangle:
        """Turned by ``angle`` rad about ``centre`` (x, y) px, counter-clockwise on screen, as
        ``cv2.getRotationMatrix2D(centre, degrees(angle), 1)`` turns the image: theta grows by ``angle``."""
        return self.transformed(rotation_matrix(angle, centre))

    def scaled(self, factor: float, centre: tuple[float, float] = (0.0, 0.0)) -> GraspRectangle:
        """Scaled by ``factor`` about ``centre`` (x, y) px with its image: the centre's offset, the opening and the jaw
        all scale (``cv2.resize`` by ``factor`` is ``centre=(-0.5, -0.5)``: it keeps pixel edges, not centres)."""
        if not factor > 0:
            raise ValueError(f"a scale factor is positive, got {factor}")
        cx, cy = centre
        return self.transformed(np.array([[factor, 0.0, (1 - factor) * cx], [0.0, factor, (1 - factor) * cy]]))


def rotation_matrix(angle: float, centre: tuple[float, float]) -> np.ndarray:
    """2x3 pixel map turning by ``angle`` rad about ``centre`` (x, y), counter-clockwise on screen (rows grow
    downwards); the same matrix as ``cv2.getRotationMatrix2D(centre, degrees(angle), 1)``."""
    c, s = np.cos(angle), np.sin(angle)
    cx, cy = centre
    return np.array([[c, s, (1 - c) * cx - s * cy], [-s, c, s * cx + (1 - c) * cy]])


def angle_difference(theta_a: float, theta_b: float) -> float:
    """Unsigned angle between two grasp axes in [0, pi/2] rad: a difference folded by pi, as the reference
    implementations compute it, ``abs((a - b + pi/2) % pi - pi/2)``."""
    return float(abs((theta_a - theta_b + np.pi / 2) % np.pi - np.pi / 2))


def iou(a: GraspRectangle, b: GraspRectangle) -> float:
    """Jaccard index |A n B| / |A u B| of two rotated rectangles, exact (polygon intersection); 0 when both are
    degenerate."""
    pa, pb = Polygon(a.corners()), Polygon(b.corners())
    union = pa.union(pb).area
    return float(pa.intersection(pb).area / union) if union > 0 else 0.0


def matches(predicted: GraspRectangle, truth: GraspRectangle) -> bool:
    """The rectangle metric for one pair (paper sec. VIII): the angle difference below 30 deg and the Jaccard index
    above 0.25, both strict."""
    return angle_difference(predicted.theta, truth.theta) < MATCH_MAX_ANGLE and iou(predicted, truth) > MATCH_MIN_IOU


def matches_any(predicted: GraspRectangle, truths: Sequence[GraspRectangle]) -> bool:
    """Whether ``predicted`` matches at least one of an image's ground-truth rectangles."""
    return any(matches(predicted, truth) for truth in truths)


def rectangle_metric(top_predictions: Sequence[GraspRectangle], truths: Sequence[Sequence[GraspRectangle]]) -> float:
    """Top-1 accuracy: the fraction of images whose best prediction matches any of that image's ground truths
    (``top_predictions[i]`` against ``truths[i]``). Every image needs at least one ground-truth rectangle."""
    if len(top_predictions) != len(truths):
        raise ValueError(f"{len(top_predictions)} predictions for {len(truths)} images")
    if not truths:
        raise ValueError("the rectangle metric of no images")
    for i, image_truths in enumerate(truths):
        if not image_truths:
            raise ValueError(f"image {i} has no ground-truth rectangle")
    return sum(matches_any(p, t) for p, t in zip(top_predictions, truths)) / len(truths)


def angle_to_bin(theta: float) -> int:
    """The angle class of ``theta``: bin k holds theta in [-90 + 9k, -81 + 9k) deg once folded into (-90, 90]
    (90 deg is -90 deg, so it is bin 0; 0 deg opens bin 10)."""
    step = np.pi / ANGLE_BINS
    return int(np.floor((fold_angle(theta) + np.pi / 2) / step + 1e-9)) % ANGLE_BINS


def bin_to_angle(k: int) -> float:
    """The centre of angle class ``k`` in rad: -85.5 + 9k deg."""
    if not 0 <= k < ANGLE_BINS:
        raise ValueError(f"an angle class is 0..{ANGLE_BINS - 1}, got {k}")
    return float(-np.pi / 2 + (k + 0.5) * np.pi / ANGLE_BINS)
