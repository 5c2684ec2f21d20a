"""The cost bound of one decision, and how a decision is made within it.

Enumerating every option combination of k vehicles costs 2 x 6^(k-1) rollouts,
and each rollout's braid and distance cost grows with its strand pairs. A
:class:`Budget` bounds both (:func:`fits_budget`) and :meth:`Budget.plan` picks
how the belief of one decision is formed (carried out by
:mod:`braid_controller.inference`):

* ``"alone"``: the ego models nobody else (no rollouts needed);
* ``"pair"``: the ego and one other vehicle: the pair tables are the exact
  belief (B_2 is the integers);
* ``"exact"``: every combination fits the bound and is enumerated;
* above the bound, ``"sample"``: the ego and the seven most relevant others
  (:func:`relevance_order`) sampled within the bound, the rest through their
  pairs with the ego; or ``"factored"``: an exact core of the most relevant
  vehicles that fits the bound, the rest through their pairs with the ego
  (:mod:`braid_controller.factored` says what that leaves out).

Only this module decides whether a decision is exact; the rest of the
controller reads the :class:`Plan`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .interaction import DEFAULT_REACH
from .rollouts import OptionTables

#: How a decision above the budget is made (Budget.approximation).
APPROXIMATIONS = ("sample", "factored")

#: A rollout's braid and distance cost grows with its strand pairs: a budget of
#: R rollouts allows R x this many (rollout, strand pair) evaluations, what five
#: vehicles cost at the budget. Without it a 2,592-rollout decision with 12
#: strands (most of them cars in the box, one option each) cost 30 ms, three
#: times a five-car one (a C2 flow run at 600 veh/h per approach).
PAIRS_AT_BUDGET = 10

#: The "sample" approximation samples the ego and at most this many - 1 others,
#: the most relevant; the rest enter through their pair factors. Sampling everyone
#: kept the draws within the bound but not the pair tables, which grow with the
#: square of the cars (a C6 run at 600 veh/h, about 19 cars modelled, ran at
#: half the speed of the factored approximation); on recorded C2 states with 9-11
#: cars this cap agreed with exact enumeration as often as sampling everyone,
#: within the sampling noise (EXPERIMENTS.md).
SAMPLED_VEHICLES = 8


def strand_pairs(n: int) -> int:
    """Strand pairs of n strands (at least 1, so that a lone strand costs its rollouts)."""
    return max(n * (n - 1) // 2, 1)


def fits_budget(sizes: Sequence[int], budget: int) -> bool:
    """Whether enumerating options ``sizes`` (per vehicle) fits a budget of
    ``budget`` rollouts: at most that many rollouts, and at most
    ``budget * PAIRS_AT_BUDGET`` rollouts times strand pairs."""
    rollouts = math.prod(sizes)
    return rollouts <= budget and rollouts * strand_pairs(len(sizes)) <= budget * PAIRS_AT_BUDGET


def sample_size(sizes: Sequence[int], budget: int) -> int:
    """Rollouts a sampled decision over options ``sizes`` builds at most within
    ``budget``: the budget, fewer when the strands have more pairs than
    :data:`PAIRS_AT_BUDGET` (the same bound as :func:`fits_budget`)."""
    return max(min(budget, budget * PAIRS_AT_BUDGET // strand_pairs(len(sizes))), 1)


def draws_for(sizes: Sequence[int], budget: int | None) -> int | None:
    """Rollouts to sample for options ``sizes`` (None: they fit ``budget`` and
    are enumerated; a budget of None never samples)."""
    if budget is None or fits_budget(sizes, budget):
        return None
    return sample_size(sizes, budget)


def relevance_order(tab: OptionTables, reach: float = DEFAULT_REACH) -> list[int]:
    """The vehicles other than the ego, most relevant first: by the first sample
    at which, under some pair of options, its footprint centre comes within
    ``reach`` m of the ego's (the interaction set's conflict reach; never:
    last), then by the closest such approach, then by index. Computed on the
    option tables, so it needs nothing of the junction's geometry but the paths
    already sampled."""
    e = tab.rows(tab.ego)
    ego_c = tab.C[e]  # (K_ego, T)
    T = ego_c.shape[1]
    others = [j for j in range(len(tab.sizes)) if j != tab.ego]
    if not others:
        return []
    # every other vehicle's rows in one table (a loop per vehicle cost ~0.6 ms a
    # decision in standing queues); min and argmax are exact, so the keys are
    # what the loop gave
    rows = np.r_[0 : e.start, e.stop : tab.row_starts[-1]]  # the others', in index order
    d = np.abs(ego_c[:, None, :] - tab.C[rows][None])  # (K_ego, rows, T)
    close = d < reach
    first = np.where(close.any(axis=2), np.argmax(close, axis=2), T).min(axis=0)
    least = d.min(axis=(0, 2))
    at = np.concatenate(([0], np.cumsum([tab.sizes[j] for j in others])[:-1]))
    firsts = np.minimum.reduceat(first, at).tolist()
    leasts = np.minimum.reduceat(least, at).tolist()
    key = sorted(zip(firsts, leasts, others, strict=True))
    return [j for *_, j in key]


def sampled_core(order: Sequence[int], ego: int, limit: int = SAMPLED_VEHICLES) -> list[int]:
    """The core the "sample" approximation samples: the ego and the ``limit - 1``
    most relevant others of ``order``, in increasing index order."""
    return sorted([ego, *list(order)[: limit - 1]])


def choose_core(sizes: Sequence[int], ego: int, order: Sequence[int], budget: int) -> list[int]:
    """The ego and, in ``order`` (most relevant first), every vehicle whose
    options still fit: the core's enumeration stays within ``budget``
    (:func:`fits_budget`: rollouts, and rollouts times strand pairs; a vehicle
    that does not fit is skipped, a later smaller one may still fit). Returned
    in increasing index order."""
    core = [ego]
    for j in order:
        if j != ego and fits_budget([sizes[i] for i in (*core, j)], budget):
            core.append(j)
    return sorted(core)


class Plan(NamedTuple):  # a tuple: made once per decision, cheaper than a dataclass
    """How one decision's belief is formed: ``method`` ("alone", "pair",
    "exact", "sample" or "factored"), the ``core`` vehicles (indices into the
    option tables, the ego among them) whose joint braid is enumerated or
    sampled, and ``draws``: rollouts sampled for the core (None: enumerated).
    Vehicles outside the core enter through their pairs with the ego."""

    method: str
    core: tuple[int, ...]
    draws: int | None = None

    @property
    def exact(self) -> bool:
        """Every option combination enumerated: the belief is exact."""
        return self.method in ("alone", "pair", "exact")


@dataclass(frozen=True)
class Budget:
    """The cost bound of a decision. Defaults: the recommended driver's
    (``braid``); the paper's is :data:`PAPER_BUDGET`.

    rollout_budget: every combination of the others' options is enumerated
        while they fit this many rollouts (2 x 6^(k-1) for k vehicles) and the
        rollouts times strand pairs fit ten times it (what five cars cost at
        2592: :func:`fits_budget`); above it the decision is approximated within
        that bound. 432 = k = 4 exact (the recommended driver: its screening on
        turning flows, EXPERIMENTS.md "C12"); 2592 = k = 5 exact (the paper's
        conditions: the paper's scenarios, k <= 4, are always exact).
    approximation: above the budget, "factored" (an exact core of the most
        relevant vehicles that fits the bound, every other vehicle through its
        pair with the ego) or "sample" (combinations of the options of the ego
        and the seven most relevant others drawn by their probabilities, the
        same for both ego speeds, as many as the bound allows, with a
        bias-corrected entropy; any further vehicle through its pair with the
        ego). Both cost about the same; sampling agreed more often with exact
        enumeration on recorded flow states up to eight cars, the two alike
        beyond (EXPERIMENTS.md).
    """

    rollout_budget: int = 432
    approximation: str = "factored"

    def __post_init__(self) -> None:
        if not (isinstance(self.rollout_budget, int) and self.rollout_budget >= 2):
            raise ValueError("Budget: rollout_budget must be an integer >= 2 (rollouts)")
        if self.approximation not in APPROXIMATIONS:
            raise ValueError(f"Budget: approximation must be one of {APPROXIMATIONS}")

    def over(self, option_count: int) -> bool:
        """Whether ``option_count`` rollouts exceed the budget (rollouts alone)."""
        return option_count > self.rollout_budget

    def plan(self, tab: OptionTables) -> Plan:
        """How the decision over option tables ``tab`` is made (see the module)."""
        n, budget = len(tab.sizes), self.rollout_budget
        everyone = tuple(range(n))
        if n == 1:
            return Plan("alone", everyone)
        if n == 2:
            return Plan("pair", everyone)
        if fits_budget(tab.sizes, budget):
            return Plan("exact", everyone)
        if self.approximation == "factored":
            core = choose_core(tab.sizes, tab.ego, relevance_order(tab), budget)
        elif n > SAMPLED_VEHICLES:  # "sample": the most relevant cars
            core = sampled_core(relevance_order(tab), tab.ego)
        else:
            core = list(everyone)
        sizes = [tab.sizes[j] for j in core]
        return Plan(self.approximation, tuple(core), draws_for(sizes, budget))


#: The paper's conditions' bound: five cars exact, sampled above (C1-C5).
PAPER_BUDGET = Budget(rollout_budget=2592, approximation="sample")
