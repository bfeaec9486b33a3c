"""Taught-grasp files: the relative grasp X_OG (paper eq. 3) of one object, grasp type and arm, as YAML.

A file (version 1) reads::

    schema: drake_grasp/taught_grasp
    version: 1
    object: wrench
    grasp: top                  # top | side
    arm: right                  # right | left
    vision_method: color-markers  # color-markers | homography
    taught_at: '2025-01-31T12:00:00+00:00'  # ISO-8601, UTC
    robot: pr2                  # optional
    scenario: ''                # optional
    note: ''                    # optional
    X_OG:                       # the gripper G in the object O: matrix, or xyz (m) + rpy_deg, or all three
      xyz: [0.0, 0.0, 0.1]
      rpy_deg: [0.0, 90.0, 0.0]
      matrix: [[...], [...], [...], [0.0, 0.0, 0.0, 1.0]]

``matrix`` wins when present; ``xyz``/``rpy_deg`` beside it must agree with it within 1e-6 (m, rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydrake.math import RigidTransform, RollPitchYaw

from drake_grasp.catalogue import ARMS, perception_methods
from drake_grasp.errors import UserError
from drake_grasp.grasping.transforms import from_homogeneous, homogeneous
from drake_grasp.io import atomic_write_text
from drake_grasp.poses import pose_error

SCHEMA = "drake_grasp/taught_grasp"
VERSION = 1
GRASPS = ("top", "side")
VISION_METHODS = tuple(perception_methods())
AGREEMENT_TOLERANCE = 1e-6
"""How far (m, rad) ``X_OG.xyz``/``rpy_deg`` may be from ``X_OG.matrix``."""

_HEADER = (
    "# Taught grasp: X_OG is the gripper's tool frame G in the object frame O (paper eq. 3).\n"
    "# To edit the pose by hand, change xyz/rpy_deg and delete matrix (or change matrix and delete the others).\n"
)
_ENUMS = {"grasp": GRASPS, "arm": ARMS, "vision_method": VISION_METHODS}
_TEXT_FIELDS = ("object", "grasp", "arm", "vision_method", "taught_at")
_REQUIRED = _TEXT_FIELDS + ("X_OG",)
_OPTIONAL = ("robot", "scenario", "note")
_POSE_KEYS = ("xyz", "rpy_deg", "matrix")


@dataclass
class TaughtGrasp:
    """One taught grasp: the gripper pose X_OG relative to the object, and where it came from."""

    object: str
    grasp: str  # "top" | "side"
    arm: str  # "right" | "left"
    X_OG: RigidTransform
    vision_method: str  # "color-markers" | "homography"
    taught_at: str  # ISO-8601, UTC
    robot: str = "pr2"
    scenario: str = ""
    note: str = ""


def default_grasp_path(folder: str | Path, object: str, grasp: str, arm: str) -> Path:
    """Where the grasp of ``object`` of type ``grasp`` by ``arm`` lives in ``folder``."""
    return Path(folder) / f"{object}_{grasp}_{arm}.yaml"


def save_taught_grasp(grasp: TaughtGrasp, path: str | Path) -> Path:
    """Write ``grasp`` atomically; the file loads back to exactly the same values."""
    X_OG = grasp.X_OG
    pose = {
        "xyz": X_OG.translation().tolist(),
        "rpy_deg": np.degrees(RollPitchYaw(X_OG.rotation()).vector()).tolist(),
        "matrix": homogeneous(X_OG).tolist(),
    }
    data = {"schema": SCHEMA, "version": VERSION}
    data |= {key: getattr(grasp, key) for key in _TEXT_FIELDS + _OPTIONAL}
    data["X_OG"] = pose
    _parse(data, str(path))  # refuse to write a file that would not load
    return atomic_write_text(Path(path), _HEADER + yaml.safe_dump(data, sort_keys=False, default_flow_style=None))


def load_taught_grasp(path: str | Path) -> TaughtGrasp:
    """Read and validate a taught-grasp file; every fault is a one-line :class:`UserError` naming the field."""
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as e:
        reason = e.strerror if isinstance(e, OSError) else "not UTF-8 text"
        raise UserError(f"{path}: cannot read taught grasp ({reason})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise UserError(f"{path}: malformed YAML{where}: {problem}") from None
    return _parse(data, str(path))


def load_taught_grasps(folder: str | Path) -> dict[tuple[str, str, str], TaughtGrasp]:
    """Every ``*.yaml`` taught grasp in ``folder``, keyed by (object, grasp, arm)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"{folder}: no such folder of taught grasps")
    grasps: dict[tuple[str, str, str], TaughtGrasp] = {}
    sources: dict[tuple[str, str, str], Path] = {}
    for path in sorted(folder.glob("*.yaml")):
        grasp = load_taught_grasp(path)
        key = (grasp.object, grasp.grasp, grasp.arm)
        if key in grasps:
            raise UserError(f"{path}: {grasp.grasp} grasp of '{grasp.object}' by the {grasp.arm} arm "
                            f"is already taught in {sources[key]}")
        grasps[key], sources[key] = grasp, path
    return grasps


