"""Recipes: which parts a braid decision is made of, with which parameters;
the recommended driver (``braid``) and the paper's conditions (C1-C5).

A decision is a short pipeline (docs/design.md, "The decision as a pipeline"):

1. :class:`~braid_controller.schedule.Schedule`: whether to decide now or keep
   the command;
2. :class:`~braid_controller.modelling.Modelling`: who is modelled;
3. :class:`~braid_controller.budget.Budget`: how the belief is formed within
   the cost bound (:mod:`braid_controller.inference` forms it);
4. the objective's terms (:mod:`braid_controller.objective`), added;
5. command filters, applied in order (:mod:`braid_controller.pass_order`,
   :mod:`braid_controller.following`, :mod:`braid_controller.speed_limits`,
   :mod:`braid_controller.dynamics`).

A :class:`Recipe` names the parts and their parameters, plus what defines the
paper's conditions in :class:`~braid_controller.config.BraidConfig` (``w``,
``clustering``, ``true_paths``). Every part's defaults are the recommended
driver's; the paper's parts are spelled out (``PAPER_*``). Earlier stages of
the driver (C6-C12) live apart in :mod:`braid_controller.history`, and every
condition is listed in :mod:`braid_controller.catalogue`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from .budget import PAPER_BUDGET, Budget
from .config import BraidConfig
from .crosswalks import YieldToPeople
from .dynamics import Dynamics
from .following import FOLLOW_DECEL, FollowCap
from .modelling import PAPER_MODELLING, Modelling
from .objective import PAPER_OBJECTIVE, Term
from .pass_order import PassOrder
from .schedule import PAPER_SCHEDULE, Schedule
from .speed_limits import SpeedLimits

log = logging.getLogger(__name__)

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
    filters: tuple[Any, ...] = (PassOrder(), FollowCap(), SpeedLimits(), Dynamics())
    #: what this recipe's behaviour is called in results (``run.json``, every
    #: row's ``condition_version``): a stable name's version changes whenever
    #: what it runs does
    version: str = ""

    def parts(self) -> tuple[Any, ...]:
        """Every part, in pipeline order."""
        return (self.schedule, self.modelling, self.budget, *self.terms, *self.filters)

    def configured(self, params: Mapping[str, Any] | None = None) -> tuple[BraidConfig, Recipe]:
        """The method's configuration and this recipe with a user's ``params`` (flat names:
        :func:`braid_controller.catalogue.parameter_fields`) put where they belong: a
        user's value wins over the recipe's, except ``w`` under a condition that sets it
        (C1) and ``clustering`` / ``true_paths``, which are what C1-C5 are. A parameter
        of a part this recipe does not use is logged (once per process and name) and has
        no effect. Names and values are checked by
        :func:`braid_controller.catalogue.check_params` (every part type's
        namespace)."""
        params = dict(params or {})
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
PAPER = Recipe(
    "braid inference, the paper's full method: inferred paths, outcomes by braid",
    paper=True,
    schedule=PAPER_SCHEDULE,
    modelling=PAPER_MODELLING,
    budget=PAPER_BUDGET,
    terms=PAPER_OBJECTIVE,
    filters=(),
)

#: The paper's conditions C1-C5, in the paper's order: the reproduction.
PAPER_CONDITIONS: dict[str, Recipe] = {
    "C1": replace(
        PAPER,
        description="braid controller with w = 1 (the paper's C1): its desired speed, "
        "others ignored",
        w=1.0,
    ),
    "C2": PAPER,
    "C3": replace(
        PAPER,
        description="braid inference as C2, with the others' true paths known",
        true_paths=True,
    ),
    "C4": replace(
        PAPER,
        description="braid inference as C2 without clustering: every rollout its own outcome",
        clustering=False,
    ),
    "C5": replace(
        PAPER,
        description="braid inference as C4, with the others' true paths known",
        clustering=False,
        true_paths=True,
    ),
}

#: The braid driver recommended for real traffic. Its name stays when it
#: improves; its ``version`` changes with what it runs, and EXPERIMENTS.md says
#: which version produced which numbers. Version 1 decided as the historical
#: C12 (EXPERIMENTS.md, "C12"); version 2 keeps the road's speed limits
#: (:mod:`braid_controller.speed_limits`: in the command and in the rollouts);
#: version 3 serves every approach: a head of queue that has waited goes first,
#: a queue moving up behind its lane's car in the box goes as a batch
#: (``PassOrder.wait_after``, ``platoon``); version 4 is version 3 without the
#: batches (``platoon`` off: no capacity gained, turning delay tripled);
#: version 5 is version 4 that also yields to people on and at crossings
#: (:mod:`braid_controller.crosswalks`; without people it decides as version 4);
#: version 6 is version 5 that also waits for anyone at a zebra's kerb not
#: walking away from it and before a zebra it would stand on while stopping
#: for the next (without people it decides as version 4); version 7 takes a
#: car that people hold at its zebra out of the order of passage; version 8
#: adds the corner-turn wait of a car moving off, the overshoot and the
#: standstill gap at zebras; version 9 lets a car standing in the box go on
#: once the only people holding it have stood still at the kerb for 2 s (they
#: wait for it); version 10 counts a slow car standing short of a zebra's
#: strip (up to half its width past the zone's edge, where the box's entry can
#: lie) as before the crossing; version 11 brakes hard, where it still can, for
#: someone walking beyond a zebra's end, in line with it, who would reach the
#: car's band before it has cleared the crossing, instead of going on because
#: it can no longer stop gently. Versions 7-11 decide as version 4 without people.
BRAID = Recipe(
    "the braid driver recommended for real traffic: braid inference deciding when "
    "its situation changes, an order of passage every car derives from what it "
    "observes, a safe following speed, the road's speed limits and bounded speed changes",
    # the paper's objective, with the slow option at 0.85 v_high: the order of
    # passage makes a yielding car as slow as it must be, so the option says whom
    # to let go first, not how slowly to drive (T2 and S3 among 0.5, 0.75, 0.85)
    method=(("v_low_ratio", 0.85),),
    schedule=Schedule(
        decide_in_box=False, hold_max=2.0, hold_near=0.0, hold_queued=True, box_desired=True
    ),
    modelling=Modelling(interaction="always", follow_in_rollouts=True),
    budget=Budget(rollout_budget=432, approximation="factored"),
    terms=PAPER_OBJECTIVE,
    filters=(
        PassOrder(box_clear=False, enter_clear=True, until_revealed=True, hard_decel=FOLLOW_DECEL),
        FollowCap(follow_bounded=True),
        YieldToPeople(),
        SpeedLimits(),
        Dynamics(accel_limit=2.6, brake_limit=9.0),
    ),
    version="braid-11",
)
