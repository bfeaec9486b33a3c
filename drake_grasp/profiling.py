"""Where a trial's wall time goes: a :class:`Stopwatch` the blocks that render, sense, perceive and plan add their
seconds to, handed to them at construction (one per station), read and reset by the trial runner."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

#: The parts of a trial's wall time (``profile_s`` in every trial record; they sum to ``wall_time_s``):
#: ``physics`` the simulator's own time (the plant's step and every block evaluated each step) less the parts
#: below; ``render`` the cameras' images; ``sensing`` the realistic sensor models on them; ``perception`` the
#: estimators; ``planning`` grasp transform, IK and trajectory optimisation; ``other`` the rest (building and
#: presenting the scene, scoring, files).
PARTS = ("physics", "render", "sensing", "perception", "planning", "other")
MEASURED = ("render", "sensing", "perception", "planning")  # what the blocks add; physics and other are derived


class Stopwatch:
    """Wall seconds per measured part, added by :meth:`measure` blocks; :meth:`reset` per trial."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = dict.fromkeys(MEASURED, 0.0)

    def reset(self) -> None:
        self.seconds = dict.fromkeys(MEASURED, 0.0)

    @contextmanager
    def measure(self, part: str) -> Iterator[None]:
        """Add the wall time of the ``with`` block to ``part``; a part measured inside another's block (a render
        pulled by the sensor model) is taken out of the outer one, so no second is counted twice."""
        if part not in self.seconds:
            raise ValueError(f"unknown part '{part}' (known: {', '.join(MEASURED)})")
        before = sum(self.seconds.values())
        start = time.perf_counter()
        try:
            yield
        finally:
            inner = sum(self.seconds.values()) - before
            self.seconds[part] += time.perf_counter() - start - inner


def profile(measured: dict[str, float], simulated_s: float, wall_s: float) -> dict[str, float]:
    """The six parts of a trial's ``wall_s`` from the ``measured`` parts and the wall time spent simulating
    (``simulated_s``, which holds them): physics the simulation's rest, other the trial's rest."""
    inside = sum(measured.values())
    parts = {"physics": max(0.0, simulated_s - inside), **measured}
    parts["other"] = max(0.0, wall_s - sum(parts.values()))
    return {part: round(parts[part], 4) for part in PARTS}
