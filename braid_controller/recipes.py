"""The braid conditions as recipes: which parts a decision is made of, with
which parameters.

A decision is a short pipeline (docs/design.md, "The decision as a pipeline"):

1. :class:`~braid_controller.schedule.Schedule`: whether to decide now or keep
   the command;
2. :class:`~braid_controller.modelling.Modelling`: who is modelled;
3. :class:`~braid_controller.budget.Budget`: how the belief is formed within
   the cost bound (:mod:`braid_controller.inference` forms it);
4. the objective's terms (:mod:`braid_controller.objective`), added;
5. command filters, applied in order (:mod:`braid_controller.stop_line`,
   :mod:`braid_controller.pass_order`, :mod:`braid_controller.following`,
   :mod:`braid_controller.dynamics`).

A :class:`Recipe` names the parts and their parameters, plus what defines the
paper's conditions in :class:`~braid_controller.config.BraidConfig` (``w``,
``clustering``, ``true_paths``). Adding a condition is one entry in
:data:`BRAID_CONDITIONS`; adding a mechanism is one module with a part class
(listed in :data:`PART_TYPES` if it has parameters) and its use in a recipe.

Parameters are one flat namespace (``controller.params.<name>`` in a scenario
file): every field of BraidConfig and of every part type has a unique name,
and :meth:`Recipe.configured` routes each to the part that owns it.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import Field, dataclass, fields, replace
from typing import Any

from .box_order import BoxOrder
from .budget import Budget
from .config import BraidConfig
from .dynamics import Dynamics
from .following import FOLLOW_DECEL, FollowCap
from .modelling import Modelling
from .objective import PAPER_OBJECTIVE, CollisionRisk, Term
from .pass_order import PassOrder
from .schedule import Schedule
from .stop_line import StopLine

log = logging.getLogger(__name__)

#: Every part type that has parameters (their field names are the flat
#: namespace beside BraidConfig's).
PART_TYPES: tuple[type, ...] = (
    Schedule,
    Modelling,
    Budget,
    CollisionRisk,
    StopLine,
    BoxOrder,
    PassOrder,
    FollowCap,
    Dynamics,
)
#: BraidConfig fields that define the paper's conditions (set by the recipe, never by a user).
DEFINITIONAL = ("clustering", "true_paths")


@dataclass(frozen=True)
class Recipe:
    """One braid condition: its one-line ``description`` (the command line and
    the report show it), whether it is one of the ``paper``'s, what it sets of
    the paper's method (``w``: None keeps the configured weight; ``clustering``;
    ``true_paths``; ``method``: other BraidConfig values, (name, value) pairs,
    that a user's parameters override) and its parts."""

    description: str
    paper: bool = False
    w: float | None = None
    method: tuple[tuple[str, Any], ...] = ()
    clustering: bool = True
    true_paths: bool = False
    schedule: Schedule = Schedule()
    modelling: Modelling = Modelling()
    budget: Budget = Budget()
    terms: tuple[Term, ...] = PAPER_OBJECTIVE
    #: command filters, applied in this order (each has ``build(config)``)
    filters: tuple[Any, ...] = ()

    def parts(self) -> tuple[Any, ...]:
        """Every part, in pipeline order."""
        return (self.schedule, self.modelling, self.budget, *self.terms, *self.filters)

    def configured(self, params: Mapping[str, Any] | None = None) -> tuple[BraidConfig, Recipe]:
        """The method's configuration and this recipe with a user's ``params``
        (flat names, see :func:`parameter_fields`) put where they belong: a
        user's value wins over the recipe's, except ``w`` under a condition that
        sets it (C1) and ``clustering`` / ``true_paths``, which are what C1-C5
        are. A parameter of a part this recipe does not use is logged (once
        per process and name) and has no effect."""
        params = dict(params or {})
        check_params(params)
        own = {f.name for f in fields(BraidConfig)}
        cfg = BraidConfig(**{**dict(self.method), **{k: v for k, v in params.items() if k in own}})
        w = cfg.w if self.w is None else self.w
        cfg = replace(cfg, w=w, clustering=self.clustering, true_paths=self.true_paths)
        rest = {k: v for k, v in params.items() if k not in own}
        used: set[str] = set()

        def fill(part):
            mine = {f.name for f in fields(part)} & rest.keys()
            used.update(mine)
            return replace(part, **{k: rest[k] for k in mine}) if mine else part

        recipe = replace(
            self,
            schedule=fill(self.schedule),
            modelling=fill(self.modelling),
            budget=fill(self.budget),
            terms=tuple(fill(t) for t in self.terms),
            filters=tuple(fill(f) for f in self.filters),
        )
        for name in sorted(rest.keys() - used):
            _warn_unused(name, self.description)
        return cfg, recipe


