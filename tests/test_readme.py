"""The README stays short, its links resolve, and the architecture page's diagram script wires the blocks by
hand and runs."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]
README = ROOT / "README.md"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
# The script lies between these two headings of docs/architecture.md.
SCRIPT_FROM = "## The trial diagram"
SCRIPT_TO = "## Grasping and planning (the shared blocks)"


def _section(text, start, end):
    lines = text.splitlines(keepends=True)
    first = next(i for i, line in enumerate(lines) if line.rstrip("\n") == start)
    last = next(i for i, line in enumerate(lines) if i > first and line.rstrip("\n") == end)
    return "".join(lines[first:last])


def test_the_architecture_diagram_script_runs(tmp_path):
    section = _section(ARCHITECTURE.read_text(), SCRIPT_FROM, SCRIPT_TO)
    script = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(script) == 1
    path = tmp_path / "diagram_by_hand.py"
    path.write_text(script[0])
    result = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1].startswith(("pre_grasp", "grasp")), result.stdout


def test_the_readme_is_at_most_400_lines():
    lines = README.read_text().splitlines()
    assert len(lines) <= 400, f"README.md has {len(lines)} lines"


def _relative_links(text):
    """Markdown link and image targets, and HTML src/href attributes, that are not URLs or in-page anchors."""
    targets = re.findall(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", text)
    targets += re.findall(r"(?:src|href)=\"([^\"]+)\"", text)
    return [t for t in targets if not re.match(r"[a-z][a-z0-9+.-]*:", t) and not t.startswith("#")]


def test_every_relative_link_in_the_readme_exists():
    links = _relative_links(README.read_text())
    assert any(link.startswith("docs/images/") for link in links)
    assert any(re.fullmatch(r"docs/[^/]+\.md(#.*)?", link) for link in links)
    missing = [link for link in links if not (ROOT / link.split("#", 1)[0]).is_file()]
    assert not missing, f"README.md links to missing files: {missing}"
