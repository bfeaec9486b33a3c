"""Safe by default: Meshcat on this machine only, checkpoints and YAML loaded without running anyone's code."""

import socket
from pathlib import Path

import pytest
import torch

from drake_grasp.cli.main import main
from drake_grasp.errors import UserError
from drake_grasp.grasping.taught import load_taught_grasp
from drake_grasp.scenarios.scenario import load_scenario
from drake_grasp.visualization.meshcat import new_meshcat


class Payload:
    """What a malicious pickle would build (it must never be constructed by loading)."""

    built = False

    def __reduce__(self):
        return (_build, ())


def _build():
    Payload.built = True
    return "pwned"


def test_meshcat_listens_on_this_machine_only():
    meshcat = new_meshcat()
    assert meshcat.web_url().startswith("http://localhost:")
    port = meshcat.port()
    addresses = {info[4][0] for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET)}
    for address in addresses - {"127.0.0.1", "127.0.1.1"}:  # another interface of this machine, if it has one
        with pytest.raises(OSError):
            socket.create_connection((address, port), timeout=1.0).close()


def test_a_checkpoint_holding_code_is_refused_without_running_it(tmp_path, capsys):
    path = tmp_path / "evil.pt"
    torch.save({"format": "drake_grasp/rectangle_model", "model": Payload()}, path)
    (tmp_path / "data").mkdir()
    assert main(["evaluate", "grasp-rectangle", "--data", str(tmp_path / "data"), "--checkpoint", str(path),
                 "--out", str(tmp_path / "out")]) == 2
    assert "evil.pt" in capsys.readouterr().err
    assert not Payload.built


@pytest.mark.parametrize("tag", ["!!python/object/apply:os.system ['true']", "!!python/name:os.system"])
def test_yaml_with_python_tags_is_refused(tmp_path, tag):
    with pytest.raises(UserError):
        load_scenario("evil.yaml", text=f"directives: {tag}\n")
    path = tmp_path / "grasp.yaml"
    path.write_text(f"schema: {tag}\n")
    with pytest.raises(UserError):
        load_taught_grasp(path)


def test_nothing_unpickles():
    """Every file the package reads is JSON, safe YAML, an image, NPY/NPZ without pickles or a weights-only
    torch file: no unpickling anywhere in its source."""
    import drake_grasp

    sources = "\n".join(p.read_text() for p in Path(drake_grasp.__file__).parent.rglob("*.py"))
    for unsafe in ("pickle.load", "allow_pickle=True", "weights_only=False", "yaml.unsafe_load", "yaml.Loader"):
        assert unsafe not in sources, unsafe


def test_commands_write_only_under_out(user_scenario, tmp_path, monkeypatch):
    """A run writes under its --out and nowhere else: not in the working directory, not beside the inputs."""
    monkeypatch.chdir(tmp_path)
    before = set(tmp_path.rglob("*"))
    out = tmp_path / "runs"
    assert main(["scene", str(user_scenario), "--duration", "0.05", "--out", str(out / "scene")]) == 0
    assert main(["demo", "--trials", "1", "--out", str(out / "demo")]) == 0
    assert {p for p in tmp_path.rglob("*") if not p.is_relative_to(out)} == before
