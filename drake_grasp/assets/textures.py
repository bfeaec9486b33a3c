"""Deterministic texture PNGs for the object models, written to ``<sdf_root>/textures/``.

The two book covers are matched by feature-based pose estimation (SIFT/ORB, FLANN, RANSAC homography), so
they are drawn busy: many non-repeating, high-contrast shapes at several scales, no large uniform areas, and a
title near the top so neither cover looks the same rotated. Random colours avoid the yellow and green hues of
the tool marker spheres, so colour segmentation of those markers is not confused by a book in view.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from drake_grasp.catalogue import COVER_SIZES, cover_texture

Bgr = tuple[int, int, int]
Range = tuple[float, float]

COVER_LONG_SIDE_PX = 1024
BLACK: Bgr = (0, 0, 0)
WHITE: Bgr = (255, 255, 255)
_MARKER_HUES = (15.0, 85.0)  # OpenCV hue range (0..180) of yellow through green, reserved for the markers
_PNG_PARAMS = [cv2.IMWRITE_PNG_COMPRESSION, 9]
_AA = cv2.LINE_AA


def cover_pixels(book: str) -> tuple[int, int]:
    """(width, height) in pixels of a cover image, with the aspect ratio of the cover."""
    width, height = COVER_SIZES[book]
    scale = COVER_LONG_SIDE_PX / max(width, height)
    return round(width * scale), round(height * scale)


def _colour(rng: np.random.Generator, sat: Range = (0.55, 1.0), val: Range = (0.35, 1.0)) -> Bgr:
    """A random colour whose hue is outside the marker hues."""
    low, high = _MARKER_HUES
    hue = (high + rng.uniform(0, 180 - (high - low))) % 180
    hsv = np.array([[[hue, rng.uniform(*sat) * 255, rng.uniform(*val) * 255]]], dtype=np.uint8)
    b, g, r = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0]
    return int(b), int(g), int(r)


def _smooth_noise(rng: np.random.Generator, size: tuple[int, int], cells: int, sat: Range, val: Range) -> np.ndarray:
    """A low-frequency colour field: random colours on a coarse grid, bicubically upsampled."""
    w, h = size
    gw, gh = cells, max(2, round(cells * h / w))
    grid = np.array([[_colour(rng, sat, val) for _ in range(gw)] for _ in range(gh)], dtype=np.uint8)
    return cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)


def _polygon(center: tuple[float, float], radii: np.ndarray, phase: float) -> np.ndarray:
    """Closed polygon with vertices at ``radii`` around ``center``, evenly spaced in angle from ``phase``."""
    angles = phase + np.arange(len(radii)) * 2 * math.pi / len(radii)
    points = np.stack([center[0] + radii * np.cos(angles), center[1] + radii * np.sin(angles)], axis=1)
    return np.round(points).astype(np.int32)


def _outlined_poly(img: np.ndarray, points: np.ndarray, colour: Bgr, thickness: int) -> None:
    cv2.fillPoly(img, [points], colour, _AA)
    cv2.polylines(img, [points], True, BLACK, thickness, _AA)


def _sticker(img: np.ndarray, rng: np.random.Generator, center: tuple[float, float], size: float) -> None:
    """One random sticker: a star, disc, ring, irregular polygon or triangle, outlined in black."""
    kind = rng.integers(5)
    colour, outline = _colour(rng), max(1, round(size / 18))
    phase = rng.uniform(0, 2 * math.pi)
    if kind == 0:
        points = int(rng.integers(5, 9))
        radii = np.tile([size, size * rng.uniform(0.35, 0.55)], points)
        _outlined_poly(img, _polygon(center, radii, phase), colour, outline)
    elif kind in (1, 2):
        c, r = tuple(int(v) for v in np.round(center)), int(size)
        cv2.circle(img, c, r, colour, -1, _AA)
        cv2.circle(img, c, r, BLACK, outline, _AA)
        inner = round(size * rng.uniform(0.25, 0.6))
        cv2.circle(img, c, inner, _colour(rng) if kind == 1 else WHITE, -1, _AA)
        cv2.circle(img, c, inner, BLACK, outline, _AA)
    else:
        corners, low = (int(rng.integers(5, 9)), 0.55) if kind == 3 else (3, 0.7)
        _outlined_poly(img, _polygon(center, size * rng.uniform(low, 1.0, corners), phase), colour, outline)


def _text(
    img: np.ndarray,
    text: str,
    origin: tuple[int, int],
    scale: float,
    colour: Bgr,
    thickness: int,
    outline: Bgr | None = BLACK,
) -> None:
    """Text in OpenCV's built-in font, with an optional outline."""
    font = cv2.FONT_HERSHEY_TRIPLEX
    if outline is not None:
        cv2.putText(img, text, origin, font, scale, outline, thickness + max(2, thickness), _AA)
    cv2.putText(img, text, origin, font, scale, colour, thickness, _AA)


