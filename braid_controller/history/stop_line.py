"""The stop line: a chance constraint before the junction, as its own state
machine (a command filter of C6 and C7: history; the order of passage,
``pass_order.py``, replaced it from C8 on).

While the chosen option's collision mass exceeds ``stop_risk`` neither speed is
safe enough: the car stops before the junction entry and decides again. Cars
waiting for each other could wait for good, so a held car goes once the
junction has been quiet for its own patience (drawn per vehicle, never
shared). The quiet starts for every waiting car at once, so the one with the
least patience goes first, and once it moves the others wait again. Two cars
whose patience ran out in the same step both see the other move within
BACK_OFF_WINDOW s: both stop again and draw new patience. Otherwise a car that
went does not stop at the line again. Decentralised: each car runs this on its
own observation; nobody is told who goes.

Units: m, s, m/s.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..config import BraidConfig
from ..decision import Decision, risk_of
from ..following import FOLLOW_DECEL, follow_speed
from ..interaction import conflict_zones
from ..observation import EXECUTION, Observation
from ..step_work import lane_fronts
from ..thresholds import STANDING_SPEED, STOP_MARGIN

#: A car held at the line goes on its own only below this share of stop_risk.
HOLD_FACTOR = 0.5
#: A car that went sees another go within this time (s): both back off.
BACK_OFF_WINDOW = 0.5
#: Cars this far (m) before their junction entry or closer count as near it.
NEAR_JUNCTION = 30.0


@dataclass(frozen=True)
class StopLine:
    """stop_risk: the chance constraint's threshold on the chosen option's
        collision mass (1: never stop; C6: 0.6, the best trade of time and
        timeouts among 0.5, 0.6 and 0.7 on T2 and T3, EXPERIMENTS.md).
    stop_patience: (lo, hi) s: how long a car waits at the line, drawn per
        vehicle, before it goes when nothing near the junction moves ((1, 5) s
        gave a mean delay of 16.9 s at 150 veh/h per approach, (0.2, 1) s 6.6 s).
    release_speed: m/s; a car its patience released drives at most this fast for
        BACK_OFF_WINDOW s, so that it is still before the entry when it sees
        another car go in the same instant and backs off (inf: no cap, C6 and
        C7). Our cars realise a commanded speed at once, so without it a released
        car is in the box within two steps, before the other's start is seen.
        Tried for C7 and left out: the creeping car counts as moving, and cars
        released close together backed off again and again (docs/design.md).
    """

    stop_risk: float = 0.6
    stop_patience: tuple[float, float] = (0.2, 1.0)
    release_speed: float = math.inf

    def __post_init__(self) -> None:
        if not 0.0 <= self.stop_risk <= 1.0:
            raise ValueError("StopLine: stop_risk must be in [0, 1]")
        if not 0.0 <= self.stop_patience[0] <= self.stop_patience[1]:
            raise ValueError("StopLine: stop_patience must be (lo, hi) s with 0 <= lo <= hi")
        if not self.release_speed > 0:
            raise ValueError("StopLine: release_speed must be > 0 m/s (inf: no cap)")

    def build(self, config: BraidConfig) -> StopLineState:
        return StopLineState(self, config.vehicle_length)


class StopLineState:
    """One vehicle's stop line: called with the observation, the command ``u``
    (m/s) and the last decision, returns ``u`` or less so as to stop before the
    junction entry (see the module)."""

    def __init__(self, params: StopLine, length: float) -> None:
        self.params = params
        self.length = length
        self.quiet_since: float | None = None
        self.released = False  # went while the line bound it
        self.released_at = 0.0
        self.holding = False  # the line binds: held at it
        self.patience_s: float | None = None
        self.rng: np.random.Generator | None = None

    def __call__(self, obs: Observation, u: float, last: Decision | None) -> float:
        k = obs.ego
        if obs.zone[k] >= EXECUTION:
            return u
        mv = obs.movements[obs.own_movement]
        s = float(obs.s[k])
        if s >= mv.entry_s:
            return u
        if self.released:
            if obs.time - self.released_at > BACK_OFF_WINDOW:
                return u
            if not anyone_moving(obs):
                return min(u, self.params.release_speed)
            # another car went in the same instant: both back off, with new patience
            self.released = False
            self.patience_s = None
        # hysteresis: a car already held at the line needs the risk well below the
        # threshold to go on its own (its estimate hovers around it while others
        # start to move, and two that go at once block each other in the box)
        limit = self.params.stop_risk * (HOLD_FACTOR if self.holding else 1.0)
        if risk_of(last) <= limit:
            self.quiet_since = None
            self.holding = False
            return u
        if self.quiet(obs, mv, s):
            if self.quiet_since is None:
                self.quiet_since = obs.time
            if obs.time - self.quiet_since >= self.patience(obs.ego_id):
                self.released, self.released_at = True, obs.time
                return min(u, self.params.release_speed)
        else:
            self.quiet_since = None
        stop = math.sqrt(2.0 * FOLLOW_DECEL * max(mv.entry_s - s - STOP_MARGIN, 0.0))
        if stop >= u:
            return u
        self.holding = True  # the line binds: from now on the car is held at it
        return stop

    def quiet(self, obs: Observation, mv, s: float) -> bool:
        """The ego stands at the line, no car that can meet its path is in the
        junction or moving near it (:func:`anyone_moving`), and no car's body is
        on the ego's path through it."""
        if float(obs.speed[obs.ego]) >= STANDING_SPEED or anyone_moving(obs):
            return False
        through = mv.exit_s - s + self.length
        return math.isinf(follow_speed(obs, self.length, horizon=through))

    def patience(self, ego_id: str) -> float:
        """This vehicle's patience (s), drawn from its own stream (seeded by its id,
        so runs are reproducible) and drawn anew after a back-off."""
        if self.patience_s is None:
            if self.rng is None:
                self.rng = np.random.default_rng([zlib.crc32(ego_id.encode()), 0x57A7])
            lo, hi = self.params.stop_patience
            self.patience_s = float(self.rng.uniform(lo, hi))
        return self.patience_s