def _parse(data: Any, source: str) -> TaughtGrasp:
    if not isinstance(data, dict):
        raise UserError(f"{source}: a taught grasp must be a YAML mapping (got {type(data).__name__})")
    for key, expected in (("schema", SCHEMA), ("version", VERSION)):
        if key not in data:
            raise UserError(f"{source}: missing field '{key}' (expected {expected!r})")
        if data[key] != expected or type(data[key]) is not type(expected):
            raise UserError(f"{source}: field '{key}': must be {expected!r} (got {data[key]!r})")
    for key in data:
        if key not in ("schema", "version") + _REQUIRED + _OPTIONAL:
            raise UserError(f"{source}: unknown field '{key}'")
    for key in _REQUIRED:
        if key not in data:
            raise UserError(f"{source}: missing field '{key}'")
    values = {key: _string(data, key, source) for key in _TEXT_FIELDS + _OPTIONAL if key in data}
    if not values["object"]:
        raise UserError(f"{source}: field 'object': must not be empty")
    for key, allowed in _ENUMS.items():
        if values[key] not in allowed:
            choices = " or ".join(repr(a) for a in allowed)
            raise UserError(f"{source}: field '{key}': must be {choices} (got {values[key]!r})")
    try:
        taught_at = datetime.fromisoformat(values["taught_at"])
    except ValueError:
        taught_at = None
    if taught_at is None or taught_at.utcoffset() != timedelta(0):
        raise UserError(f"{source}: field 'taught_at': must be an ISO-8601 UTC time such as "
                        f"'2025-01-31T12:00:00+00:00' (got {values['taught_at']!r})")
    return TaughtGrasp(X_OG=_pose(data["X_OG"], source), **values)


def _string(data: dict, key: str, source: str) -> str:
    value = data[key]
    if key == "taught_at" and isinstance(value, datetime):  # an unquoted timestamp, parsed by YAML
        value = value.isoformat()
    if not isinstance(value, str):
        raise UserError(f"{source}: field '{key}': must be a string (got {type(value).__name__} {value!r})")
    return value


def _pose(value: Any, source: str) -> RigidTransform:
    if not isinstance(value, dict):
        raise UserError(f"{source}: field 'X_OG': must be a mapping of xyz, rpy_deg and/or matrix "
                        f"(got {type(value).__name__})")
    for key in value:
        if key not in _POSE_KEYS:
            raise UserError(f"{source}: unknown field 'X_OG.{key}'")
    if ("xyz" in value) != ("rpy_deg" in value):
        given, absent = ("xyz", "rpy_deg") if "xyz" in value else ("rpy_deg", "xyz")
        raise UserError(f"{source}: field 'X_OG.{absent}': missing ('{given}' needs it)")
    if not value:
        raise UserError(f"{source}: field 'X_OG': needs 'matrix' or 'xyz' and 'rpy_deg'")
    X_rpy = None
    if "xyz" in value:
        xyz = _numbers(value["xyz"], (3,), "X_OG.xyz", source)
        rpy_deg = _numbers(value["rpy_deg"], (3,), "X_OG.rpy_deg", source)
        X_rpy = RigidTransform(RollPitchYaw(np.radians(rpy_deg)), xyz)
    if "matrix" not in value:
        return X_rpy
    try:
        X_OG = from_homogeneous(_numbers(value["matrix"], (4, 4), "X_OG.matrix", source))
    except ValueError as e:
        raise UserError(f"{source}: field 'X_OG.matrix': {e}") from None
    if X_rpy is not None:
        distance, angle = pose_error(X_OG, X_rpy)
        if max(distance, angle) > AGREEMENT_TOLERANCE:
            raise UserError(f"{source}: field 'X_OG': xyz/rpy_deg disagree with matrix by {distance:.3g} m and "
                            f"{np.degrees(angle):.3g} deg (edit one, delete the other)")
    return X_OG


def _numbers(value: Any, shape: tuple[int, ...], field: str, source: str) -> np.ndarray:
    def fits(v: Any, shape: tuple[int, ...]) -> bool:
        if not shape:
            return isinstance(v, (int, float)) and not isinstance(v, bool)
        return isinstance(v, list) and len(v) == shape[0] and all(fits(x, shape[1:]) for x in v)

    if not fits(value, shape):
        what = "a list of " + "".join(f"{n} lists of " for n in shape[:-1]) + f"{shape[-1]} numbers"
        raise UserError(f"{source}: field '{field}': must be {what} (got {value!r})")
    array = np.array(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise UserError(f"{source}: field '{field}': must be finite numbers (got {value!r})")
    return array
