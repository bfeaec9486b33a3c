"""The campaign runner on cheap fake trials: the same records whatever runs them, resume after a killed run,
errors recorded while the campaign goes on, Ctrl-C keeping the records, the report rebuilt from records."""

import json
import multiprocessing
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from functools import partial

import numpy as np
import pytest

from drake_grasp.campaigns.campaign import ERRORS, RECORDS, Output, run_campaign
from drake_grasp.cli.main import main
from drake_grasp.commands.reproduce import run_reproduce
from drake_grasp.errors import UserError
from drake_grasp.pipelines.trained_grasp.experiment import EXPERIMENT, paper_design, summarise
from drake_grasp.pipelines.trained_grasp.trial import TrialResult, TrialSpec

VARYING = ("wall_time_s", "pid")  # what may differ between runs of one trial


@dataclass(frozen=True)
class FakeSpec:
    trial: int


def fake_trial(spec: FakeSpec, seed: int, fail: tuple[int, ...] = (), interrupt: int | None = None,
               sleep: float = 0.05, die: dict[int, int] | None = None) -> Output:
    """A trial that is a pure function of (seed, trial index), as the real ones are; ``die``: trial -> the
    signal that kills its worker process."""
    start = time.perf_counter()
    if spec.trial == interrupt:
        raise KeyboardInterrupt
    if die and spec.trial in die:
        os.kill(os.getpid(), die[spec.trial])
    if spec.trial in fail:
        raise ValueError(f"trial {spec.trial} broke\nsecond line")
    time.sleep(sleep)
    rng = np.random.default_rng([seed, spec.trial])
    record = {"trial": spec.trial, "seed": seed, "outcome": "success" if rng.random() < 0.7 else "dropped",
              "value": float(rng.random()), "pid": os.getpid(), "wall_time_s": time.perf_counter() - start}
    image = np.full((4, 6, 3), spec.trial * 20, dtype=np.uint8)
    return Output(record, {f"frames/trial{spec.trial}.png": image, f"notes/trial{spec.trial}.txt": f"{spec.trial}\n"})


def fake_failed(spec: FakeSpec, reason: str, seed: int) -> dict:
    return {"trial": spec.trial, "seed": seed, "outcome": "error", "reason": reason}


def _campaign(out, n=6, seed=7, **options):
    task = partial(fake_trial, seed=seed,
                   **{k: options.pop(k) for k in ("fail", "interrupt", "sleep", "die") if k in options})
    return run_campaign(task, [FakeSpec(i) for i in range(n)], out, partial(fake_failed, seed=seed), **options)


def _content(records):
    return [{k: v for k, v in r.items() if k not in VARYING} for r in records]


def _lines(out):
    return [json.loads(line) for line in (out / RECORDS).read_text().splitlines()]


def test_the_records_do_not_depend_on_the_worker_count(tmp_path):
    one = _campaign(tmp_path / "one", workers=1)
    two = _campaign(tmp_path / "two", workers=2, sleep=0.5)  # long enough for both workers to start
    assert [r["trial"] for r in two] == list(range(6))  # in trial order, whatever the completion order
    assert _content(one) == _content(two)
    assert len({r["pid"] for r in one}) == 1 and len({r["pid"] for r in two}) == 2  # two processes did run
    assert sorted(_content(_lines(tmp_path / "two")), key=lambda r: r["trial"]) == _content(one)
    assert (tmp_path / "two" / "frames" / "trial5.png").is_file()
    assert (tmp_path / "two" / "notes" / "trial3.txt").read_text() == "3\n"


def test_resume_runs_only_the_missing_trials_after_a_killed_run(tmp_path):
    full = _campaign(tmp_path / "full")
    out = tmp_path / "killed"
    out.mkdir()
    lines = (tmp_path / "full" / RECORDS).read_text().splitlines()
    # Trials 0 and 2 finished; trial 3 was being written when the run was killed.
    (out / RECORDS).write_text(lines[0] + "\n" + lines[2] + "\n" + lines[3][:20])
    resumed = _campaign(out, resume=True, workers=2)
    assert _content(resumed) == _content(full)
    kept = _lines(out)
    assert kept[:2] == [json.loads(lines[0]), json.loads(lines[2])]  # untouched, not rerun
    assert sorted(r["trial"] for r in kept) == list(range(6))  # each trial once, the partial line gone
    assert _campaign(out, resume=True) == resumed  # nothing left to run


