"""``teach --interactive``: Meshcat sliders jog the wrist by IK, buttons snap, record and quit (driven headlessly
with the messages a browser sends)."""

import json
import struct

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RollPitchYaw

from drake_grasp.cli.main import main
from drake_grasp.errors import UserError
from drake_grasp.grasping.taught import load_taught_grasp
from drake_grasp.grasping.transforms import pregrasp_pose
from drake_grasp.pipelines.trained_grasp.teach import QUIT, RECORD, SLIDERS, SNAP, InteractiveTeacher, teach
from drake_grasp.poses import pose_error

IK_TOLERANCE = (5e-4, np.radians(0.5))  # the teaching IK's (m, rad)


def _msgpack(message: dict[str, str | float]) -> bytes:
    """A flat map of strings and floats in MessagePack, as Meshcat's browser client sends its controls."""
    packed = bytes([0x80 | len(message)])
    for item in (x for pair in message.items() for x in pair):
        if isinstance(item, str):
            packed += bytes([0xD9, len(item.encode())]) + item.encode()
        else:
            packed += b"\xcb" + struct.pack(">d", item)
    return packed


def _click(teacher: InteractiveTeacher, button: str) -> None:
    teacher.meshcat._InjectWebsocketMessage(message=_msgpack({"type": "button", "name": button}))


def _drag(teacher: InteractiveTeacher, slider: str, value: float) -> None:
    teacher.meshcat._InjectWebsocketMessage(message=_msgpack({"type": "slider", "name": slider, "value": value}))


@pytest.fixture
def teacher():
    return InteractiveTeacher("wrench", "top", "right", Meshcat())


@pytest.fixture(scope="module")
def taught():
    return teach("wrench", "top", "right")


def _tool_pose(scene):
    """Where the tool frame is (the truth; the scene's X_BG is the encoders' reading of it)."""
    return scene.tool.CalcPoseInWorld(scene.station.plant_context(scene.context))


def test_starts_at_the_demonstration_backed_off(teacher):
    assert teacher.last_ik.success and np.array_equal(teacher.sliders(), np.zeros(6))
    X_WS = pregrasp_pose(teacher.scene.X_WG_demo, 0.10)
    translation, rotation = pose_error(_tool_pose(teacher.scene), X_WS)
    assert translation < IK_TOLERANCE[0] and rotation < IK_TOLERANCE[1]


def test_starts_nearer_where_the_arm_cannot_back_off_that_far():
    teacher = InteractiveTeacher("wrench", "side", "left", Meshcat())
    assert teacher.last_ik.success and 0 < teacher.sliders()[0] <= 0.10
    assert teacher.sliders()[1:] == pytest.approx(np.zeros(5), abs=1e-12)


def test_jogging_moves_the_tool_frame_by_the_slider_offsets(teacher):
    for slider, value in zip(SLIDERS, (0.05, 0.0, -0.02, 0.0, 0.0, 10.0)):
        _drag(teacher, slider, value)
    assert teacher.step() is None
    assert teacher.last_ik.success, teacher.last_ik.reason
    X_SG = teacher.X_WS.inverse() @ _tool_pose(teacher.scene)
    translation, rotation = pose_error(X_SG, RigidTransform(RollPitchYaw(0.0, 0.0, np.radians(10.0)), [0.05, 0, -0.02]))
    assert translation < IK_TOLERANCE[0] and rotation < IK_TOLERANCE[1]


def test_an_unreachable_jog_is_reported_and_the_posture_kept(teacher, capsys):
    X_WG_before = teacher.scene.X_BG()
    teacher.meshcat.SetSliderValue(SLIDERS[0], 1.0)
    assert teacher.step() is None
    assert not teacher.last_ik.success and "out of reach" in capsys.readouterr().err
    assert pose_error(teacher.scene.X_BG(), X_WG_before) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert teacher.snap_to_demonstration().success  # and back in reach


def test_snap_and_record_match_the_non_interactive_teaching(teacher, taught):
    _click(teacher, SNAP)
    assert teacher.step() is None
    assert teacher.sliders() == pytest.approx([0.10, 0, 0, 0, 0, 0], abs=1e-12)
    _click(teacher, RECORD)
    recorded = teacher.step()
    assert recorded is not None and (recorded.object, recorded.grasp, recorded.arm) == ("wrench", "top", "right")
    translation, rotation = pose_error(recorded.X_OG, taught.X_OG)
    assert translation < 0.002 and np.degrees(rotation) < 1.0
    assert recorded.vision_method == taught.vision_method and "Meshcat" in recorded.note


def test_quit_and_timeout(teacher):
    with pytest.raises(UserError, match="--timeout 0.1 s"):
        teacher.run(poll_s=0.01, timeout_s=0.1)
    _click(teacher, QUIT)
    assert teacher.run(poll_s=0.01) is None and teacher.quit


def test_cli_saves_the_recorded_grasp_as_the_non_interactive_path(tmp_path, monkeypatch, capsys):
    def snap_and_record(self, poll_s=0.05, timeout_s=None):
        self.snap_to_demonstration()
        return self.record()

    monkeypatch.setattr(InteractiveTeacher, "run", snap_and_record)
    out = tmp_path / "teach"
    assert main(["teach", "--object", "wrench", "--grasp", "top", "--arm", "right", "--interactive",
                 "--out", str(out)]) == 0
    assert "Meshcat: http://" in capsys.readouterr().out
    grasp = load_taught_grasp(out / "wrench_top_right.yaml")
    report = json.loads((out / "report.json").read_text())
    assert report["file"] == str(out / "wrench_top_right.yaml") and "Meshcat" in grasp.note
    assert np.allclose(report["X_OG"], grasp.X_OG.GetAsMatrix4(), atol=1e-12)


def test_cli_quit_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(InteractiveTeacher, "run", lambda self, poll_s=0.05, timeout_s=None: None)
    out = tmp_path / "teach"
    assert main(["teach", "--object", "wrench", "--grasp", "top", "--arm", "right", "--interactive",
                 "--out", str(out)]) == 0
    assert "nothing written" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize("argv, expected", [
    (["--interactive", "--timeout", "0.2"], "no grasp recorded within --timeout 0.2 s"),
    (["--timeout", "5"], "--timeout applies to --interactive only"),
])
def test_cli_timeout_errors(tmp_path, capsys, argv, expected):
    out = tmp_path / "teach"
    assert main(["teach", "--object", "wrench", "--grasp", "top", "--arm", "right", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {expected}")
    assert not out.exists()
