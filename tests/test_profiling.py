"""Where a trial's wall time goes: the stopwatch the blocks share and the six parts of a record's profile_s."""

import time

import pytest

from drake_grasp.profiling import MEASURED, PARTS, Stopwatch, profile


def test_a_part_measured_inside_another_is_not_counted_twice():
    stopwatch = Stopwatch()
    with stopwatch.measure("sensing"):
        time.sleep(0.02)
        with stopwatch.measure("render"):  # a render the sensor model's input pulls
            time.sleep(0.03)
    assert stopwatch.seconds["render"] == pytest.approx(0.03, abs=0.015)
    assert stopwatch.seconds["sensing"] == pytest.approx(0.02, abs=0.015)
    stopwatch.reset()
    assert stopwatch.seconds == dict.fromkeys(MEASURED, 0.0)
    with pytest.raises(ValueError, match="unknown part"):
        with stopwatch.measure("physics"):
            pass


def test_the_six_parts_sum_to_the_wall_time():
    parts = profile({"render": 0.5, "sensing": 0.25, "perception": 0.125, "planning": 0.0625}, simulated_s=2.0,
                    wall_s=2.5)
    assert tuple(parts) == PARTS
    assert parts["physics"] == pytest.approx(2.0 - 0.9375) and parts["other"] == pytest.approx(0.5)
    assert sum(parts.values()) == pytest.approx(2.5)


def test_bench_trials_prints_where_each_pipelines_trials_spend_their_time(tmp_path, monkeypatch):
    """``bench --suite trials`` (one pipeline here, to keep the suite short): the medians of the records' profile."""
    from drake_grasp.commands import bench

    monkeypatch.setattr(bench, "names", lambda with_experiment=False: ["grasp-rectangle"])
    fields, body = bench.run_bench("trials", campaign_trials=1, out=tmp_path)
    row = fields["trials"][0]
    assert row["pipeline"] == "grasp-rectangle" and row["trials"] == 1 and set(row["profile_s"]) == set(PARTS)
    assert sum(row["profile_s"].values()) == pytest.approx(row["wall_s"], abs=0.01)
    assert row["sim_s"] > 1.0 and row["wall_over_physics"] >= 1.0
    assert "grasp-rectangle" in body and "physics" in body
