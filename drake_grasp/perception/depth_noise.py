"""Kinect-like depth noise for rendered depth images (rendered depth is exact).

Axial noise grows with the square of range as measured for the Kinect v1 (Nguyen, Izadi and Lovell,
"Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012):
sigma_z = 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2. Pixels at depth discontinuities (where the structured
light is shadowed) return nothing half the time, and 1 % of all pixels return nothing.
"""

from __future__ import annotations

import cv2
import numpy as np


def kinect_noise(depth: np.ndarray, rng: np.random.Generator, edge_jump_m: float = 0.05,
                 dropout: float = 0.01) -> np.ndarray:
    """A noisy copy of ``depth`` (HxW float32 metres, NaN/0/inf = no return) with NaN for no return."""
    valid = np.isfinite(depth) & (depth > 0)
    filled = np.where(valid, depth, 0.0).astype(np.float32)
    sigma = 0.0012 + 0.0019 * (filled - 0.4) ** 2
    z = np.where(valid, filled + rng.normal(size=filled.shape).astype(np.float32) * sigma, np.nan).astype(np.float32)
    kernel = np.ones((3, 3), np.uint8)
    jump = cv2.dilate(filled, kernel) - cv2.erode(np.where(valid, filled, 1e3).astype(np.float32), kernel)
    lost = (jump > edge_jump_m) & (rng.random(z.shape) < 0.5) | (rng.random(z.shape) < dropout)
    z[lost] = np.nan
    return z
