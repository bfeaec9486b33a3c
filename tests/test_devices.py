"""Where the learned models run (``--device``), and the GPU training script's CPU path on tiny data."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from drake_grasp.cli.main import main
from drake_grasp.errors import UserError
from drake_grasp.learning.devices import resolve_device

SCRIPT = Path(__file__).parents[1] / "scripts" / "train_paper_archs.sh"


def test_devices_resolve_to_what_torch_has():
    assert resolve_device("cpu") == torch.device("cpu")
    assert resolve_device("auto") == torch.device("cuda" if torch.cuda.is_available() else "cpu")
    with pytest.raises(UserError, match="--device must be one of"):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(UserError, match="no CUDA device"):
            resolve_device("cuda")


@pytest.mark.skipif(torch.cuda.is_available(), reason="a CUDA device is here: --device cuda is no error")
def test_asking_for_a_gpu_where_there_is_none_is_one_line(tmp_path, capsys):
    assert main(["train", "grasp-rectangle", "--data", str(tmp_path), "--device", "cuda",
                 "--out", str(tmp_path / "m.pt")]) == 2
    assert "--device cuda: torch sees no CUDA device" in capsys.readouterr().err


def test_the_paper_archs_script_trains_and_scores_both_on_the_cpu(tmp_path):
    """The GPU script end to end on the CPU: a tiny rendered dataset, one epoch of VGG-16 and of ResNet-50, each
    scored (the figures are meaningless at this size; that it runs is the point)."""
    env = {**os.environ, "DEVICE": "cpu", "IMAGES": "6", "OBJECTS": "2", "EPOCHS": "1", "BATCH": "2",
           "WORKERS": "1", "TRAIN_SPLIT": "image", "EVAL_SPLIT": "all", "OUT": str(tmp_path), "DG": f"{sys.executable} -m drake_grasp"}
    result = subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    for arch in ("vgg16", "resnet50"):
        assert (tmp_path / f"{arch}.pt").is_file() and (tmp_path / f"evaluate-{arch}" / "report.json").is_file()
        assert f"{arch}: trained in" in result.stdout