def anyone_moving(obs: Observation) -> bool:
    """Whether another car that can meet the ego's path is in the junction box
    (moving or not), or is the first car of its approach lane and moves (at
    STANDING_SPEED m/s or more) within NEAR_JUNCTION m of its entry. Cars queued behind
    another do not count (under continuous demand someone always drives up to a
    queue, and the junction would never look quiet), nor cars whose paths never
    come near the ego's or that are past that place."""
    return next(movers(obs), None) is not None


def movers(obs: Observation) -> Iterator[int]:
    """The cars that keep the junction from being quiet for the ego (see
    :func:`anyone_moving`), indices into the observation: first those in the
    box, then the moving first cars of their approach lanes (lazily: the stop
    line asks only whether there is one; a diagnosis asks which)."""
    zones = conflict_zones(obs.movements)
    own = obs.movements[obs.own_movement].index
    known = obs.known()

    def meets(j: int) -> bool:
        m = int(known[j])
        cands = [m] if m >= 0 else obs.movements_from(obs.approach[j])
        return any(obs.s[j] <= zones.last[own, c] for c in cands)

    for j in range(obs.n):
        if obs.zone[j] == EXECUTION and j != obs.ego:
            m = int(known[j])
            in_box = m < 0 or obs.s[j] < obs.movements[m].exit_s
            if in_box and meets(j):
                yield j
    for j in lane_fronts(obs.scene).values():  # each approach lane's first car
        if j == obs.ego or obs.speed[j] < STANDING_SPEED:
            continue
        cands = obs.movements_from(obs.approach[j])
        near = cands and obs.s[j] >= obs.movements[cands[0]].entry_s - NEAR_JUNCTION
        if near and meets(j):
            yield j
