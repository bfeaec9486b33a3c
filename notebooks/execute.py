"""Execute the notebooks in place and keep their outputs, images made small, so that the pictures show where the
notebooks are read without running them (``make notebooks``; the tests execute them again, in short mode).

    python notebooks/execute.py [NOTEBOOK ...]           # default: every notebook here
    python notebooks/execute.py --shrink [NOTEBOOK ...]  # only make the stored outputs small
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
MAX_HTML = 100_000  # characters: a larger HTML output (a Meshcat recording, megabytes) is stored as a note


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


def shrink(notebook: nbformat.NotebookNode) -> int:
    """Make ``notebook``'s outputs small enough to store: images at most MAX_WIDTH wide, a large HTML output
    (a Meshcat recording) replaced by a line saying how to see it; returns the number of images kept."""
    images = 0
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            if "image/png" in data:
                data["image/png"] = small_png(data["image/png"])
                images += 1
            if len(data.get("text/html", "")) > MAX_HTML:
                del data["text/html"]
                data["text/plain"] = "(a Meshcat recording: run the notebook to replay it here)"
    return images


def execute(path: Path) -> int:
    """Run ``path`` top to bottom (short mode: DRAKE_GRASP_SHORT=1) and store it with its outputs; returns the
    number of images kept."""
    os.environ["DRAKE_GRASP_SHORT"] = "1"
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, timeout=900, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    images = shrink(notebook)
    nbformat.write(notebook, path)
    return images


def main(argv: list[str]) -> int:
    only_shrink = "--shrink" in argv
    paths = [Path(a) for a in argv if a != "--shrink"] or sorted(HERE.glob("*.ipynb"))
    for path in paths:
        if only_shrink:
            notebook = nbformat.read(path, as_version=4)
            images = shrink(notebook)
            nbformat.write(notebook, path)
        else:
            images = execute(path)
        print(f"{path.name}: {images} images, {path.stat().st_size // 1024} KiB", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
