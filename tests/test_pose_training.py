"""Training and evaluating the MPCNN on a tiny rendered database: checkpoints, resume, Table I's fields."""

import json

import pytest
import torch

from drake_grasp.cli.main import main
from drake_grasp.errors import UserError
from drake_grasp.learning.models.pose_predictor import load_checkpoint
from drake_grasp.learning.training.mpcnn import train


@pytest.fixture(scope="module")
def database(tmp_path_factory):
    out = tmp_path_factory.mktemp("db")
    assert main(["dataset", "pose-class", "--seed", "2", "--images", "24", "--out", str(out)]) == 0
    return out


def test_train_checkpoint_resume_and_evaluate(database, tmp_path, capsys):
    model = tmp_path / "model.pt"
    assert main(["train", "pose-class", "--data", str(database), "--epochs", "2", "--out", str(model)]) == 0
    state = load_checkpoint(model)  # weights only
    assert state["epoch"] == 2 and len(state["history"]["loss"]) == 2
    assert main(["train", "pose-class", "--data", str(database), "--epochs", "3", "--out", str(model),
                 "--resume"]) == 0
    assert load_checkpoint(model)["epoch"] == 3 and (tmp_path / "model.curves.png").is_file()
    out = tmp_path / "evaluation"
    assert main(["evaluate", "pose-class", "--data", str(database), "--checkpoint", str(model), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["classes"] == 44 and set(report["test1"]) >= {"images", "error_rate"}
    assert report["test2"]["images"] <= report["test1"]["images"]
    assert {r["object"] for r in report["per_object"]} == {"box", "screwdriver", "pen", "cup", "coke_bottle"}
    assert (out / "confusion.png").is_file()


def test_a_foreign_checkpoint_is_refused(tmp_path):
    (tmp_path / "bad.pt").write_bytes(b"garbage")
    with pytest.raises(UserError, match="bad.pt"):
        load_checkpoint(tmp_path / "bad.pt")
    torch.save({"format": "something else"}, tmp_path / "other.pt")
    with pytest.raises(UserError, match="format"):
        load_checkpoint(tmp_path / "other.pt")


def test_several_databases_pool_their_train_splits(database, tmp_path):
    single = train(database, tmp_path / "one.pt", epochs=1)
    pooled = train([database, database], tmp_path / "two.pt", epochs=1)
    assert pooled["train_images"] == 2 * single["train_images"] > 0
    with pytest.raises(UserError, match="no pose-class database"):
        train([database, tmp_path / "nowhere"], tmp_path / "three.pt", epochs=1)
