"""trained-grasp beyond the paper's presentations: ``reproduce trained-grasp --presentations wide``.

The paper's experimenters presented each object so that its taught grasp came from the robot's side. The wide
design presents the same objects, from the same holders, anywhere in the workspace in front of the PR2 and at
any tilt (:func:`~drake_grasp.pipelines.trained_grasp.trial.sample_wide_pose`), and counts what happens: trials
neither arm can reach, trials the other arm took over (the object was seen on one side, the other side's arm
grasped), and failures. A heat map shows success over the workspace, and the paper's claim (section V:
"when the object is pointing inward or back in x-axis in the robot reference frame, it is not possible for
the end-effector to make a top grasp") is checked by binning the top-grasp trials by where the object's
x-axis points.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from drake_grasp.campaigns.report import markdown_table
from drake_grasp.pipelines.trained_grasp.trial import WIDE_REGION, TrialSpec
from drake_grasp.visualization.plots import success_map

FIRST_TRIAL = 1000  # wide trials are numbered from here, apart from the paper's (one --out may hold both)
# Per holder: (object, grasp, trials); books alternate between the sticker and the cartoon book. Top grasps
# weigh most: the paper's claim is about them.
_DESIGN = [("wrench", "top", 10), ("screwdriver", "top", 10), ("wrench", "side", 8), ("books", "side", 4)]
HOLDERS = ("tripod", "hand")
# Outcomes that say nothing of reach: the object was not seen or the trial did not run.
NO_REACH_OUTCOMES = ("no_detection", "not_recognised", "error", "no_taught_grasp")
HEADINGS = ("forward", "outward", "inward", "back", "vertical")  # where the object's x-axis points
CLAIM = ("objects pointing inward or back in x (robot frame) cannot be grasped from the top by a 7-DOF arm "
         "(paper, section V)")
MAP = "wide_success.png"


def wide_design(trials: int | None = None) -> list[TrialSpec]:
    """The wide design: 32 trials per holder, the holders alternating and each holder's rows spread evenly,
    so any prefix (``trials``) samples every row; numbered from FIRST_TRIAL."""
    per_holder = sorted(((obj, grasp, i, (i + 0.5) / n) for obj, grasp, n in _DESIGN for i in range(n)),
                        key=lambda e: e[3])
    specs = []
    for obj, grasp, i, _ in per_holder:
        for holder in HOLDERS:
            name = ("sticker_book" if i % 2 == 0 else "cartoon_book") if obj == "books" else obj
            specs.append(TrialSpec(FIRST_TRIAL + len(specs), name, grasp, holder, "any", presentation="wide"))
    return specs[:trials]


def heading(record: dict[str, Any]) -> str:
    """Where the presented object's x-axis points, seen from the arm on its side: "vertical" (within 45 deg
    of up or down), else by its horizontal direction: "forward" (away from the robot, within 45 deg),
    "outward" (away from the robot's midline), "inward" (towards it) or "back" (towards the robot)."""
    x_axis = np.asarray(record["x_axis_W"], dtype=float)
    if abs(x_axis[2]) > np.cos(np.radians(45.0)):
        return "vertical"
    outward = -x_axis[1] if record["side"] == "right" else x_axis[1]
    angle = np.degrees(np.arctan2(outward, x_axis[0]))
    if abs(angle) <= 45.0:
        return "forward"
    if abs(angle) > 135.0:
        return "back"
    return "outward" if angle > 0 else "inward"


def reached(record: dict[str, Any]) -> bool:
    """Whether IK reached the grasp with an arm (an ``unreachable`` record with an arm reached it: its straight
    approach or lift did not plan)."""
    return record["outcome"] != "unreachable" or record["arm"] is not None


def _counts(records: list[dict[str, Any]]) -> dict[str, int]:
    """Trials; those that say something of reach (the object seen); of them, those an arm's IK reached;
    successes."""
    known = [r for r in records if r["outcome"] not in NO_REACH_OUTCOMES]
    return {"trials": len(records), "reach_known": len(known), "reachable": sum(reached(r) for r in known),
            "successes": sum(r["outcome"] == "success" for r in records)}


def _fraction(counts: dict[str, int], part: str, whole: str) -> float | None:
    return round(counts[part] / counts[whole], 3) if counts[whole] else None


def claim_verdict(inward_or_back: dict[str, int], forward_or_outward: dict[str, int], minimum: int = 4) -> str:
    """The paper's claim (no top grasp is possible) against the data, over the trials whose object was seen:
    "supported" if at most a quarter of the inward-or-back top grasps were made (successes) and the
    forward-or-outward ones at least twice as often, "not supported" if they were made at least three
    quarters as often as the forward-or-outward ones, else "partly supported" (harder, not impossible); "too
    few trials" below ``minimum`` such trials in either group. Whether IK reached them is reported beside."""
    if inward_or_back["reach_known"] < minimum or forward_or_outward["reach_known"] < minimum:
        return "too few trials"
    bad = inward_or_back["successes"] / inward_or_back["reach_known"]
    good = forward_or_outward["successes"] / forward_or_outward["reach_known"]
    if bad <= 0.25 and good >= 2.0 * bad:
        return "supported"
    if bad >= 0.75 * good:
        return "not supported"
    return "partly supported"


def wide_fields(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """The wide design's report fields from its records; draws the heat map ``out/wide_success.png``."""
    other_arm = [r for r in records if r["arm"] is not None and r["arm"] != r["side"]]
    top = [r for r in records if r["grasp"] == "top" and r.get("x_axis_W") is not None]
    by_heading = {h: _counts([r for r in top if heading(r) == h]) for h in HEADINGS}
    inward_or_back = _counts([r for r in top if heading(r) in ("inward", "back")])
    forward_or_outward = _counts([r for r in top if heading(r) in ("forward", "outward")])
    placed = [r for r in records if r.get("p_WO") is not None]
    success_map(out / MAP, np.array([r["p_WO"] for r in placed]), np.array([r["outcome"] == "success" for r in placed]),
                WIDE_REGION, cell=0.2)
    return {
        "trials": len(records),
        "successes": sum(r["outcome"] == "success" for r in records),
        "outcomes": dict(Counter(r["outcome"] for r in records)),
        "unreachable_both_arms": sum(not reached(r) for r in records),
        "other_arm": {"trials": len(other_arm), "successes": sum(r["outcome"] == "success" for r in other_arm)},
        "failures": sum(r["outcome"] != "success" and reached(r) for r in records),  # besides the unreachable
        "top_grasp_by_heading": by_heading,
        "claim": {"statement": CLAIM, "inward_or_back": inward_or_back, "forward_or_outward": forward_or_outward,
                  "verdict": claim_verdict(inward_or_back, forward_or_outward)},
        "map": MAP,
    }


def wide_section(records: list[dict[str, Any]], fields: dict[str, Any]) -> str:
    """The wide design's part of report.md."""
    keys = sorted({(r["object"], r["grasp"], r["holder"]) for r in records})
    rows = []
    for key in keys:
        rs = [r for r in records if (r["object"], r["grasp"], r["holder"]) == key]
        rows.append([*key, len(rs), sum(r["outcome"] == "success" for r in rs),
                     sum(not reached(r) for r in rs), sum(r["arm"] is not None and r["arm"] != r["side"] for r in rs),
                     sum(r["outcome"] != "success" and reached(r) for r in rs)])
    headings = markdown_table(
        ["x-axis points", "top-grasp trials", "object seen", "an arm reached", "successes"],
        [[h, c["trials"], c["reach_known"], c["reachable"], c["successes"]]
         for h, c in fields["top_grasp_by_heading"].items()])
    claim = fields["claim"]
    bad, good = claim["inward_or_back"], claim["forward_or_outward"]
    return (f"\nWide presentations (beyond the paper: anywhere in front of the robot, any tilt): "
            f"**{fields['successes']}/{fields['trials']}**; outcomes {fields['outcomes']}; neither arm's IK "
            f"reached the grasp in {fields['unreachable_both_arms']}; the other arm took over in {fields['other_arm']['trials']} "
            f"({fields['other_arm']['successes']} successes).\n\n"
            + markdown_table(["object", "grasp", "holder", "trials", "successes", "neither arm reached",
                              "other arm", "other failures"], rows)
            + f"\nTop grasps by where the object's x-axis points (seen from the arm on its side):\n\n{headings}"
            + f"\nThe paper's claim, {claim['statement']}: **{claim['verdict']}**. Inward or back: an arm reached "
              f"{bad['reachable']}/{bad['reach_known']}, grasped {bad['successes']}/{bad['reach_known']} "
              f"({_fraction(bad, 'successes', 'reach_known')}); forward or outward: reached "
              f"{good['reachable']}/{good['reach_known']}, grasped {good['successes']}/{good['reach_known']} "
              f"({_fraction(good, 'successes', 'reach_known')}) (trials whose object was seen). Heat map: "
              f"`{fields['map']}`.\n")
