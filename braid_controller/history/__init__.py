"""Earlier stages of the braid driver for real traffic, C6-C12, each recipe
self-contained (every part spelled out, no chain of deltas), kept so that every
number EXPERIMENTS.md gives for them can be reproduced. Each stage's section of
EXPERIMENTS.md says what it changed, why, and what it measured.

Nothing on the recommended driver's code path imports this package: the parts
only these stages use (the stop line, the box order) live here too.
"""

from __future__ import annotations

from ..budget import Budget
from ..dynamics import Dynamics
from ..following import FOLLOW_DECEL, FollowCap
from ..modelling import Modelling
from ..objective import PAPER_OBJECTIVE, CollisionRisk
from ..pass_order import PassOrder
from ..recipes import Recipe
from ..schedule import Schedule
from .box_order import BoxOrder
from .stop_line import StopLine

#: The paper's bound (five cars exact, sampled above), as C6-C11 had it.
_SAMPLED = Budget(rollout_budget=2592, approximation="sample")
#: C6's modelling, kept by every later stage.
_MODELLING = Modelling(interaction="always", follow_in_rollouts=True, rollout_limits=False)
#: C7's hold schedule (C8 adds box_desired, C9 hold_near 0, C12 hold_max 2).
_HOLD = dict(decide_in_box=True, hold_max=1.0, hold_near=20.0, hold_queued=True, box_desired=False)
_ORDER_C8 = dict(
    box_clear=True,
    enter_clear=False,
    box_standing=False,
    until_revealed=False,
    hard_decel=float("inf"),
    wait_weight=0.0,
    platoon=float("inf"),
    people_held=False,
)

#: C9's schedule, kept by C10 and C11: C8's without deciding near the line.
_HOLD_NEAR0 = Schedule(**{**_HOLD, "decide_in_box": False, "box_desired": True, "hold_near": 0.0})
#: C10's order of passage (C11 adds until_revealed, C12 hard_decel).
_ORDER_C10 = dict(
    box_clear=False,
    enter_clear=True,
    box_standing=True,
    until_revealed=False,
    hard_decel=float("inf"),
    wait_weight=0.0,
    platoon=float("inf"),
    people_held=False,
)
#: C10's following cap and speed changes, kept by C11 and C12.
_BOUNDED = (FollowCap(follow_bounded=True), Dynamics(accel_limit=2.6, brake_limit=9.0))

HISTORY: dict[str, Recipe] = {
    "C6": Recipe(
        "C6 (history): braid inference as C2 for real traffic: car-following rollouts, a "
        "collision-risk term, a stop line when both speeds are risky, re-deciding inside "
        "the junction, never above a safe following speed",
        schedule=Schedule(decide_in_box=True, hold_max=0.0, hold_queued=False, box_desired=False),
        modelling=_MODELLING,
        budget=_SAMPLED,
        terms=(*PAPER_OBJECTIVE, CollisionRisk(risk_weight=1.0)),
        filters=(StopLine(stop_risk=0.6), FollowCap(follow_bounded=False)),
    ),
    "C7": Recipe(
        "C7 (history): C6 deciding when its situation changes, queued cars deciding at "
        "most once a second, and cars in the box passing a crossing in the order they "
        "reach it",
        schedule=Schedule(**_HOLD),
        modelling=_MODELLING,
        budget=_SAMPLED,
        terms=(*PAPER_OBJECTIVE, CollisionRisk(risk_weight=1.0)),
        filters=(StopLine(stop_risk=0.6), BoxOrder(), FollowCap(follow_bounded=False)),
    ),
    "C8": Recipe(
        "C8 (history): C7's decision with an order of passage every car derives from "
        "what it observes instead of the stop line; a later car slows to pass behind",
        schedule=Schedule(**{**_HOLD, "decide_in_box": False, "box_desired": True}),
        modelling=_MODELLING,
        budget=_SAMPLED,
        terms=(*PAPER_OBJECTIVE, CollisionRisk(risk_weight=1.0)),
        filters=(PassOrder(**_ORDER_C8), FollowCap(follow_bounded=False)),
    ),
    "C9": Recipe(
        "C9 (history): C8 deciding less, with the paper's objective, the slow option at "
        "0.85 v_high and an order that times a car's entry; it collided on a town network",
        method=(("v_low_ratio", 0.85),),
        schedule=_HOLD_NEAR0,
        modelling=_MODELLING,
        budget=_SAMPLED,
        terms=PAPER_OBJECTIVE,
        filters=(
            PassOrder(**{**_ORDER_C8, "enter_clear": True, "box_standing": True}),
            FollowCap(follow_bounded=False),
        ),
    ),
    "C10": Recipe(
        "C10 (history): C9 with bounded speed changes (2.6 m/s^2 up, 9 down) and a "
        "following cap that plans one step ahead and reads the car ahead on its route",
        method=(("v_low_ratio", 0.85),),
        schedule=_HOLD_NEAR0,
        modelling=_MODELLING,
        budget=_SAMPLED,
        terms=PAPER_OBJECTIVE,
        filters=(
            PassOrder(**_ORDER_C10),
            *_BOUNDED,
        ),
    ),
    "C11": Recipe(
        "C11 (history): C10 not passing behind a car that only may be on a meeting path "
        "before it shows its path; an hour at 600 veh/h per approach locked two cars",
        method=(("v_low_ratio", 0.85),),
        schedule=_HOLD_NEAR0,
        modelling=_MODELLING,
        budget=_SAMPLED,
        terms=PAPER_OBJECTIVE,
        filters=(
            PassOrder(**{**_ORDER_C10, "until_revealed": True}),
            *_BOUNDED,
        ),
    ),
    "C12": Recipe(
        "C12 (history): C11 where of two committed cars the one that cannot stop braking "
        "hard goes first, deciding at least every 2 s, factored above 432 rollouts "
        "(braid-1 decides as it)",
        method=(("v_low_ratio", 0.85),),
        schedule=Schedule(
            decide_in_box=False, hold_max=2.0, hold_near=0.0, hold_queued=True, box_desired=True
        ),
        modelling=_MODELLING,
        budget=Budget(rollout_budget=432, approximation="factored"),
        terms=PAPER_OBJECTIVE,
        filters=(
            PassOrder(**{**_ORDER_C10, "until_revealed": True, "hard_decel": FOLLOW_DECEL}),
            *_BOUNDED,
        ),
    ),
}

__all__ = ["HISTORY", "BoxOrder", "StopLine"]
