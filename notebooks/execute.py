"""Execute the notebooks in place and keep their outputs, images made small, so that the pictures show where the
notebooks are read without running them (``make notebooks``; the tests execute them again, in short mode).

    python notebooks/execute.py [NOTEBOOK ...]   # default: every notebook here
"""

from __future__ import annotations

import base64
import os
import sys
from pathlib import Path

import cv2
import nbformat
import numpy as np
from nbclient import NotebookClient

HERE = Path(__file__).parent
MAX_WIDTH = 560  # px: a stored image's largest width


def small_png(data: str) -> str:
    """A base64 PNG at most MAX_WIDTH wide, re-encoded at the highest compression."""
    image = cv2.imdecode(np.frombuffer(base64.b64decode(data), np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None:
        return data
    if image.shape[1] > MAX_WIDTH:
        scale = MAX_WIDTH / image.shape[1]
        image = cv2.resize(image, (MAX_WIDTH, round(image.shape[0] * scale)), interpolation=cv2.INTER_AREA)
    ok, encoded = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    return base64.b64encode(encoded.tobytes()).decode("ascii") if ok else data


def execute(path: Path) -> int:
    """Run ``path`` top to bottom (short mode: DRAKE_GRASP_SHORT=1) and store it with its outputs; returns the
    number of images kept."""
    os.environ["DRAKE_GRASP_SHORT"] = "1"
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, timeout=900, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    images = 0
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            if "image/png" in output.get("data", {}):
                output["data"]["image/png"] = small_png(output["data"]["image/png"])
                images += 1
    nbformat.write(notebook, path)
    return images


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv] or sorted(HERE.glob("*.ipynb"))
    for path in paths:
        print(f"{path.name}: {execute(path)} images, {path.stat().st_size // 1024} KiB", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
