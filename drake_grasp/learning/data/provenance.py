"""What a model was trained on, by content rather than by path: each training image's hash, each folder's seed and
hash, and the shape families its images show, so that evaluation knows a test image it trained on wherever the
folder was copied or regenerated, and Table II can tell held-out instances from held-out families.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from drake_grasp.learning.data.cornell import CornellImage

HASH_CHARS = 16  # hex digits of SHA-256 kept an image (64 bits: no collision in any dataset's millions)


def image_hash(image: CornellImage) -> str:
    """The content hash of a labelled image: its colour file's bytes and its good rectangles' file."""
    digest = hashlib.sha256(image.rgb_path.read_bytes())
    digest.update(image.positives_path.read_bytes())
    return digest.hexdigest()[:HASH_CHARS]


def folder_record(folder: Path, hashes: Sequence[str]) -> dict[str, Any]:
    """One training folder: where it was (for the reader only), the seed its ``report.json`` names (a drake-grasp
    dataset's; None for another tool's), its image count and the hash of its images' hashes."""
    report = Path(folder) / "report.json"
    seed = json.loads(report.read_text()).get("seed") if report.is_file() else None
    return {"folder": str(Path(folder).resolve()), "seed": seed, "images": len(hashes),
            "sha256": hashlib.sha256("".join(sorted(hashes)).encode()).hexdigest()}


def image_families(folder: Path) -> dict[int, list[str]]:
    """Image number -> the shape families in it, for a drake-grasp dataset (its ``trials.jsonl`` records); empty
    for another tool's folder. The paper's objects are family ``shipped``."""
    path = Path(folder) / "trials.jsonl"
    if not path.is_file():
        return {}
    out = {}
    for line in path.read_text().splitlines():
        record = json.loads(line)
        if record.get("outcome") == "labelled":
            out[int(record["image"])] = list(record["families"])
    return out
