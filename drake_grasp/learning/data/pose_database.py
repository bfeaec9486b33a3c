"""Reading a pose-class database (``drake-grasp dataset pose-class``): its splits' crops, classes and records."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from drake_grasp.campaigns.campaign import RECORDS
from drake_grasp.errors import UserError
from drake_grasp.perception.calibration import SUPPORT_FILE


@dataclass
class Split:
    images: torch.Tensor  # (N, 1, 46, 46) float32, grey levels
    labels: torch.Tensor  # (N,) int64
    records: list[dict[str, Any]]  # the manifest lines, in order (missed images included, without a crop)
    missed: list[dict[str, Any]]
    colour: torch.Tensor | None = None  # (N, 3, 46, 46) RGB of the same windows, where the database has them


def load_split(data: Path, split: str, central_only: bool = False, colour: bool = False) -> Split:
    """The crops and classes of one split ("train", "test1"; ``central_only``: test II) of a database; with
    ``colour``, the colour crops too when every crop has one (databases made before them have none)."""
    manifest = data / RECORDS
    if not manifest.is_file():
        raise UserError(f"{manifest}: no pose-class database here (make one with drake-grasp dataset pose-class)")
    records = []
    for number, line in enumerate(manifest.read_text().splitlines(), start=1):
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            raise UserError(f"{manifest}: line {number} is not a record") from None
        if record.get("split") == split and (record.get("central") or not central_only):
            records.append(record)
    if not records:
        raise UserError(f"{manifest}: no '{split}' images")
    images, labels, missed = [], [], []
    for record in records:
        if record.get("crop") is None:
            missed.append(record)
            continue
        crop = cv2.imread(str(data / record["crop"]), cv2.IMREAD_GRAYSCALE)
        if crop is None or crop.shape != (46, 46):
            raise UserError(f"{data / record['crop']}: not a 46x46 grey crop")
        images.append(crop)
        labels.append(int(record["class"]))
    tensor = torch.from_numpy(np.stack(images).astype(np.float32)[:, None]) if images else torch.zeros(0, 1, 46, 46)
    colours = None
    cropped = [r for r in records if r.get("crop") is not None]
    if colour and cropped and all(r.get("colour_crop") for r in cropped):
        pixels = [cv2.imread(str(data / r["colour_crop"]), cv2.IMREAD_COLOR) for r in cropped]
        if all(p is not None and p.shape == (46, 46, 3) for p in pixels):
            colours = torch.from_numpy(np.stack([p[:, :, ::-1] for p in pixels]).astype(np.float32)).permute(0, 3, 1, 2)
    return Split(tensor, torch.tensor(labels, dtype=torch.int64), records, missed, colours)


TABLE = SUPPORT_FILE  # in a database's calibration/: the table top as its calibration measured it


def read_table_height(path: Path) -> float:
    """The table height (m, world frame) a database's calibration measured (``calibration/table.json``)."""
    try:
        return float(json.loads(path.read_text())["height_m"])
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise UserError(f"{path}: not a table height record ({error})") from None
