"""The cost bound and the plan of a decision (braid_controller.budget)."""

from __future__ import annotations

import math

import pytest
from scenes import five_cars, tables

from braid_controller.policy import BraidController


def test_factored_core_fits_the_budget_and_takes_the_most_relevant_first():
    from braid_controller.budget import choose_core, relevance_order

    _, o = five_cars()
    ctl = BraidController(8.0, 0.7)
    agents, k, tab = tables(o, ctl)
    order = relevance_order(tab)
    # the ego at s = 30 on S; 28 / 20 m on E, 33 / 25 m on N (57 m to the entry):
    # the first car of each approach before the one behind it
    assert sorted(order) == [1, 2, 3, 4]
    assert order.index(1) < order.index(2) and order.index(3) < order.index(4)
    for budget in (2, 12, 72, 432):
        core = choose_core(tab.sizes, k, order, budget)
        assert k in core and math.prod(tab.sizes[j] for j in core) <= budget
        assert core == sorted([k, *order[: len(core) - 1]])  # a prefix: all sizes are 6
    assert choose_core((2, 1, 6, 1), 0, [2, 1, 3], 4) == [0, 1, 3]  # 6 skipped, 1s fit
    # one-option cars cost strand pairs: 2 rollouts x 55 pairs (11 strands) <= 12 x 10
    assert choose_core((2,) + (1,) * 20, 0, range(1, 21), 12) == list(range(11))
    from braid_controller.budget import sampled_core

    # sampling takes the ego and the seven most relevant, in index order
    assert sampled_core([9, 3, 1, 7, 2, 8, 6, 5, 4], 0) == [0, 1, 2, 3, 6, 7, 8, 9]


def test_the_plan_says_how_each_decision_is_formed():
    from braid_controller.budget import PAPER_BUDGET, Budget, fits_budget, sample_size

    _, o = five_cars()
    ctl = BraidController(8.0, 0.7)
    agents, k, tab = tables(o, ctl)
    plan = PAPER_BUDGET.plan(tab)  # 2 x 6^4 = 2,592 rollouts: exact at the paper's bound
    assert plan.method == "exact" and plan.exact and plan.core == (0, 1, 2, 3, 4)
    # five cars <= eight: everyone sampled
    sampled = Budget(rollout_budget=1000, approximation="sample").plan(tab)
    assert sampled.method == "sample" and not sampled.exact
    assert sampled.core == (0, 1, 2, 3, 4) and sampled.draws == sample_size(tab.sizes, 1000)
    fac = Budget().plan(tab)  # the recommended driver's: 432, factored
    assert fac.method == "factored" and fac.draws is None and len(fac.core) == 4
    assert fits_budget([tab.sizes[j] for j in fac.core], 432)
    pair = PAPER_BUDGET.plan(tab.subset([0, 1]))
    assert pair.method == "pair" and pair.exact
    with pytest.raises(ValueError, match="approximation"):
        Budget(approximation="guess")
    with pytest.raises(ValueError, match="rollout_budget"):
        Budget(rollout_budget=1)
