"""Where the learned models run: ``--device auto|cpu|cuda`` (CPU by default; a CUDA GPU where the user has one).
Light to import (the command line reads :data:`DEVICES` before anything runs): torch is imported when a device is
resolved."""

from __future__ import annotations

from contextlib import nullcontext
from typing import TYPE_CHECKING, ContextManager

from drake_grasp.errors import UserError

if TYPE_CHECKING:
    import torch

DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str = "cpu") -> torch.device:
    """``name`` as a torch device: ``auto`` a CUDA GPU when torch sees one, else the CPU; ``cuda`` without one is a
    user error."""
    import torch

    if name not in DEVICES:
        raise UserError(f"--device must be one of {', '.join(DEVICES)} (got '{name}')")
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise UserError("--device cuda: torch sees no CUDA device here (use --device cpu or auto)")
    return torch.device(name)


def autocast(device: torch.device) -> ContextManager:
    """Mixed precision on a CUDA device (bfloat16 autocast: no loss scaling needed); full precision elsewhere."""
    import torch

    return torch.autocast("cuda", dtype=torch.bfloat16) if device.type == "cuda" else nullcontext()
