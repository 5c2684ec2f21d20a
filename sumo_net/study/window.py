"""The measurement window of a run and the level of service of a delay."""

from __future__ import annotations

import math
from dataclasses import dataclass

#: HCM level of service by control delay (s/veh): the upper bound of each letter.
LOS_BOUNDS = (("A", 10.0), ("B", 15.0), ("C", 25.0), ("D", 35.0), ("E", 50.0))


def level_of_service(delay: float) -> str:
    """HCM level of service of a control delay (s/veh): A <= 10, B <= 15,
    C <= 25, D <= 35, E <= 50, F above; "" when the delay is unknown."""
    if not math.isfinite(delay):
        return ""
    return next((letter for letter, hi in LOS_BOUNDS if delay <= hi), "F")


@dataclass(frozen=True)
class Window:
    """The measurement window (``start``, ``end``] in s of run time; a window
    that starts at 0 includes 0 (a one-shot experiment's whole run)."""

    start: float
    end: float

    @property
    def duration(self) -> float:
        return self.end - self.start

    def holds(self, t: float) -> bool:
        return (self.start < t or t == self.start == 0.0) and t <= self.end
