"""The README's diagram script wires the blocks by hand and runs."""

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).parents[1] / "README.md"


def test_the_readme_diagram_script_runs(tmp_path):
    text = README.read_text()
    section = text[text.index("## The trial diagram"):text.index("## Grasping and planning")]
    script = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(script) == 1
    path = tmp_path / "diagram_by_hand.py"
    path.write_text(script[0])
    result = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1].startswith(("pre_grasp", "grasp")), result.stdout
