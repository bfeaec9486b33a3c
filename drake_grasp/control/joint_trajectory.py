"""A planned joint trajectory as time-stamped joint angles, and its JSON file (``drake-grasp stream --trajectory``).

The file is one JSON object::

    {"joints": ["base_yaw_joint", "shoulder_joint", ...],   # names, one per column
     "times": [0.0, 0.5, 1.2, ...],                          # s, strictly increasing
     "positions": [[0.0, -0.3, ...], [0.1, -0.2, ...], ...]} # rad, one row per time, one angle per joint

Between two rows the angles are interpolated linearly (:meth:`JointTrajectory.sample`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.trajectories import Trajectory

from drake_grasp.errors import UserError
from drake_grasp.io import write_json

FIELDS = ("joints", "times", "positions")


@dataclass(frozen=True)
class JointTrajectory:
    """``positions[k]`` (rad, one column per joint of ``joints``) at ``times[k]`` (s, strictly increasing)."""

    joints: tuple[str, ...]
    times: np.ndarray  # (K,)
    positions: np.ndarray  # (K, len(joints))

    def __post_init__(self) -> None:
        times, positions = np.asarray(self.times, dtype=float), np.asarray(self.positions, dtype=float)
        if times.ndim != 1 or len(times) == 0:
            raise ValueError("times must be a non-empty 1-D sequence")
        if np.any(np.diff(times) <= 0):
            raise ValueError("times must be strictly increasing")
        if len(set(self.joints)) != len(self.joints):
            raise ValueError(f"a joint appears twice in {list(self.joints)}")
        if positions.shape != (len(times), len(self.joints)):
            raise ValueError(f"positions must be {len(times)} x {len(self.joints)}, got {positions.shape}")
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", positions)

    @classmethod
    def from_drake(cls, trajectory: Trajectory, joints: Sequence[str], rate_hz: float) -> JointTrajectory:
        """Sample a Drake trajectory of the joints' angles (``rows() == len(joints)``) at ``rate_hz``."""
        if trajectory.rows() != len(joints) or trajectory.cols() != 1:
            raise ValueError(f"a {trajectory.rows()}x{trajectory.cols()} trajectory for {len(joints)} joints")
        times = _sample_times(trajectory.start_time(), trajectory.end_time(), rate_hz)
        return cls(tuple(joints), times, np.array([trajectory.value(t).ravel() for t in times]))

    def reordered(self, joints: Sequence[str]) -> JointTrajectory:
        """The same trajectory with its columns in the order of ``joints`` (the same set of names)."""
        missing = [j for j in joints if j not in self.joints]
        unknown = [j for j in self.joints if j not in joints]
        if missing or unknown:
            found = [f"missing {missing}"] * bool(missing) + [f"unknown {unknown}"] * bool(unknown)
            raise ValueError(f"{'; '.join(found)} (expected {list(joints)})")
        columns = [self.joints.index(j) for j in joints]
        return JointTrajectory(tuple(joints), self.times, self.positions[:, columns])

    def sample(self, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
        """``(times, positions)`` every ``1 / rate_hz`` s from the first time to the last (included),
        the angles interpolated linearly between rows."""
        times = _sample_times(self.times[0], self.times[-1], rate_hz)
        positions = np.column_stack([np.interp(times, self.times, column) for column in self.positions.T])
        return times, positions.reshape(len(times), len(self.joints))


def _sample_times(start: float, end: float, rate_hz: float) -> np.ndarray:
    if not rate_hz > 0:
        raise ValueError(f"rate must be positive, got {rate_hz}")
    count = math.floor((end - start) * rate_hz + 1e-9) + 1
    times = start + np.arange(count) / rate_hz
    return times if times[-1] >= end - 1e-9 else np.append(times, end)


def save_trajectory(path: Path, trajectory: JointTrajectory) -> Path:
    """Write ``trajectory`` as the JSON file of this module's docstring (atomically)."""
    return write_json(Path(path), {"joints": list(trajectory.joints), "times": trajectory.times.tolist(),
                                   "positions": trajectory.positions.tolist()})


def load_trajectory(path: Path) -> JointTrajectory:
    """Read a trajectory file; a missing file, malformed JSON or a bad field is a :class:`UserError` naming it."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"{path}: no such trajectory file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise UserError(f"{path}: cannot read the trajectory file ({e})") from None
    except json.JSONDecodeError as e:
        raise UserError(f"{path}: not valid JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a JSON object with the fields {', '.join(FIELDS)}")
    for name in FIELDS:
        if name not in data:
            raise UserError(f"{path}: missing field '{name}'")
    joints, times, positions = data["joints"], data["times"], data["positions"]
    if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
        raise UserError(f"{path}: joints: expected a non-empty list of joint names, got {joints!r}")
    if len(set(joints)) != len(joints):
        raise UserError(f"{path}: joints: a name appears twice in {joints}")
    if not isinstance(times, list) or not times:
        raise UserError(f"{path}: times: expected a non-empty list of seconds, got {times!r}")
    for k, t in enumerate(times):
        _number(path, f"times[{k}]", t)
        if k and t <= times[k - 1]:
            raise UserError(f"{path}: times[{k}] = {t} does not follow times[{k - 1}] = {times[k - 1]} "
                            "(times must increase)")
    if not isinstance(positions, list) or len(positions) != len(times):
        count = len(positions) if isinstance(positions, list) else type(positions).__name__
        raise UserError(f"{path}: positions: expected {len(times)} rows (one per time), got {count}")
    for k, row in enumerate(positions):
        if not isinstance(row, list) or len(row) != len(joints):
            raise UserError(f"{path}: positions[{k}]: expected {len(joints)} angles (one per joint), got {row!r}")
        for j, angle in enumerate(row):
            _number(path, f"positions[{k}][{j}]", angle)
    return JointTrajectory(tuple(joints), np.array(times, dtype=float), np.array(positions, dtype=float))


def _number(path: Path, field: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UserError(f"{path}: {field} = {value!r} is not a finite number")
