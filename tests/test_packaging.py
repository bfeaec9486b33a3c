"""The built wheel (not only the checkout) carries and finds its SDF models, textures and scenarios."""

import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_wheel_finds_its_data(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(tmp_path), str(REPO)],
                   check=True, capture_output=True)
    (wheel,) = tmp_path.glob("drake_grasp-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for required in ("drake_grasp/sdf/package.xml", "drake_grasp/sdf/robots/pr2.sdf",
                     "drake_grasp/sdf/textures/sticker_book_cover.png", "drake_grasp/models/README.md",
                     "drake_grasp/scenarios/data/pr2_tripod.yaml"):
        assert required in names, required
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    script = (
        "from drake_grasp.paths import sdf_root; from drake_grasp.scenarios.scenario import load_scenario;"
        "from drake_grasp.scenarios.station import build_station;"
        "s = build_station(load_scenario('pr2_tripod')); print(sdf_root())"
    )
    result = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env={"PYTHONPATH": str(site)},
                            check=True, capture_output=True, text=True)
    assert result.stdout.strip() == str(site / "drake_grasp" / "sdf")
