"""Forming the belief of a decision (braid_controller.inference)."""

from __future__ import annotations

import numpy as np
import pytest
from scenes import Line, five_cars, obs_for, tables

from braid_controller.belief import beliefs, braid_classes, collision_probability, entropy
from braid_controller.catalogue import make_controller
from braid_controller.config import BraidConfig
from braid_controller.observation import NEGOTIATION
from braid_controller.policy import BraidController
from braid_controller.rollouts import build_rollouts

SAMPLED = {"rollout_budget": 2000, "approximation": "sample"}

def test_sampled_belief_approximates_exact_and_is_reproducible():
    _, o = five_cars()
    exact = BraidController(8.0, 0.7)
    exact.choose(o)
    sampled = make_controller("C2", 8.0, 0.7, SAMPLED)
    sampled.choose(o)
    assert exact.counts.approximate == 0 and sampled.counts.approximate == 1
    assert sampled.last.rollouts <= 2000
    assert np.allclose(sampled.last.entropy, exact.last.entropy, atol=0.1)
    again = make_controller("C2", 8.0, 0.7, SAMPLED)
    again.choose(o)  # the same state, controller and count: the same samples
    assert again.last.entropy == sampled.last.entropy and again.last.choice == sampled.last.choice


@pytest.mark.parametrize("clustering", [True, False])
def test_two_vehicle_decisions_equal_the_general_computation(clustering):
    from braid_controller.rollouts import rollouts_of

    mv, _ = five_cars()
    rng = np.random.default_rng(5)
    for trial in range(40):
        ego = trial % 2  # the ego first or second in the scene
        s = rng.uniform(10.0, 56.0, 2)
        v = rng.uniform(4.0, 10.0, 2)
        approach = ["S", "E"] if trial % 4 < 2 else ["S", "N"]
        o = obs_for(ego, s, v, [NEGOTIATION] * 2, mv, approach, [0, 0] if ego == 0 else [-1, 0])
        if ego == 1:
            o = obs_for(1, s, v, [NEGOTIATION] * 2, mv, approach[::-1], [-1, 0])
        ctl = BraidController(8.0, 0.7, BraidConfig(clustering=clustering))
        choice = ctl.choose(o)
        agents, k, tab = tables(o, ctl)
        ro = rollouts_of(tab)
        cls = braid_classes(*ro.expanded(), clustering=clustering)
        pnc = 1.0 - collision_probability(ro.d_min, 1.0, 3.0)
        bel = beliefs(cls.ids, cls.count, ro.weight, pnc, ro.ego_speed, 2)
        h = (entropy(bel[0]), entropy(bel[1]))
        assert ctl.last.entropy == pytest.approx(h, abs=1e-12)
        assert np.allclose(ctl.last.mass, bel.sum(axis=1), rtol=0, atol=1e-12)
        assert ctl.last.rollouts == ro.count and ctl.last.exact
        cost = (0.05 + 0.95 * h[0], 0.95 * h[1])
        assert choice == (ctl.v_low if cost[0] < cost[1] else ctl.v_high)


def test_a_lone_ego_decides_as_the_full_computation_does():
    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    o = obs_for(0, [30.0], [8.0], [NEGOTIATION], [north], ["S"], [0])
    fast = BraidController(8.0, 0.7)
    assert fast.choose(o) == 8.0
    agents, k = fast.agents(o)
    ro = build_rollouts(agents, k, north.projection_angle, horizon=10.0, dt=0.2)
    cls = braid_classes(*ro.expanded())
    bel = beliefs(cls.ids, cls.count, ro.weight, np.ones(ro.count), ro.ego_speed, 2)
    assert fast.last.rollouts == ro.count == 2 and fast.last.classes == cls.count == 1
    assert np.array_equal(fast.last.belief, bel)
    assert fast.last.entropy == (entropy(bel[0]), entropy(bel[1])) == (0.0, 0.0)


def test_ego_risk_counts_only_the_egos_own_collisions():
    from dataclasses import replace

    from braid_controller.modelling import Modelling
    from braid_controller.recipes import PAPER

    mv = [
        Line(0, (300, 300), (1, 0), length=120, entry=57, lane="X"),  # the ego, far away
        Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E"),
        Line(2, (-1.8, 60), (0, -1), length=120, entry=57, lane="N"),
    ]
    # the two others reach the point where their paths cross at the same time
    o = obs_for(0, [10.0, 50.0, 50.0], [8, 8, 8], [NEGOTIATION] * 3, mv, ["X", "E", "N"], [0, 1, 2])
    joint = BraidController(8.0, 0.7)
    joint.choose(o)
    ego_recipe = replace(PAPER, modelling=replace(PAPER.modelling, risk_pairs="ego"))
    ego_only = BraidController(8.0, 0.7, recipe=ego_recipe)
    ego_only.choose(o)
    assert (joint.last.mass < 0.9).all()  # the others' crossing weighs the joint mass
    assert np.allclose(ego_only.last.mass, 1.0)  # but is not the ego's risk
    assert ego_only.last.entropy == joint.last.entropy  # the belief is the paper's
    with pytest.raises(ValueError, match="risk_pairs"):
        Modelling(risk_pairs="mine")
