"""Splits of a Cornell-format folder: image-wise or object-wise (:func:`split_images`) with a fixed seed, so
training (its train side, object-wise by default) and evaluation (the test side) agree.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_grasp.errors import UserError
from drake_grasp.learning.data.cornell import (
    CornellImage,
    find_cornell,
    image_wise_split,
    object_wise_split,
)

SPLITS = ("image", "object")


EVALUATION_SPLITS = (*SPLITS, "all")  # "all": every image, the test of a folder no training came from


SPLIT_SEED = 0  # the splits' shuffle, the same for training and evaluation


TEST_FRACTION = 0.2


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
