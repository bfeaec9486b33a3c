"""The layers of the package (pyproject.toml's import-linter contracts) hold: a crossed layer fails the suite."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]


def _lint_imports() -> str:
    found = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    assert found, "lint-imports is not installed (the dev extra pins import-linter)"
    return found


def test_no_layer_is_crossed_and_no_pipeline_imports_another():
    result = subprocess.run([_lint_imports(), "--no-logo", "--no-cache"], cwd=ROOT, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-1000:]
    assert "Contracts: 2 kept, 0 broken." in result.stdout


def test_a_crossed_layer_is_caught(tmp_path):
    """The contracts can fail: a copy of the package where a shared block imports a pipeline breaks them."""
    copy = tmp_path / "drake_grasp"
    shutil.copytree(ROOT / "drake_grasp", copy, ignore=shutil.ignore_patterns("__pycache__", "sdf", "models"))
    (copy / "planning" / "crossed.py").write_text("from drake_grasp.pipelines.pose_class import trial  # noqa\n")
    (copy / "pipelines" / "grasp_rectangle" / "crossed.py").write_text(
        "from drake_grasp.pipelines.trained_grasp import trial  # noqa\n")
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    result = subprocess.run([_lint_imports(), "--no-logo", "--no-cache"], cwd=tmp_path, capture_output=True,
                            text=True, timeout=300, env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert result.returncode != 0
    assert "drake_grasp.planning is not allowed to import drake_grasp.pipelines" in result.stdout
    assert "Contracts: 0 kept, 2 broken." in result.stdout
