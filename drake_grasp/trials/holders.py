"""The holders of presented objects (a tripod's clamp, a person's hand): what became of each hold's hand-over."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class HandOver:
    """What became of one held object's hold: when its holder let go (None: never; a holder lets go once the
    gripper holds the object) and, for a holder that gives way (a person's hand), the push (N) that made it
    let go before the gripper had closed (None: it was not pushed out)."""

    released: float | None = None
    pushed: float | None = None

    def failure(self) -> str | None:
        """Why the hand-over failed, if it did."""
        if self.pushed is not None:
            return f"the gripper pushed the object out of its holder ({self.pushed:.0f} N at {self.released:.2f} s)"
        if self.released is None:
            return "the holder never let go: the gripper never held the object"
        return None
