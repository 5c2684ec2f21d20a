"""When a vehicle decides, and when it keeps its command.

The paper decides every step before the junction and holds the speed a vehicle
entered the junction with while it is in it (the execution zone). A
:class:`Schedule` is that rule with its parameters; :class:`Clock` is one
vehicle's count of the calls it could have decided on, whose
:meth:`Clock.verdict` is the schedule's one answer per call: decide now, hold
the command, or drive at the desired speed.

A schedule may also decide **when it matters** (``hold_max`` > 0, the
real-traffic condition): a vehicle then keeps its command between decisions
while its situation is unchanged, and decides at once when it changes. Its
situation (:func:`situation`) is which other vehicles can still meet it (not
behind it on its own approach lane, not past the junction box), which of their
paths are revealed, which of them stand or move, and its own zone; besides, it
decides at least every ``hold_max`` s (a held command is not re-decided for
its risk: the order of passage and the following cap act on it every step).
With ``hold_queued`` a car behind another on its approach lane (not the first
car before the junction there) decides at most every ``hold_max`` s whatever else happens
(:attr:`Clock.queued_now`; the controller then commands its desired speed): it
cannot reach the junction before the car ahead of it, and its decision starts
to matter when it is the first. The command filters (order of passage,
safe following speed) still run every step on the held command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from .decision import Decision
from .observation import EXECUTION, Observation
from .step_work import lane_fronts, step_work
from .thresholds import STANDING_SPEED


@dataclass(frozen=True)
class Schedule:
    """When a car decides. Defaults: the recommended driver's (``braid``); the
    paper's (:data:`PAPER_SCHEDULE`) decides every step before the junction and
    holds its entry speed in it.

    decide_in_box: keep deciding in the execution zone (the paper holds the
        entry speed there; the historical C6 and C7 re-decide there).
    decision_period: decide every this many calls (simulation steps), holding
        the speed in between (1: every 0.1 s step, the prototype's choice; a
        knob for studies of decision cost, no recipe turns it).
    hold_max: s; above 0, decide only when the situation changed or this long
        has passed (0: on every due call, the paper). 2 s: the recommended
        driver's screening (1 s decided twice as often for the same delay).
    hold_near: m; with ``hold_max``, decide every due call from this far before
        the junction entry on, and in the box (0: the order of passage and the
        following cap act every step near the line, so no fresh decision is
        needed there).
    hold_queued: with ``hold_max``, a car behind another before the junction on
        its approach lane decides only every ``hold_max`` s and drives at its
        desired speed under the following cap meanwhile (see the module): it
        cannot reach the junction before the car ahead.
    box_desired: without ``decide_in_box``, a car in the junction drives at its
        desired speed under the command filters instead of the command it
        entered with (the order of passage acts in the box every step; a car
        that kept a slow option crawled through the box).
    """

    decide_in_box: bool = False
    decision_period: int = 1
    hold_max: float = 2.0
    hold_near: float = 0.0
    hold_queued: bool = True
    box_desired: bool = True

    def __post_init__(self) -> None:
        if not (isinstance(self.decision_period, int) and self.decision_period >= 1):
            raise ValueError("Schedule: decision_period must be an integer >= 1 (steps)")
        if not (math.isfinite(self.hold_max) and self.hold_max >= 0):
            raise ValueError("Schedule: hold_max must be >= 0 (s)")
        if not (math.isfinite(self.hold_near) and self.hold_near >= 0):
            raise ValueError("Schedule: hold_near must be >= 0 (m)")
        if not isinstance(self.hold_queued, bool):
            raise ValueError("Schedule: hold_queued must be true or false")
        if not isinstance(self.box_desired, bool):
            raise ValueError("Schedule: box_desired must be true or false")

    def holds(self, obs: Observation) -> bool:
        """Whether the ego keeps the speed it entered the junction with."""
        return obs.zone[obs.ego] >= EXECUTION and not self.decide_in_box

    def clock(self, always_desired: bool = False) -> Clock:
        """A new vehicle's clock; ``always_desired``: the vehicle never decides
        and drives at its desired speed before the junction (an inattentive car,
        w = 1: the objective is C_d alone)."""
        return Clock(self, always_desired)


class Verdict(Enum):
    """What a vehicle does with one call (:meth:`Clock.verdict`)."""

    #: make a braid decision now
    DECIDE = "decide"
    #: keep the command it has (the paper: the entry speed in the box)
    HOLD = "hold"
    #: command its desired speed (the filters still act on it)
    DESIRED = "desired"


#: The paper's schedule: decide every step before the junction, hold the entry
#: speed in it (C1-C5).
PAPER_SCHEDULE = Schedule(hold_max=0.0, hold_queued=False, box_desired=False)


class Clock:
    """One vehicle's decision clock: every ``decision_period``-th call is due,
    the first one included; with ``hold_max`` a due call decides only when it
    matters (see the module)."""

    def __init__(self, schedule: Schedule, always_desired: bool = False) -> None:
        self.schedule = schedule
        self.always_desired = always_desired
        self.period = schedule.decision_period
        self.hold_max = schedule.hold_max
        self.hold_near = schedule.hold_near
        self.hold_queued = schedule.hold_queued
        self.calls = 0
        self.decided_at = -math.inf
        self.seen: tuple | None = None
        self.held = 0  # due calls on which the command was kept
        #: the last call found the vehicle queued behind another (hold_queued)
        self.queued_now = False

    def verdict(self, obs: Observation, last: Decision | None) -> Verdict:
        """The schedule's answer for this call (``last``: the vehicle's last
        decision): in the box, hold the entry speed (or the desired speed with
        ``box_desired``) unless the schedule decides there; an inattentive car
        drives at its desired speed; else decide if the call is due; a car queued
        behind another drives at its desired speed meanwhile (``hold_queued``: it
        cannot reach the junction first, so a slow option chosen before it was
        queued no longer applies); otherwise it holds its command."""
        if self.schedule.holds(obs):
            return Verdict.DESIRED if self.schedule.box_desired else Verdict.HOLD
        if self.always_desired:
            return Verdict.DESIRED
        if self.due(obs, last):
            return Verdict.DECIDE
        return Verdict.DESIRED if self.queued_now else Verdict.HOLD

    def due(self, obs: Observation | None = None, last: Decision | None = None) -> bool:
        """Count a call; whether the vehicle decides on it (``obs`` and the
        ``last`` decision are needed only with ``hold_max``)."""
        self.calls += 1
        if (self.calls - 1) % self.period != 0:
            return False
        if self.hold_max <= 0.0:
            return True
        k = obs.ego
        late = obs.time - self.decided_at >= self.hold_max - 1e-9
        self.queued_now = self.hold_queued and last is not None and queued(obs)
        if self.queued_now:
            if late:
                self.seen, self.decided_at = None, obs.time
                return True
            self.held += 1
            return False
        if obs.s[k] >= obs.movements[obs.own_movement].entry_s - self.hold_near:
            self.decided_at = obs.time
            return True  # near the line or in the box (for good: s only grows)
        now = situation(obs)
        if last is None or now != self.seen or late:
            self.seen, self.decided_at = now, obs.time
            return True
        self.held += 1
        return False


def situation(obs: Observation) -> tuple:
    """What a held command depends on, as a hashable value: the ego's zone and,
    per other vehicle that can still meet it, its id, its revealed movement and
    whether it moves."""
    ids, s, zone, known, moving, exits = step_work(obs.scene).memo(
        "situation", lambda: _step_lists(obs.scene)
    )
    k = obs.ego
    lane, s_me = obs.approach[k], s[k]
    out = [zone[k]]
    for j, vid in enumerate(ids):
        if j == k or s[j] != s[j]:  # the ego, or no path through the junction (NaN)
            continue
        m = known[j]
        if m >= 0 and s[j] > exits[m]:
            continue  # past the junction box
        if zone[j] < EXECUTION and obs.approach[j] == lane and s[j] < s_me:
            continue  # behind the ego on its own approach lane
        out.append((vid, m, moving[j]))
    return tuple(out)


def queued(obs: Observation) -> bool:
    """Whether the ego is behind another car before the junction on its own
    approach lane (s along paths from one lane is measured from one start)."""
    k = obs.ego
    lane = obs.approach[k]
    first = lane_fronts(obs.scene).get(lane) if lane else None
    return obs.zone[k] < EXECUTION and first is not None and obs.s[k] < obs.s[first]


def _step_lists(scene) -> tuple:
    """The scene as plain lists, once per step for every ego's situation."""
    return (
        scene.ids,
        scene.s.tolist(),
        scene.zone.tolist(),
        scene.known_movement.tolist(),
        (scene.speed >= STANDING_SPEED).tolist(),
        [m.exit_s for m in scene.movements],
    )