def parameter_fields() -> dict[str, tuple[type, Field]]:
    """Every parameter a user may set: name -> (the class that owns it, its
    field). BraidConfig's definitional fields are not among them."""
    out: dict[str, tuple[type, Field]] = {}
    for cls in (BraidConfig, *PART_TYPES):
        for f in fields(cls):
            if f.name in out:
                raise TypeError(f"parameter {f.name!r} of {cls.__name__} is not unique")
            if not (cls is BraidConfig and f.name in DEFINITIONAL):
                out[f.name] = (cls, f)
    return out


def check_params(params: Mapping[str, Any]) -> None:
    """ValueError naming the parameter or its owner's rule when ``params`` has an
    unknown name or a value its owner rejects (each owner built with its own)."""
    known = parameter_fields()
    bad = sorted(set(params) - known.keys())
    if bad:
        raise ValueError(f"unknown parameter(s) {bad}; allowed: {', '.join(sorted(known))}")
    for cls in (BraidConfig, *PART_TYPES):
        mine = {k: v for k, v in params.items() if known[k][0] is cls}
        if mine:
            cls(**mine)


_WARNED: set[str] = set()


def _warn_unused(name: str, description: str) -> None:
    if name not in _WARNED:
        _WARNED.add(name)
        log.warning(
            "controller.params.%s has no effect under this condition (%s): none of its "
            "parts has that parameter",
            name,
            description,
        )


#: The paper's method, every part at the paper's settings (C2's parts).
PAPER = Recipe("braid inference, the paper's full method: inferred paths, outcomes by braid")

