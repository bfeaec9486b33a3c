"""The MPCNN's checkpoints: the shipped one, and loading one (plain tensors and numbers only, ``weights_only=True``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from drake_grasp.learning import checkpoints
from drake_grasp.learning.models.mpcnn import MPCNN
from drake_grasp.paths import models_root

CHECKPOINT_FORMAT = "drake_grasp/mpcnn/1"


SHIPPED = models_root() / "pose_class" / "mpcnn.pt"  # trained by `drake-grasp train pose-class` (README)


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """A checkpoint written by :func:`train` (``weights_only=True``: tensors and plain values only)."""
    return checkpoints.load_checkpoint(path, CHECKPOINT_FORMAT, "MPCNN")


def load_model(path: str | Path) -> MPCNN:
    net = MPCNN()
    net.load_state_dict(load_checkpoint(path)["model"])
    return net.eval()
