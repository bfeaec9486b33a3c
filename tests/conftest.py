import functools

import pytest
from hypothesis import settings

from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.scenarios.station import Station, build_station

# The same examples on every run (CI included): a property test that fails, fails every time.
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.load_profile("deterministic")


@functools.cache
def _station(name: str) -> Station:
    return build_station(load_scenario(name), source=name)


@pytest.fixture
def shipped_station():
    """Build (once per session) the station of a shipped scenario by name."""
    return _station


USER_BOX_SDF = """<?xml version="1.0"?>
<sdf version="1.9">
  <model name="my_box">
    <link name="my_box_link">
      <inertial><mass>0.2</mass><inertia><ixx>1e-4</ixx><iyy>1e-4</iyy><izz>1e-4</izz>
        <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
      <visual name="v"><geometry><box><size>0.10 0.08 0.06</size></box></geometry>
        <material><diffuse>0.9 0.2 0.2 1</diffuse></material></visual>
      <collision name="c"><geometry><box><size>0.10 0.08 0.06</size></box></geometry></collision>
    </link>
  </model>
</sdf>
"""

# A user's own scenario: their SDF box welded 0.7 m below a camera that looks straight down.
USER_SCENARIO = """
directives:
- add_model: {name: my_box, file: models/my_box.sdf}
- add_weld:
    parent: world
    child: my_box::my_box_link
    X_PC: {translation: [0.05, -0.03, 0.27], rotation: !Rpy {deg: [0, 0, 25]}}
cameras:
  top:
    width: 640
    height: 480
    focal: !FocalLength {x: 600.0, y: 610.0}
    depth: true
    label: true
    z_near: 0.2
    z_far: 2.0
    X_PB: {translation: [0.0, 0.0, 1.0], rotation: !Rpy {deg: [180, 0, -90]}}
"""


@pytest.fixture
def user_scenario(tmp_path):
    """A user's scenario file with their own SDF referenced by a relative path."""
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "my_box.sdf").write_text(USER_BOX_SDF)
    path = tmp_path / "my_scenario.yaml"
    path.write_text(USER_SCENARIO)
    return path
