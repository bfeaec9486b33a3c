"""Every notebook in notebooks/ runs from top to bottom (short mode): a notebook that fails fails the tests."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, monkeypatch):
    monkeypatch.setenv("DRAKE_GRASP_SHORT", "1")
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
                   ).execute()
    errors = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
    images = [o for cell in notebook.cells for o in cell.get("outputs", []) if "image/png" in o.get("data", {})]
    assert len(images) >= 3  # camera frames, the detections, a trajectory or a confusion matrix


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_each_stored_notebook_carries_its_pictures(path):
    """Stored executed (``make notebooks``), so the pictures show where the notebook is read; images kept small."""
    notebook = nbformat.read(path, as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert all(cell.get("execution_count") for cell in code), "run `make notebooks` and commit the outputs"
    images = [o for cell in code for o in cell.get("outputs", []) if "image/png" in o.get("data", {})]
    assert len(images) >= 3
    assert not [o for cell in code for o in cell.get("outputs", []) if o.get("output_type") == "error"]
    assert path.stat().st_size < 1_500_000


def test_there_is_a_notebook():
    assert {"trained_grasp", "pose_class"} <= {p.stem for p in NOTEBOOKS}
