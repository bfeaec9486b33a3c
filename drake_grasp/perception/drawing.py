"""Annotations drawn on camera frames: object frames, detections, text."""

from __future__ import annotations

from typing import TYPE_CHECKING

import cv2
import numpy as np
from pydrake.math import RigidTransform

if TYPE_CHECKING:  # drawing needs only a camera's project(); perception imports this module
    from drake_grasp.perception.camera import CameraModel

AXIS_COLOURS = ((255, 40, 40), (40, 220, 40), (60, 120, 255))  # x red, y green, z blue (RGB)


def draw_frame(rgb: np.ndarray, camera: CameraModel, X_WF: RigidTransform, length: float = 0.05,
               thickness: int = 2) -> np.ndarray:
    """Draw frame F's axes into ``rgb`` (in place) and return it."""
    points = np.vstack([np.zeros(3), np.eye(3) * length])
    uv, z = camera.project((X_WF.multiply(points.T)).T)
    if np.any(z <= 0):
        return rgb
    origin = tuple(int(round(c)) for c in uv[0])
    for end, colour in zip(uv[1:], AXIS_COLOURS):
        cv2.line(rgb, origin, tuple(int(round(c)) for c in end), colour, thickness, cv2.LINE_AA)
    return rgb


def draw_polygon(rgb: np.ndarray, corners_uv: np.ndarray, colour=(255, 255, 0), thickness: int = 2) -> np.ndarray:
    cv2.polylines(rgb, [np.round(corners_uv).astype(np.int32).reshape(-1, 1, 2)], True, colour, thickness, cv2.LINE_AA)
    return rgb


CAPTION_SCALE, CAPTION_ROW_PX = 0.5, 20  # font scale and row pitch of the captions on a frame


def draw_label(rgb: np.ndarray, text: str, origin: tuple[int, int], colour=(255, 255, 255),
               scale: float = CAPTION_SCALE) -> np.ndarray:
    """``text`` with its baseline's left end at pixel ``origin``, over a dark band of its own (in place), so that
    it reads on any background and never smears into a neighbour's outline."""
    (width, height), baseline = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    x, y = origin
    top, bottom = max(0, y - height - 3), min(rgb.shape[0], y + baseline)
    left, right = max(0, x - 3), min(rgb.shape[1], x + width + 3)
    band = rgb[top:bottom, left:right]
    band[...] = (0.35 * band).astype(rgb.dtype)
    cv2.putText(rgb, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)
    return rgb


def draw_text(rgb: np.ndarray, text: str, row: int = 0, colour=(255, 255, 255)) -> np.ndarray:
    """A caption on row ``row`` of ``rgb`` (in place), at the top left: captions on different rows never
    overlap."""
    height = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, CAPTION_SCALE, 1)[0][1]
    return draw_label(rgb, text, (6, 5 + height + CAPTION_ROW_PX * row), colour)


JAW_COLOUR, OPENING_COLOUR = (255, 40, 40), (60, 120, 255)  # RGB: where the fingers go, the way they close


def draw_rectangle(rgb: np.ndarray, corners_uv: np.ndarray, thickness: int = 1) -> np.ndarray:
    """A grasp rectangle's corners (Cornell's order: p0 -> p1 along the opening) drawn into ``rgb`` (in place):
    the two jaws (p1 -> p2, p3 -> p0) red, the opening's sides blue."""
    p = np.round(corners_uv).astype(np.int32)
    for k, colour in enumerate((OPENING_COLOUR, JAW_COLOUR, OPENING_COLOUR, JAW_COLOUR)):
        cv2.line(rgb, tuple(p[k]), tuple(p[(k + 1) % 4]), colour, thickness, cv2.LINE_AA)
    return rgb