#: The braid controller's conditions, in the paper's order; adding a condition is
#: one entry here (the study layer's registry picks every entry up).
BRAID_CONDITIONS: dict[str, Recipe] = {
    "C1": replace(
        PAPER,
        description="braid controller with w = 1 (the paper's C1): its desired speed, "
        "others ignored",
        w=1.0,
        paper=True,
    ),
    "C2": replace(PAPER, paper=True),
    "C3": replace(
        PAPER,
        description="braid inference as C2, with the others' true paths known",
        true_paths=True,
        paper=True,
    ),
    "C4": replace(
        PAPER,
        description="braid inference as C2 without clustering: every rollout its own outcome",
        clustering=False,
        paper=True,
    ),
    "C5": replace(
        PAPER,
        description="braid inference as C4, with the others' true paths known",
        clustering=False,
        true_paths=True,
        paper=True,
    ),
    "C6": replace(
        PAPER,
        description="braid inference as C2 for real traffic (not in the paper): car-following "
        "rollouts, a collision-risk term, a stop line when both speeds are risky, "
        "re-deciding inside the junction, never above a safe following speed",
        schedule=Schedule(decide_in_box=True),
        modelling=Modelling(interaction="always", follow_in_rollouts=True),
        terms=(*PAPER_OBJECTIVE, CollisionRisk(risk_weight=1.0)),
        filters=(StopLine(stop_risk=0.6), FollowCap()),
    ),
}
# C7: C6 deciding when it matters, and an order between cars in the box whose paths
# cross (issues 18 and 19: EXPERIMENTS.md, "C7").
BRAID_CONDITIONS["C7"] = replace(
    BRAID_CONDITIONS["C6"],
    description="braid inference for real traffic: C6 deciding "
    "when it matters (a car keeps its command "
    "while its situation is unchanged; a car queued behind another keeps up at its "
    "desired speed until it is first), and cars in the junction whose paths cross pass "
    "in the order they would reach the crossing",
    schedule=Schedule(
        decide_in_box=True, hold_max=1.0, hold_risk=1.0, hold_near=20.0, hold_queued=True
    ),
    filters=(StopLine(stop_risk=0.6), BoxOrder(), FollowCap()),
)
# C8: C7's decision with an order of passage instead of the stop line and the box
# order (issue 19: EXPERIMENTS.md, "C8").
BRAID_CONDITIONS["C8"] = replace(
    BRAID_CONDITIONS["C7"],
    description="braid inference for real traffic: C7's decision, "
    "and instead of a stop "
    "line an order of passage every car derives from what it observes (in the box "
    "first, then one car per approach lane in turn, the soonest at the entry first); a "
    "car later in "
    "the order slows to pass behind an earlier one whose path it crosses; in the junction "
    "it drives at its desired speed under the order and the following cap",
    # the order and the following cap act every step in the box, so a car no longer
    # re-decides there (it drives at its desired speed under them): T2 decisions
    # 76,016 (C7) -> 24,987 at the same median max time (EXPERIMENTS.md, "C8")
    schedule=Schedule(
        decide_in_box=False,
        box_desired=True,
        hold_max=1.0,
        hold_risk=1.0,
        hold_near=20.0,
        hold_queued=True,
    ),
    filters=(PassOrder(enter_clear=False, box_standing=False), FollowCap()),
)
# C9: C8 deciding less and yielding less early (issues 18 and 19: EXPERIMENTS.md,
# "C9"); it collided on the town network, where C8 did not (C10 fixes that).
BRAID_CONDITIONS["C9"] = replace(
    BRAID_CONDITIONS["C8"],
    description="braid inference for real traffic, faster than C8: C8 holding its command "
    "near the line too, with the paper's objective and the slow option at 0.85 v_high, "
    "and an order that times a car's entry behind an earlier one and never lets it count "
    "itself committed against a car standing in the box; it collided on a town network "
    "where C8 did not (EXPERIMENTS.md, C9)",
    # the order and the following cap act every step before the box too, so a car
    # holds its command near the line (hold_near 0): T2 decisions 24,987 (C8) ->
    # 5,841. The order keeps the cars apart, so the objective is the paper's (the
    # collision-risk term at weight 0: with it cars took their slow option far out,
    # T2 21.1 s -> 19.6 s without)
    schedule=replace(BRAID_CONDITIONS["C8"].schedule, hold_near=0.0),
    terms=(*PAPER_OBJECTIVE, CollisionRisk(risk_weight=0.0)),
    # the slow option at 0.85 v_high instead of the paper's 0.5: the order makes a
    # car that yields slow as much as it must (it passes behind), so the option
    # says whom to let go first, not how slowly to drive; chosen on T2 and S3
    # among 0.5, 0.75 and 0.85 (T2 19.6 / 18.9 / 18.6 s; SUMO-priority 18.6)
    method=(("v_low_ratio", 0.85),),
    filters=(PassOrder(), FollowCap()),
)
# C10: C9 with the speed changes a car can make (issue 19: EXPERIMENTS.md, "C10"):
# C9's instant stops from 8.5-9.4 m/s were rear-ended on the town network; C10 has
# no collision anywhere it was measured, the town included (recommended until C11)
BRAID_CONDITIONS["C10"] = replace(
    BRAID_CONDITIONS["C9"],
    description="braid inference for real traffic: C9 with "
    "bounded speed changes (at most "
    "2.6 m/s^2 up and 9 m/s^2 down per step, where C1-C9 change speed at once) and a "
    "following cap that plans its stop one step ahead, behind the car ahead on its route too; "
    "a car times its entry behind one in the box instead of waiting at the entry",
    # box_clear off: with enter_clear a car already times its entry after an earlier
    # car in the box has cleared (and stops before the entry if that car stands);
    # waiting at the entry as well made a car that speeds up at 2.6 m/s^2 start from
    # a crawl (T2 19.3 -> 18.7 s, 600 veh/h copy 6.8 -> 4.1 s without it)
    filters=(PassOrder(box_clear=False), FollowCap(follow_bounded=True), Dynamics()),
)
# C11: C10 yielding only to the paths a car is on, once it shows them (issue 19:
# EXPERIMENTS.md, "C11"): with every path known C10's T2 took 18.1 s, not 18.7;
# C11 meets every target of issue 19 with no collision in its evaluation (recommended
# until C12: an hour at 600 veh/h per approach locked two of its cars in the box)
BRAID_CONDITIONS["C11"] = replace(
    BRAID_CONDITIONS["C10"],
    description="braid inference for real traffic: C10 with an "
    "order in which a car that only may be on a path meeting the ego's (its path not yet "
    "shown) is not passed behind before it enters the junction: the ego stays able to stop "
    "until then",
    filters=(
        PassOrder(box_clear=False, until_revealed=True),
        FollowCap(follow_bounded=True),
        Dynamics(),
    ),
)
# C12: C11 without its lock in the box, deciding less (issues 18 and 19: EXPERIMENTS.md,
# "C12"): in an hour at 600 veh/h per approach C11 locked two cars in the box twice
# (each broken only by SUMO's teleport 300 s later) and decided 26 times a simulated
# second at 17 ms, modelling up to 32 cars in the queues it caused; C12 served that
# hour's demand with no lock, at 17.8 s of mean control delay (C11: 210 s)
BRAID_CONDITIONS["C12"] = replace(
    BRAID_CONDITIONS["C11"],
    description="braid inference for real traffic, the recommended condition: C11 where, "
    "of two cars that could no "
    "longer stop comfortably, the one that could not stop braking hard either goes first; "
    "a car decides at least every 2 s (not 1 s) while its situation is unchanged, and above "
    "the rollout budget (432: four cars enumerated exactly) on an exact core of the most "
    "relevant cars with the others through their pairs with the ego",
    # the tie-break at the following cap's braking: a car that cannot stop at 4.5
    # m/s^2 (of the 9 its dynamics allow) overruns its band when told to yield
    filters=(
        PassOrder(box_clear=False, until_revealed=True, hard_decel=FOLLOW_DECEL),
        FollowCap(follow_bounded=True),
        Dynamics(),
    ),
    # screened on the 600 and 300 veh/h flows (after 300 s of warm-up) and T2
    # among budgets 2592 / 648 / 432, sampled or factored, hold_max 1 / 2 s:
    # with the tie-break, C12 runs that flow in 0.59 of C11's wall time (paired,
    # BENCHMARKS.md "C12"; EXPERIMENTS.md has the screening)
    schedule=replace(BRAID_CONDITIONS["C11"].schedule, hold_max=2.0),
    budget=Budget(rollout_budget=432, approximation="factored"),
)
CONDITIONS = tuple(BRAID_CONDITIONS)
#: The condition a scenario or a tool uses when none is named: the paper's full method.
DEFAULT_CONDITION = "C2"


def recipe(condition: str) -> Recipe:
    """The recipe of a braid condition (ValueError listing the names if none)."""
    r = BRAID_CONDITIONS.get(condition)
    if r is None:
        raise ValueError(f"unknown condition {condition!r}; allowed: {', '.join(CONDITIONS)}")
    return r
