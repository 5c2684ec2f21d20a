"""Who a decision models and what it assumes of them (braid_controller.modelling)."""

from __future__ import annotations

import math

import numpy as np
from scenes import Line, obs_for

from braid_controller.catalogue import make_controller
from braid_controller.observation import EXECUTION, NEGOTIATION
from braid_controller.policy import BraidController


def test_paths_revealed_collapse_hypotheses():
    mv = [
        Line(0, (1.8, -50), (0, 1), lane="S"),
        Line(1, (50, 1.8), (-1, 0), lane="E"),
        Line(2, (50, 1.8), (0, -1), lane="E"),
        Line(3, (50, 1.8), (0, 1), lane="E"),
    ]
    ctl = BraidController(8.0, 0.7)
    negotiating = obs_for(0, [10, 10], [8, 8], [NEGOTIATION, NEGOTIATION], mv, ["S", "E"], [0, -1])
    assert len(ctl.agents(negotiating)[0][1].paths) == 3
    executing = obs_for(0, [10, 60], [8, 8], [NEGOTIATION, EXECUTION], mv, ["S", "E"], [0, 2])
    ag = ctl.agents(executing)[0][1]
    assert len(ag.paths) == 1 and ag.paths[0][0].index == 2
    assert len(ag.speeds) == 1  # it holds its speed in the junction
    # C3 sees the truth from the start
    c3 = make_controller("C3", 8.0, 0.7)
    truth = obs_for(
        0,
        [10, 10],
        [8, 8],
        [NEGOTIATION, NEGOTIATION],
        mv,
        ["S", "E"],
        [0, -1],
        true=np.array([0, 3]),
    )
    assert [p[0].index for p in c3.agents(truth)[0][1].paths] == [3]
    assert ctl.agents(truth)[0][1].paths != c3.agents(truth)[0][1].paths  # C2 ignores it


def test_vehicles_off_the_junction_are_left_out():
    mv = [Line(0, (1.8, -50), (0, 1), lane="S"), Line(1, (50, 1.8), (-1, 0), lane="E")]
    ctl = BraidController(8.0, 0.7)
    # vehicle 0 is SUMO traffic on another road: no approach lane, s = NaN
    o = obs_for(
        1, [math.nan, 10, 10], [5, 8, 8], [NEGOTIATION] * 3, mv, ["", "S", "E"], [-1, 0, -1]
    )
    agents, ego_at = ctl.agents(o)
    assert len(agents) == 2 and ego_at == 0 and agents[0].speeds[1][0] == 8.0
    assert ctl.decide(o) in (ctl.v_low, ctl.v_high)
    assert ctl.last.rollouts == 4


def test_rollout_accel_starts_every_vehicle_at_its_speed_now():
    from braid_controller.budget import Budget
    from braid_controller.modelling import Modelling

    mv = [Line(0, (1.8, -60), (0, 1), lane="S"), Line(1, (60, 1.8), (-1, 0), lane="E")]
    o = obs_for(0, [20.0, 15.0], [3.0, 0.0], [NEGOTIATION] * 2, mv, ["S", "E"], [0, -1])
    agents, k = BraidController(8.0, 0.7).agents(o)
    assert [a.v0 for a in agents] == [3.0, 0.0] and all(a.accel == 0.0 for a in agents)
    paper_accel = Modelling(interaction="never", follow_in_rollouts=False, rollout_accel=2.6)
    picked, _ = paper_accel.select(
        o, agents, k, budget=Budget(), horizon=10.0, length=4.7
    )
    assert [a.accel for a in picked] == [2.6, 2.6] and [a.v0 for a in picked] == [3.0, 0.0]
