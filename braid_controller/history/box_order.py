"""Who passes first inside the junction box: a command filter of C7 (history;
the order of passage, ``pass_order.py``, replaced it from C8 on).

Two cars in the box whose paths cross used to find out only when one's body was
already on the other's path (the following cap, ``following.py``). Two opposing
left-turners that entered in the same step then stopped nose to nose a metre
before the crossing, each with the other's front on its path, for good
(EXPERIMENTS.md, "C7"). This filter orders them before they get there. For two paths
that cross (their centre lines come within ``crossings.TOUCH`` m), each path's **band**
is the stretch around the crossing where it is that close to the other
(:class:`~braid_controller.crossings.Crossings`). For every other car in the box on such
a path, the car that would reach its band later at today's speeds yields, braking to
stop :data:`YIELD_MARGIN` m before its band, unless at today's speeds it gets there only
after the other's rear has left the other's band (then it passes behind without
braking); a car already in its band keeps going (so does the ego when it is in its own).
Both cars compute the same order from what both observe (positions, speeds, revealed
paths), ties broken by vehicle id, so no message is needed and nobody is told who goes.

Units: m, s, m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import BraidConfig
from ..crossings import crossings
from ..decision import Decision
from ..following import FOLLOW_DECEL
from ..observation import EXECUTION, Observation

#: Where a yielding car stops (m before its band).
YIELD_MARGIN = 1.0
#: Below this speed (m/s) a car's time to its band counts from this speed.
BOX_CRAWL = 0.5
#: Arrival times closer than this (s) are a tie, broken by vehicle id.
BOX_TIE = 0.1


@dataclass(frozen=True)
class BoxOrder:
    """No parameters; per vehicle stateless."""

    def build(self, config: BraidConfig) -> _BoxOrderFilter:
        return _BoxOrderFilter(config.vehicle_length)


class _BoxOrderFilter:
    def __init__(self, length: float) -> None:
        self.length = length

    def __call__(self, obs: Observation, u: float, last: Decision | None) -> float:
        k = obs.ego
        mine = obs.movements[obs.own_movement]
        s_me = float(obs.s[k])
        if obs.zone[k] < EXECUTION or s_me >= mine.exit_s:
            return u
        cr = crossings(obs.movements)
        own = mine.index
        known = obs.known()
        stop_at = math.inf
        for j in range(obs.n):
            m = int(known[j])
            if j == k or m < 0 or obs.zone[j] < EXECUTION:
                continue
            mine_in, theirs_in = cr.enter[own, m], cr.enter[m, own]
            if not math.isfinite(mine_in) or s_me >= mine_in:
                continue  # the paths do not cross, or the ego is in its band already
            s_j = float(obs.s[j])
            if s_j > cr.leave[m, own] or s_j >= obs.movements[m].exit_s:
                continue  # j is past the crossing, or out of the box
            d_me = mine_in - s_me
            if _goes_first(obs, k, j, d_me, theirs_in - s_j):
                continue
            # j goes first: the ego yields unless it reaches its band only after j's
            # rear has left j's band at today's speeds (then it passes behind)
            v_j = max(float(obs.speed[j]), BOX_CRAWL)
            clear = (cr.leave[m, own] - s_j + self.length) / v_j
            if d_me / max(float(obs.speed[k]), BOX_CRAWL) > clear + BOX_TIE:
                continue
            stop_at = min(stop_at, mine_in - YIELD_MARGIN)
        if math.isinf(stop_at):
            return u
        return min(u, math.sqrt(2.0 * FOLLOW_DECEL * max(stop_at - s_me, 0.0)))


def _goes_first(obs: Observation, k: int, j: int, d_me: float, d_j: float) -> bool:
    """Whether the ego (``d_me`` m before its band) passes before car j (``d_j``
    m before its band; <= 0: j is in it, and keeps it)."""
    if d_j <= 0:
        return False
    t_me = d_me / max(float(obs.speed[k]), BOX_CRAWL)
    t_j = d_j / max(float(obs.speed[j]), BOX_CRAWL)
    if abs(t_me - t_j) < BOX_TIE:
        return obs.ids[k] < obs.ids[j]
    return t_me < t_j
