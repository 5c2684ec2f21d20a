"""Bounded acceleration and braking: the last command filter.

Braid cars are driven exactly (SUMO's speed mode 32: no limits), so without
this filter a command takes effect at once: from 13.9 m/s to 6.9 m/s in one
0.1 s step, or to 0 when the order of passage or the following cap says stop
(the paper's model, kept for C1-C5). A car cannot do that, and the cars behind
it do not expect it: SUMO's drivers and our following cap both allow for a
leader braking at 4.5 m/s^2, and on a town network a car that stopped at once
from 9 m/s was run into (EXPERIMENTS.md, "C9").

This filter makes the command one the car can realise from its speed now:
never more than ``accel_limit * dt`` above it, never more than
``brake_limit * dt`` below it. The other filters plan with gentler rates (the
order at 3 m/s^2, the following cap at 4.5 m/s^2 one step ahead), so the
limit binds only when something surprises them; then the car brakes as hard as
it can, and a collision it cannot avoid is counted, as it would be on a road.

Units: m/s, m/s^2, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import BraidConfig
from .decision import Decision
from .observation import Observation


@dataclass(frozen=True)
class Dynamics:
    """accel_limit: m/s^2, the most a car speeds up (SUMO's default passenger
        car: 2.6).
    brake_limit: m/s^2, the most a car brakes (SUMO's default emergency
        deceleration: 9).
    """

    accel_limit: float = 2.6
    brake_limit: float = 9.0

    def __post_init__(self) -> None:
        for name in ("accel_limit", "brake_limit"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"Dynamics: {name} must be a finite number of m/s^2 > 0")

    def build(self, config: BraidConfig) -> _DynamicsFilter:
        return _DynamicsFilter(self.accel_limit, self.brake_limit)


class _DynamicsFilter:
    def __init__(self, accel: float, brake: float) -> None:
        self.accel = accel
        self.brake = brake

    def __call__(self, obs: Observation, u: float, last: Decision | None) -> float:
        v = float(obs.speed[obs.ego])
        dt = obs.step_length
        return min(max(u, v - self.brake * dt, 0.0), v + self.accel * dt)
