"""pose-class's database: the design's counts, and a few images rendered, segmented and cropped end to end."""

import json
from collections import Counter

import cv2

from drake_grasp.cli.main import main
from drake_grasp.experiments.pose_database import design


def test_the_design_counts_are_the_papers():
    specs = design()
    counts = Counter(s.split for s in specs)
    assert counts == {"train": 1320, "test1": 1980} and sum(s.central for s in specs) == 924
    per_class = Counter((s.split, s.pose_class) for s in specs)
    assert set(per_class.values()) == {30, 45}
    assert len({s.illumination for s in specs if s.split == "train"} & {s.illumination for s in specs
                                                                         if s.split == "test1"}) == 0


def test_a_few_images_become_crops_from_the_segmentation(tmp_path):
    out = tmp_path / "db"
    assert main(["dataset", "pose-class", "--seed", "5", "--images", "10", "--out", str(out)]) == 0
    records = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert len(records) == 10 and {"object", "class", "yaw_deg", "illumination", "seed", "split"} <= set(records[0])
    crops = [r for r in records if r["outcome"] == "crop"]
    assert len(crops) >= 8
    image = cv2.imread(str(out / crops[0]["crop"]), cv2.IMREAD_GRAYSCALE)
    assert image.shape == (46, 46)
    report = json.loads((out / "report.json").read_text())
    assert report["images"] == 10 and (out / "dictionary.npz").is_file() and (out / "calibration/camera.yaml").is_file()
    assert main(["dataset", "pose-class", "--seed", "5", "--images", "10", "--out", str(out), "--resume"]) == 0
    assert len((out / "trials.jsonl").read_text().splitlines()) == 10  # nothing redone
