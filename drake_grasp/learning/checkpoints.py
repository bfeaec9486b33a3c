"""Checkpoint files, for every model the project trains: written atomically, read with ``weights_only=True``
(tensors and plain values only: never a pickled object), their format string checked."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import torch

from drake_grasp.errors import UserError
from drake_grasp.io import atomic_write_bytes


def save_checkpoint(path: Path, state: dict[str, Any]) -> Path:
    """``state`` (tensors and plain values) to ``path``, atomically."""
    buffer = io.BytesIO()
    torch.save(state, buffer)
    return atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | Path, format: str, what: str) -> dict[str, Any]:
    """The checkpoint at ``path`` if its ``format`` field is ``format``; a UserError naming the file and ``what``
    it should have been (a model's name) for a missing, truncated, foreign or pickling file."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise UserError(f"{path}: no such checkpoint") from None
    except Exception as e:  # a truncated or foreign file, or one that needs pickled objects
        raise UserError(f"{path}: not a drake-grasp {what} checkpoint ({type(e).__name__})") from None
    if not isinstance(state, dict) or state.get("format") != format:
        found = state.get("format") if isinstance(state, dict) else type(state).__name__
        raise UserError(f"{path}: not a drake-grasp {what} checkpoint (format {found!r})")
    return state
