"""Grasp rectangles, the 5-D grasp representation of the grasp-rectangle pipeline (Cornell format).

A :class:`GraspRectangle` is (x, y, theta, opening, jaw) in image pixels: its centre (x a column, y a row, OpenCV's
convention), the angle theta of the *opening* direction (the way the fingers close) from the image's +x axis,
counter-clockwise as seen on the screen (towards -y) and folded into (-pi/2, pi/2] (a rectangle turned half
over is the same grasp), the opening ``opening`` (the distance between the jaws, along theta; Cornell's and the
papers' w) and ``jaw`` (the jaws' width, across theta; h). Corners come in Cornell's order: p0 -> p1 runs along
the opening (length ``opening``), p1 -> p2 along a jaw (length ``jaw``), as the ``pcdXXXXcpos.txt`` files list
them four lines a rectangle. This module is the one place rectangle maths lives; the metric, label transforms
and deprojection join it with the grasp-rectangle pipeline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