def test_resume_refuses_a_damaged_file_or_another_seed(tmp_path):
    _campaign(tmp_path, n=3)
    lines = (tmp_path / RECORDS).read_text().splitlines()
    (tmp_path / RECORDS).write_text(lines[0] + "\nnot json\n" + lines[2] + "\n")
    with pytest.raises(UserError, match="line 2 is not a trial record"):
        _campaign(tmp_path, n=3, resume=True)
    (tmp_path / RECORDS).write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError, match="seed 7, not 8"):
        _campaign(tmp_path, n=3, seed=8, resume=True, expect={"seed": 8})


def test_a_trial_that_raises_is_recorded_as_an_error_and_the_campaign_goes_on(tmp_path):
    records = _campaign(tmp_path, workers=2, fail=(2,))
    assert [r["outcome"] == "error" for r in records] == [False, False, True, False, False, False]
    assert records[2]["reason"] == "ValueError: trial 2 broke"
    log = (tmp_path / ERRORS).read_text()
    assert log.startswith("trial 2: ValueError: trial 2 broke") and "Traceback" in log and "second line" in log
    assert len(_lines(tmp_path)) == 6


def test_a_worker_that_dies_costs_only_its_trial_and_the_campaign_completes(tmp_path):
    """SIGKILL (the out-of-memory killer, a user's kill -9) and SIGSEGV (a crash in native code) of a worker
    process: the trial it ran is an error naming the signal, no finished trial is lost, the rest run."""
    records = _campaign(tmp_path, n=8, workers=2, sleep=0.2, die={2: signal.SIGKILL, 5: signal.SIGSEGV})
    assert [r["trial"] for r in records] == list(range(8))
    assert [r["trial"] for r in records if r["outcome"] == "error"] == [2, 5]
    assert "SIGKILL" in records[2]["reason"] and "SIGSEGV" in records[5]["reason"]
    assert sorted(r["trial"] for r in _lines(tmp_path)) == list(range(8))
    assert _content([r for r in records if r["outcome"] != "error"]) == _content(
        [r for r in _campaign(tmp_path / "clean", n=8) if r["trial"] not in (2, 5)])
    assert len({r["pid"] for r in records if "pid" in r}) >= 3  # fresh workers took the dead ones' places


def test_ctrl_c_keeps_the_records_and_resume_finishes(tmp_path, capsys):
    with pytest.raises(KeyboardInterrupt):
        _campaign(tmp_path, interrupt=3)  # in this process: the trial itself sees Ctrl-C
    assert [r["trial"] for r in _lines(tmp_path)] == [0, 1, 2]
    err = capsys.readouterr().err
    assert "3 of 6 trials recorded" in err and "--resume" in err
    assert [r["trial"] for r in _campaign(tmp_path, resume=True)] == list(range(6))


