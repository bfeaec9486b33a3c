"""The bad-input battery: every kind of malformed, truncated, mismatched or missing input a user can hand the
commands ends in exit status 2 and one ``error:`` line naming the file, field or value, never a traceback; an
all-black frame is not bad input: a valid run that finds nothing."""

import json
import re
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from drake_grasp.cli.main import main

PERCEIVE = ["perceive", "--method", "color-markers", "--object", "wrench"]


@pytest.fixture
def files(tmp_path):
    """A good camera, colour and depth frame, and one bad file of each kind."""
    camera = {"width": 64, "height": 48, "fx": 60.0, "fy": 60.0, "cx": 31.5, "cy": 23.5}
    (tmp_path / "camera.yaml").write_text(yaml.safe_dump(camera))
    cv2.imwrite(str(tmp_path / "black.png"), np.zeros((48, 64, 3), np.uint8))
    cv2.imwrite(str(tmp_path / "depth.png"), np.full((48, 64), 800, np.uint16))
    (tmp_path / "text.png").write_text("hello")
    (tmp_path / "truncated.png").write_bytes((tmp_path / "black.png").read_bytes()[:40])
    np.save(tmp_path / "small_depth.npy", np.zeros((10, 10), np.float32))
    (tmp_path / "no_fx.yaml").write_text(yaml.safe_dump({k: v for k, v in camera.items() if k != "fx"}))
    (tmp_path / "broken.yaml").write_text("scenario: [unclosed\n")
    (tmp_path / "empty").mkdir()
    (tmp_path / "checkpoint.pt").write_text("not a checkpoint")
    (tmp_path / "resume").mkdir()
    (tmp_path / "resume" / "trials.jsonl").write_text('{"trial": 0}\nGARBAGE\n{"trial": 1}\n')
    (tmp_path / "trajectory.json").write_text("{not json")
    shipped = Path(__file__).parents[1] / "drake_grasp" / "scenarios" / "data" / "pr2_tripod.yaml"
    (tmp_path / "uncalibrated.yaml").write_text(re.sub(
        r"\n( +)encoder_offsets: true[^\n]*", r"\n\1encoder_offsets: true\n\1encoder_calibration: {elbow: 0.1}",
        shipped.read_text()))
    return tmp_path


def _frames(rgb="black.png", depth="depth.png", camera="camera.yaml"):
    return ["--rgb", rgb, "--depth", depth, "--camera", camera]


BATTERY = [
    ("malformed scenario YAML", ["scene", "broken.yaml"], "broken.yaml: malformed YAML (line 2"),
    ("missing scenario file", ["scene", "missing.yaml"], "missing.yaml: no such scenario file"),
    ("camera YAML without a field", PERCEIVE + _frames(camera="no_fx.yaml"), "no_fx.yaml: missing field 'fx'"),
    ("a text file as the colour image", PERCEIVE + _frames(rgb="text.png"), "text.png: not a readable colour image"),
    ("a truncated PNG", PERCEIVE + _frames(rgb="truncated.png"), "truncated.png: not a readable colour image"),
    ("depth of the wrong size", PERCEIVE + _frames(depth="small_depth.npy"), "small_depth.npy: image is 10x10"),
    ("a missing texture photograph", ["perceive", "--method", "homography", "--texture", "missing.png", "--size",
                                      "0.2", "0.3", *_frames()], "missing.png: reference image not found"),
    ("no Cornell data in the folder", ["train", "grasp-rectangle", "--data", "empty", "--epochs", "1"],
     "empty: no Cornell images"),
    ("no pose database in the folder", ["evaluate", "pose-class", "--data", "empty"], "no pose-class database here"),
    ("a text file as the checkpoint", ["evaluate", "grasp-rectangle", "--data", "empty", "--checkpoint",
                                       "checkpoint.pt"], "checkpoint.pt: not a drake-grasp grasp-rectangle checkpoint"),
    ("a corrupt trial record on --resume", ["reproduce", "trained-grasp", "--trials", "2", "--resume", "--out",
                                            "resume"], "trials.jsonl: line 2 is not a trial record"),
    ("a malformed trajectory file", ["stream", "--trajectory", "trajectory.json", "--simulate"],
     "trajectory.json: not valid JSON"),
    ("a count out of range", ["reproduce", "trained-grasp", "--trials", "0"], "--trials must be at least 1 (got 0)"),
    ("an encoder calibration of a joint the robot lacks", ["scene", "uncalibrated.yaml"],
     "'robots.pr2.encoder_calibration': no posture joint 'elbow'"),
    ("a camera the scenario lacks", ["calibrate", "pr2_tripod", "--camera", "nope"], "no camera 'nope'"),
    ("an unknown object", ["perceive", "--method", "color-markers", "--object", "anvil", *_frames()], "anvil"),
]


@pytest.mark.parametrize("argv, expected", [case[1:] for case in BATTERY], ids=[case[0] for case in BATTERY])
def test_bad_input_is_one_error_line_and_exit_2(files, monkeypatch, capsys, argv, expected):
    monkeypatch.chdir(files)
    out = [] if "--out" in argv or argv[0] == "perceive" else ["--out", str(files / "out")]
    assert main([*argv, *out]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err, err
    assert expected in err


def test_an_all_black_frame_is_a_valid_run_that_finds_nothing(files, monkeypatch, capsys):
    monkeypatch.chdir(files)
    assert main(PERCEIVE + _frames()) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["valid"] is False and result["reason"]
