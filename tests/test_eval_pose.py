"""The pose benchmark itself: its report fields, files and the user's own registered cover."""

import json

import cv2
import numpy as np

from drake_grasp.cli.main import main


def test_eval_pose_color_markers_report(tmp_path, capsys):
    out = tmp_path / "eval"
    assert main(["eval-pose", "--method", "color-markers", "--trials", "3", "--seed", "5", "--out", str(out),
                 "--depth-noise", "both", "--frames", "1"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["command"] == "eval-pose" and report["seed"] == 5 and report["method"] == "color-markers"
    assert report["trials"] == 6 and report["detected"] == 6  # 3 per tool
    for key in ("translation_error_mm", "rotation_error_deg"):
        assert set(report[key]) == {"median", "p95", "max"}
    assert set(report["latency_ms"]) == {"median", "p95"}
    assert report["translation_error_mm"]["median"] < 3.0
    assert report["with_depth_noise"]["trials"] == 6
    assert {row["object"] for row in report["per_object"]} == {"screwdriver", "wrench"}
    assert len((out / "trials.jsonl").read_text().splitlines()) == 12
    assert (out / "translation_error_mm.png").is_file() and (out / "rotation_error_deg.png").is_file()
    assert (out / "frames" / "wrench_000.png").is_file() and (out / "frames" / "wrench_000_noisy.png").is_file()


def test_eval_pose_is_deterministic_for_a_seed(tmp_path):
    for name in ("a", "b"):
        assert main(["eval-pose", "--method", "color-markers", "--object", "wrench", "--trials", "2", "--seed", "9",
                     "--out", str(tmp_path / name), "--frames", "0"]) == 0
    strip = [[{k: v for k, v in json.loads(line).items() if k != "latency_ms"}
              for line in (tmp_path / name / "trials.jsonl").read_text().splitlines()] for name in ("a", "b")]
    assert strip[0] == strip[1]


def test_eval_pose_on_a_users_registered_cover(tmp_path):
    rng = np.random.default_rng(3)
    photo = np.full((600, 450, 3), 255, np.uint8)
    for _ in range(260):  # a busy, photo-like collage
        centre = tuple(int(c) for c in rng.integers(0, [450, 600]))
        colour = tuple(int(c) for c in rng.integers(0, 255, 3))
        cv2.circle(photo, centre, int(rng.integers(4, 40)), colour, -1)
        cv2.rectangle(photo, centre, tuple(int(c) for c in np.add(centre, rng.integers(-30, 30, 2))), colour[::-1], 2)
    texture = tmp_path / "my_poster.jpg"  # a JPEG: VTK renders some as noise unless re-encoded
    cv2.imwrite(str(texture), photo)
    out = tmp_path / "eval"
    assert main(["eval-pose", "--method", "homography", "--texture", str(texture), "--size", "0.18", "0.24",
                 "--trials", "4", "--seed", "2", "--out", str(out), "--frames", "1"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["trials"] == 4 and report["detected"] >= 3
    assert report["translation_error_mm"]["median"] < 5.0 and report["rotation_error_deg"]["median"] < 2.0
    assert (out / "registered" / "registered_cover.sdf").is_file()


def test_eval_pose_errors(tmp_path, capsys):
    assert main(["eval-pose", "--method", "homography", "--texture", str(tmp_path / "none.png"), "--size", "0.1",
                 "0.1", "--trials", "1"]) == 2
    assert "none.png" in capsys.readouterr().err
    assert main(["eval-pose", "--method", "color-markers", "--object", "hammer", "--trials", "1",
                 "--out", str(tmp_path / "o")]) == 2
    assert "hammer" in capsys.readouterr().err