def test_ctrl_c_stops_a_pool_at_once(tmp_path):
    # Ctrl-C as a terminal delivers it, to Python's own handler (something the suite imports may have replaced it).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    before = set(multiprocessing.active_children())
    timer = threading.Timer(3.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    start = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            _campaign(tmp_path, n=40, workers=2, sleep=0.5)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert time.perf_counter() - start < 3.0 + 5.0  # not the 10 s the 40 trials take
    assert len(_lines(tmp_path)) < 40
    deadline = time.monotonic() + 5.0
    while set(multiprocessing.active_children()) - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not set(multiprocessing.active_children()) - before  # the workers are gone
    assert [r["trial"] for r in _campaign(tmp_path, n=40, resume=True, workers=2, sleep=0.0)] == list(range(40))


def fake_grasp_trial(spec: TrialSpec, seed: int) -> Output:
    outcome = "success" if spec.trial % 3 else "unreachable"
    return Output(TrialResult(spec, seed, outcome, arm=spec.side, perception_s=0.01, planning_s=0.2,
                              wall_time_s=1.0).record())


def test_the_report_is_rebuilt_from_the_records_of_a_finished_or_interrupted_run(tmp_path):
    design = paper_design()[:6]
    records = run_campaign(partial(fake_grasp_trial, seed=5), design, tmp_path, partial(EXPERIMENT.failed, seed=5, sensing="realistic"))
    fields, body = run_reproduce("trained-grasp", tmp_path, trials=6, seed=5, report_only=True)
    assert (fields, body) == summarise(records, tmp_path)
    assert fields["trials"] == 6 and fields["successes"] == 4 and fields["outcomes"] == {"unreachable": 2, "success": 4}
    lines = (tmp_path / RECORDS).read_text().splitlines()
    (tmp_path / RECORDS).write_text("\n".join(lines[:4]) + "\n" + lines[4][:30])  # killed during trial 4
    fields, _ = run_reproduce("trained-grasp", tmp_path, trials=6, seed=5, report_only=True)
    assert fields["trials"] == 4
    with pytest.raises(UserError, match="seed 5, not 6"):
        run_reproduce("trained-grasp", tmp_path, trials=6, seed=6, report_only=True)


def test_an_error_record_of_a_grasp_trial_reports(tmp_path):
    record = EXPERIMENT.failed(paper_design()[0], "RuntimeError: solver crashed", seed=1, sensing="ideal")
    assert record["outcome"] == "error" and record["reason"] == "RuntimeError: solver crashed"
    fields, body = summarise([record], tmp_path)
    assert fields["outcomes"] == {"error": 1} and "solver crashed" in body


@pytest.mark.parametrize("argv, expected", [
    (["reproduce", "trained-grasp", "--workers", "0"], "--workers must be at least 1"),
    (["reproduce", "trained-grasp", "--report-only"], "no records"),
])
def test_campaign_options_are_checked(tmp_path, capsys, argv, expected):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    assert expected in capsys.readouterr().err


def test_a_ray_actor_that_dies_costs_only_its_trial(tmp_path):
    ray = pytest.importorskip("ray")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    records = _campaign(tmp_path, n=5, workers=2, backend="ray", die={1: signal.SIGKILL})
    assert [r["trial"] for r in records] == list(range(5))
    assert [r["trial"] for r in records if r["outcome"] == "error"] == [1]
    assert "Ray actor" in records[1]["reason"]


def test_ray_gives_the_same_records(tmp_path):
    ray = pytest.importorskip("ray")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # Ray's workers cannot import tests/
    local = _campaign(tmp_path / "local", n=4)
    on_ray = _campaign(tmp_path / "ray", n=4, workers=2, backend="ray")
    assert _content(on_ray) == _content(local)
    assert (tmp_path / "ray" / "frames" / "trial3.png").is_file()  # files come back to the driver


def test_reproduce_all_runs_every_pipeline_and_tables_their_figures(tmp_path, monkeypatch):
    """``reproduce all`` on stand-in experiments (the real ones are each a long run of their own)."""
    from drake_grasp.commands import reproduce

    calls = []

    def fake_reproduce(name, out, *, trials, seed, resume, workers, backend, report_only, dual_arm, sensing, device):
        calls.append((name, out.name, trials, seed, sensing))
        out.mkdir(parents=True, exist_ok=True)
        fields = {"trials": 4, "successes": 3, "outcomes": {"success": 3, "dropped": 1}, "sensing": sensing}
        if name == "pose-class":
            fields.update(test1={"images": 10, "error_rate": 0.02}, test2={"images": 5, "error_rate": 0.0})
        return fields, f"{name} body"

    monkeypatch.setattr(reproduce, "run_reproduce", fake_reproduce)
    assert main(["reproduce", "all", "--trials", "4", "--seed", "9", "--out", str(tmp_path)]) == 0
    assert [c[0] for c in calls] == ["trained-grasp", "pose-class", "grasp-rectangle"]
    assert all(c[1] == c[0] and c[2] == 4 and c[3] == 9 for c in calls)
    report = json.loads((tmp_path / "report.json").read_text())
    assert [r["pipeline"] for r in report["pipelines"]] == ["trained-grasp", "pose-class", "grasp-rectangle"]
    assert json.loads((tmp_path / "pose-class" / "report.json").read_text())["command"] == "reproduce"
    table = (tmp_path / "report.md").read_text()
    assert "3/4" in table and "72/75" in table and "test I 2.00%" in table
    # A still of each robot, rendered: three panels, none of them one flat colour.
    import cv2

    assert report["robots"] == "robots.png"
    stills = cv2.imread(str(tmp_path / "robots.png"))
    assert stills.shape == (480, 3 * 640, 3)
    assert all(panel.std() > 20 for panel in np.split(stills, 3, axis=1))


def test_reproduce_all_refuses_trained_grasps_own_options(tmp_path, capsys):
    assert main(["reproduce", "all", "--presentations", "wide", "--out", str(tmp_path)]) == 2
    assert "trained-grasp's" in capsys.readouterr().err
