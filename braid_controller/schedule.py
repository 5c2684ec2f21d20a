"""When a vehicle decides, and when it keeps its command.

The paper decides every step before the junction and holds the speed a vehicle
entered the junction with while it is in it (the execution zone). A
:class:`Schedule` is that rule with its parameters; :class:`Clock` is one
vehicle's count of the calls it could have decided on.
"""

from __future__ import annotations

from dataclasses import dataclass

from .observation import EXECUTION, Observation


@dataclass(frozen=True)
class Schedule:
    """decide_in_box: keep deciding in the execution zone (the paper holds the
        entry speed there; C6 decides, so a car may still brake inside the
        junction).
    decision_period: decide every this many calls (simulation steps), holding
        the speed in between (1: every 0.1 s step, the prototype's choice).
    """

    decide_in_box: bool = False
    decision_period: int = 1

    def __post_init__(self) -> None:
        if not (isinstance(self.decision_period, int) and self.decision_period >= 1):
            raise ValueError("Schedule: decision_period must be an integer >= 1 (steps)")

    def holds(self, obs: Observation) -> bool:
        """Whether the ego keeps the speed it entered the junction with."""
        return obs.zone[obs.ego] >= EXECUTION and not self.decide_in_box

    def clock(self) -> Clock:
        """A new vehicle's clock."""
        return Clock(self.decision_period)


class Clock:
    """One vehicle's decision clock: every ``period``-th call is due, the first
    one included."""

    def __init__(self, period: int) -> None:
        self.period = period
        self.calls = 0

    def due(self) -> bool:
        """Count a call; whether the vehicle decides on it."""
        self.calls += 1
        return (self.calls - 1) % self.period == 0