def _fit_text_scale(text: str, width: int, thickness: int) -> float:
    (w, _), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_TRIPLEX, 1.0, thickness)
    return width / w


def _sticker_book(size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Hundreds of overlapping stickers over a mottled background, a title band and a corner badge."""
    w, h = size
    img = _smooth_noise(rng, size, 9, sat=(0.3, 0.8), val=(0.6, 1.0))
    sizes = np.sort(np.exp(rng.uniform(math.log(7), math.log(80), 650)))[::-1]
    for s in sizes:
        _sticker(img, rng, (rng.uniform(-20, w + 20), rng.uniform(-20, h + 20)), float(s))
    band_top, band_bottom = round(0.04 * h), round(0.2 * h)
    cv2.rectangle(img, (round(0.05 * w), band_top), (round(0.95 * w), band_bottom), (40, 20, 120), -1, _AA)
    cv2.rectangle(img, (round(0.05 * w), band_top), (round(0.95 * w), band_bottom), BLACK, 5, _AA)
    title_scale = _fit_text_scale("STICKER", round(0.8 * w), 6)
    _text(img, "STICKER", (round(0.1 * w), round(0.13 * h)), title_scale, (200, 120, 255), 6)
    subtitle = "BOOK of Stars & Shapes"
    _text(img, subtitle, (round(0.1 * w), round(0.185 * h)), _fit_text_scale(subtitle, round(0.8 * w), 2), WHITE, 2)
    badge = (round(0.8 * w), round(0.86 * h))
    radii = np.tile([0.12 * w, 0.09 * w], 14)
    _outlined_poly(img, _polygon(badge, radii, 0.1), (30, 30, 220), 4)
    _text(img, "500+", (badge[0] - round(0.075 * w), badge[1] + round(0.02 * w)), 0.0022 * w, WHITE, 3)
    return img


def _character(img: np.ndarray, rng: np.random.Generator, center: tuple[int, int], size: int) -> None:
    """A blobby cartoon creature: an outlined body, feet, one to three eyes with pupils and a mouth."""
    cx, cy = center
    colour, outline = _colour(rng), max(2, size // 20)
    ax = (size, round(size * rng.uniform(0.8, 1.3)))
    tilt = float(rng.uniform(-25, 25))
    for side in (-1, 1):
        foot = (cx + side * size // 2, cy + ax[1] - size // 8)
        cv2.ellipse(img, foot, (size // 3, size // 6), 0, 0, 360, _colour(rng), -1, _AA)
        cv2.ellipse(img, foot, (size // 3, size // 6), 0, 0, 360, BLACK, outline, _AA)
    cv2.ellipse(img, center, ax, tilt, 0, 360, colour, -1, _AA)
    cv2.ellipse(img, center, ax, tilt, 0, 360, BLACK, outline, _AA)
    eyes = int(rng.integers(1, 4))
    gaze = rng.uniform(-1, 1, 2)
    for i in range(eyes):
        ex = cx + round((i - (eyes - 1) / 2) * size * 0.55)
        ey = cy - round(size * rng.uniform(0.25, 0.45))
        r = round(size * rng.uniform(0.16, 0.26))
        cv2.circle(img, (ex, ey), r, WHITE, -1, _AA)
        cv2.circle(img, (ex, ey), r, BLACK, outline, _AA)
        pupil = (ex + round(gaze[0] * r * 0.45), ey + round(gaze[1] * r * 0.45))
        cv2.circle(img, pupil, max(2, r // 2), BLACK, -1, _AA)
    mouth = (round(size * rng.uniform(0.25, 0.5)), round(size * 0.18))
    cv2.ellipse(img, (cx, cy + round(size * 0.3)), mouth, 0, 0, 180, BLACK, outline + 1, _AA)


def _speech_bubble(img: np.ndarray, rng: np.random.Generator, center: tuple[int, int], word: str) -> None:
    scale = float(rng.uniform(0.9, 1.5))
    (tw, th), _ = cv2.getTextSize(word, cv2.FONT_HERSHEY_TRIPLEX, scale, 2)
    ax = (round(tw * 0.7) + 10, round(th * 1.3) + 10)
    cx, cy = center
    side = 1 if rng.uniform() < 0.5 else -1
    reach, base_y = side * ax[0], cy + ax[1] // 2
    tail = np.array([[cx + reach // 3, base_y], [cx + reach // 6, base_y], [cx + reach, cy + 2 * ax[1]]], np.int32)
    cv2.fillPoly(img, [tail], WHITE, _AA)
    cv2.polylines(img, [tail], True, BLACK, 3, _AA)
    cv2.ellipse(img, center, ax, 0, 0, 360, WHITE, -1, _AA)
    cv2.ellipse(img, center, ax, 0, 0, 360, BLACK, 3, _AA)
    _text(img, word, (cx - tw // 2, cy + th // 2), scale, _colour(rng, val=(0.3, 0.7)), 2, outline=None)


def _border(img: np.ndarray, rng: np.random.Generator, width: int) -> None:
    """A frame of randomly sized coloured tiles with dots, so it never repeats."""
    h, w = img.shape[:2]
    for horizontal, length in ((True, w), (False, h)):
        for offset in (0, (h if horizontal else w) - width):
            pos = 0
            while pos < length:
                step = int(rng.integers(width // 2, 3 * width))
                a, b = (pos, offset), (pos + step, offset + width)
                p0, p1 = (a, b) if horizontal else (a[::-1], b[::-1])
                cv2.rectangle(img, p0, p1, _colour(rng), -1)
                cv2.rectangle(img, p0, p1, BLACK, 2)
                dot = ((p0[0] + p1[0]) // 2, (p0[1] + p1[1]) // 2)
                cv2.circle(img, dot, int(rng.integers(3, width // 3)), _colour(rng, val=(0.8, 1.0)), -1, _AA)
                pos += step


def _cloud(img: np.ndarray, rng: np.random.Generator, center: tuple[int, int], size: int) -> None:
    """An outlined cloud of overlapping puffs."""
    puffs = [
        (
            center[0] + int(rng.integers(-size, size + 1)),
            center[1] + int(rng.integers(-size // 3, size // 3 + 1)),
            int(rng.integers(size // 3, size // 2 + 2)),
        )
        for _ in range(5)
    ]
    for x, y, r in puffs:
        cv2.circle(img, (x, y), r + 3, BLACK, -1, _AA)
    for x, y, r in puffs:
        cv2.circle(img, (x, y), r, _colour(rng, sat=(0.0, 0.15), val=(0.92, 1.0)), -1, _AA)


def _sky_doodle(img: np.ndarray, rng: np.random.Generator, center: tuple[int, int], size: int) -> None:
    """A sparkle, a bird or a ringed planet."""
    kind = rng.integers(3)
    if kind == 0:
        sparkle = _polygon(center, np.tile([size, size * 0.3], 4), rng.uniform(0, 1))
        _outlined_poly(img, sparkle, _colour(rng, val=(0.8, 1.0)), 2)
    elif kind == 1:
        x, y = center
        dx, dy = (size, size // 3, 0, -(size // 3), -size), (size // 2, size // 4, -(size // 4), size // 4, size // 2)
        wing = np.array([[x - a, y - b] for a, b in zip(dx, dy)], np.int32)
        cv2.polylines(img, [wing], False, BLACK, max(2, size // 6), _AA)
    else:
        cv2.circle(img, center, size, _colour(rng), -1, _AA)
        cv2.circle(img, center, size, BLACK, 2, _AA)
        cv2.ellipse(img, center, (round(size * 1.8), size // 3), float(rng.uniform(-30, 30)), 0, 360, BLACK, 3, _AA)


def _hills(img: np.ndarray, rng: np.random.Generator) -> None:
    """Three jagged, outlined hill bands scattered with flowers and pebbles."""
    h, w = img.shape[:2]
    for level, shade in ((0.55, (0.6, 0.8)), (0.7, (0.45, 0.65)), (0.85, (0.3, 0.5))):
        xs = np.linspace(-10, w + 10, 14)
        ys = level * h + rng.uniform(-0.06, 0.06, len(xs)) * h
        hill = np.concatenate([np.stack([xs, ys], 1), [[w + 10, h + 10], [-10, h + 10]]]).astype(np.int32)
        _outlined_poly(img, hill, _colour(rng, sat=(0.4, 0.8), val=shade), 4)
        for _ in range(45):
            c = (int(rng.integers(0, w)), int(rng.uniform(level + 0.04, 1.0) * h))
            size = int(rng.integers(5, 16))
            if rng.uniform() < 0.5:
                _outlined_poly(img, _polygon(c, rng.uniform(0.5, 1.0, 6) * size, rng.uniform(0, 6)), _colour(rng), 2)
            else:
                petals = _polygon(c, np.full(int(rng.integers(4, 8)), size * 0.8), rng.uniform(0, 6))
                for px, py in petals:
                    cv2.circle(img, (int(px), int(py)), size // 2 + 1, _colour(rng, val=(0.8, 1.0)), -1, _AA)
                cv2.circle(img, c, size // 2, BLACK, -1, _AA)


def _cartoon_book(size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Cartoon creatures on hills under a doodled sky, speech bubbles, a jagged title and a tiled border."""
    w, h = size
    img = _smooth_noise(rng, size, 6, sat=(0.2, 0.5), val=(0.85, 1.0))
    for _ in range(7):
        _cloud(img, rng, (int(rng.integers(0, w)), int(rng.uniform(0.05, 0.5) * h)), int(rng.integers(30, 70)))
    for _ in range(45):
        _sky_doodle(img, rng, (int(rng.integers(0, w)), int(rng.uniform(0.02, 0.55) * h)), int(rng.integers(8, 28)))
    _hills(img, rng)
    spots = [(int(rng.uniform(0.08, 0.92) * w), int(rng.uniform(0.3, 0.97) * h)) for _ in range(24)]
    for c in sorted(spots, key=lambda p: p[1]):
        _character(img, rng, c, int(rng.integers(25, 85)))
    words = ["WOW!", "HI!", "ZAP!", "HA HA", "OOPS", "YAY!", "BOING", "EEK!"]
    for _ in range(6):
        c = (int(rng.uniform(0.2, 0.8) * w), int(rng.uniform(0.3, 0.9) * h))
        _speech_bubble(img, rng, c, words[int(rng.integers(len(words)))])
    burst_c = (w // 2, round(0.15 * h))
    burst = _polygon(burst_c, np.tile([0.47 * w, 0.36 * w], 18) * rng.uniform(0.85, 1.05, 36), 0.0)
    burst[:, 1] = burst_c[1] + (burst[:, 1] - burst_c[1]) * 0.32
    _outlined_poly(img, burst, (40, 40, 230), 5)
    scale = _fit_text_scale("CARTOON", round(0.62 * w), 5)
    _text(img, "CARTOON", (round(0.19 * w), round(0.15 * h)), scale, WHITE, 5)
    _text(img, "TALES", (round(0.34 * w), round(0.21 * h)), 0.6 * scale, (255, 200, 60), 4)
    _border(img, rng, round(0.035 * w))
    return img


_COVER_ART: dict[str, tuple[Callable[[tuple[int, int], np.random.Generator], np.ndarray], int]] = {
    "sticker_book": (_sticker_book, 1701),
    "cartoon_book": (_cartoon_book, 2402),
}


def write_textures(sdf_root: Path) -> list[Path]:
    """Draw every texture into ``sdf_root/textures`` and return the paths (byte-identical on reruns)."""
    folder = Path(sdf_root) / "textures"
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for book, (draw, seed) in _COVER_ART.items():
        path = folder / cover_texture(book)
        if not cv2.imwrite(str(path), draw(cover_pixels(book), np.random.default_rng(seed)), _PNG_PARAMS):
            raise OSError(f"could not write {path}")
        written.append(path)
    return written
