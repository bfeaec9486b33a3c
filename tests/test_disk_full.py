"""A disk that fills mid-write (simulated): the file being written is left as it was, the campaign's records
already written stay whole and --resume finishes, and the command says so in one line."""

import errno
import json
import os
from functools import partial

import pytest
from test_campaign import FakeSpec, fake_failed, fake_trial

from drake_grasp.campaigns import campaign
from drake_grasp.campaigns.campaign import RECORDS, run_campaign
from drake_grasp.cli.main import main
from drake_grasp.io import atomic_write_text


def _full(*_args, **_kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_an_atomic_write_on_a_full_disk_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "report.json"
    atomic_write_text(path, "old\n")
    monkeypatch.setattr(os, "fsync", _full)
    with pytest.raises(OSError) as error:
        atomic_write_text(path, "new\n")
    assert error.value.errno == errno.ENOSPC and error.value.filename == str(path)
    assert path.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_a_campaign_stopped_by_a_full_disk_keeps_its_records_and_resumes(tmp_path, monkeypatch):
    task = partial(fake_trial, seed=3)
    specs = [FakeSpec(i) for i in range(6)]
    writes = []

    def fill_at_the_fourth(path, image):
        writes.append(path)
        if len(writes) == 4:
            _full()
        return original(path, image)

    original = campaign.write_png
    monkeypatch.setattr(campaign, "write_png", fill_at_the_fourth)
    with pytest.raises(OSError):
        run_campaign(task, specs, tmp_path, partial(fake_failed, seed=3))
    kept = [json.loads(line) for line in (tmp_path / RECORDS).read_text().splitlines()]
    assert [r["trial"] for r in kept] == [0, 1, 2]
    monkeypatch.setattr(campaign, "write_png", original)
    records = run_campaign(task, specs, tmp_path, partial(fake_failed, seed=3), resume=True)
    assert [r["trial"] for r in records] == list(range(6))
    assert records[:3] == kept


def test_a_command_on_a_full_disk_is_one_error_line(user_scenario, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(os, "fsync", _full)
    assert main(["scene", str(user_scenario), "--duration", "0.01", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "no space left on the device" in err and "\n" not in err
