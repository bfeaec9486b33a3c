"""The one report writer: ``report.json`` (machine-read fields) and ``report.md`` (for people)."""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from drake_grasp import __version__
from drake_grasp.io import atomic_write_text, write_json
from drake_grasp.profiling import PARTS


def write_report(out: Path, command: str, seed: int | None, started: float, fields: dict[str, Any],
                 markdown: str) -> dict[str, Any]:
    """Write ``out/report.json`` with the fields every report carries plus ``fields``, and
    ``out/report.md`` with a header and ``markdown``. ``started`` is a ``time.perf_counter()`` value."""
    report = {"command": command, "seed": seed, "version": __version__,
              "wall_time_s": round(time.perf_counter() - started, 3), **fields}
    write_json(out / "report.json", report)
    header = (f"# drake-grasp {command}\n\n"
              f"version {__version__}, seed {seed}, wall time {report['wall_time_s']:.1f} s\n\n")
    atomic_write_text(out / "report.md", header + markdown.rstrip() + "\n")
    return report


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    def cell(value: Any) -> str:
        return f"{value:.6g}" if isinstance(value, float) else str(value)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def median(values: list[float | None]) -> float | None:
    """The median of the values that are not None (None when there are none), rounded for a report."""
    values = [v for v in values if v is not None]
    return round(float(np.median(values)), 4) if values else None


def percentile(values: list[float | None], q: float) -> float | None:
    """The ``q``-th percentile of the values that are not None (None when there are none), rounded."""
    values = [v for v in values if v is not None]
    return round(float(np.percentile(values, q)), 4) if values else None


def timing_fields(records: list[dict[str, Any]]) -> dict[str, float | None]:
    """A grasp campaign's ``timing_s``: the trials' perception, planning, wall-time and simulated-time medians (s)."""
    return {"perception_median": median([r["perception_s"] for r in records]),
            "planning_median": median([r["planning_s"] for r in records]),
            "trial_wall_median": median([r["wall_time_s"] for r in records]),
            "sim_time_median": median([r.get("sim_time_s") for r in records])}


def estimate_error_fields(records: list[dict[str, Any]]) -> dict[str, Any]:
    """A grasp campaign's ``estimate_error``: its trials' own perception error against the truth (the records'
    ``estimate_error_mm`` and ``estimate_error_deg``), median and p95, over the trials that have one."""
    detected = [r for r in records if r.get("estimate_error_mm") is not None]
    millimetres, degrees = [r["estimate_error_mm"] for r in detected], [r.get("estimate_error_deg") for r in detected]
    return {"trials": len(detected), "translation_mm_median": median(millimetres),
            "translation_mm_p95": percentile(millimetres, 95), "rotation_deg_median": median(degrees),
            "rotation_deg_p95": percentile(degrees, 95)}


def experiment_fields(pipeline: str, records: list[dict[str, Any]], rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The fields every grasp experiment's report.json carries (``shared/CONTRACT.md``), from its records: the
    pipeline, the sensing, trials, successes, the table's ``rows``, outcome counts, timing medians and the
    perception error against the truth."""
    return {
        "pipeline": pipeline,
        "sensing": ", ".join(sorted({r.get("sensing", "realistic") for r in records})),
        "trials": len(records), "successes": sum(r["outcome"] == "success" for r in records), "rows": rows,
        "outcomes": dict(Counter(r["outcome"] for r in records)),
        "timing_s": timing_fields(records),
        "profile_s": profile_fields(records),
        "estimate_error": estimate_error_fields(records),
    }


def profile_fields(records: list[dict[str, Any]]) -> dict[str, float | None]:
    """The median over the trials of each part of their records' ``profile_s`` (where the wall time went)."""
    return {part: median([r["profile_s"][part] for r in records if r.get("profile_s")]) for part in PARTS}


def timing_sentence(timing: dict[str, Any]) -> str:
    """report.md's sentence of an experiment's ``timing_s`` medians."""
    return (f"Perception median {timing['perception_median']} s, planning median {timing['planning_median']} s, "
            f"trial wall time median {timing['trial_wall_median']} s.\n\n")


def failures_section(failures: list[str]) -> str:
    """report.md's list of the failed trials (one line each), or that there were none."""
    return "Failures:\n\n" + "\n".join(f"- {f}" for f in failures) + "\n" if failures else "No failures.\n"


def report_tail(timing: dict[str, Any], failures: list[str], chart: str = "successes.png") -> str:
    """The end of a grasp experiment's report.md: its timings, its failures, where its records and chart are."""
    return timing_sentence(timing) + failures_section(failures) + f"\nRecords: `trials.jsonl`; chart: `{chart}`.\n"
