"""The controller composed from its recipe (braid_controller.policy)."""

from __future__ import annotations

import numpy as np
import pytest
from scenes import Line, five_cars, obs_for

from braid_controller.catalogue import make_controller
from braid_controller.observation import EXECUTION, NEGOTIATION
from braid_controller.policy import BraidController
from braid_controller.schedule import Schedule


def test_execution_zone_holds_entry_speed():
    mv = [Line(0, (1.8, -50), (0, 1), lane="S"), Line(1, (50, 1.8), (-1, 0), lane="E")]
    ctl = BraidController(8.0, 0.7)
    ctl.command = 4.0  # it slowed down before the junction
    o = obs_for(0, [50.5, 10], [4, 8], [EXECUTION, NEGOTIATION], mv, ["S", "E"], [0, -1])
    assert ctl.decide(o) == 4.0
    assert ctl.stats()["decisions"] == 0


def test_farther_vehicle_yields_in_a_synthetic_conflict():
    """Two straight crossing paths meeting at (0, 0); the ego is farther from it.
    Going on at v_high would meet the other there; the entropy favours slowing."""
    ego_path = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")
    other = Line(1, (60, 0), (-1, 0), length=120, entry=57, lane="E")
    ctl = BraidController(8.0, 0.7)
    o = obs_for(
        0, [24.0, 28.0], [8, 8], [NEGOTIATION, NEGOTIATION], [ego_path, other], ["S", "E"], [0, -1]
    )
    u = ctl.decide(o)
    assert ctl.last is not None and ctl.last.rollouts == 4
    assert u == ctl.v_low
    assert ctl.last.entropy[0] < ctl.last.entropy[1]


def test_co_simulation_c2_farther_vehicle_yields_c1_collides(paper_junction):
    from sumo_net.runtime import VehicleSpec, run

    # equal speeds; b starts 6 m further back, so it is clearly the farther one
    def specs(cond):
        ctl_a = make_controller(cond, 8.0, 0.7)
        ctl_b = make_controller(cond, 8.0, 0.7)
        return (
            ctl_a,
            ctl_b,
            [
                VehicleSpec("a", ("S2C", "C2N"), ctl_a, 8.0, depart_pos=6.0),
                VehicleSpec("b", ("E2C", "C2W"), ctl_b, 8.0, depart_pos=0.0),
            ],
        )

    _, ctl_b, sp = specs("C2")
    r = run(paper_junction, sp)
    assert r.collisions == [] and r.sumo_collisions == []
    assert ctl_b.stats()["chose_low"] >= 1
    # C1 with equal arrival times at the conflict collides
    _, _, sp1 = specs("C1")
    sp1[0].depart_pos = 0.0
    r1 = run(paper_junction, sp1)
    assert len(r1.collisions) == 1


def test_decision_period_holds_between_decisions():
    ego_path = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")
    other = Line(1, (60, 0), (-1, 0), length=120, entry=57, lane="E")
    ctl = make_controller("C2", 8.0, 0.7, {"decision_period": 3})
    o = obs_for(
        0, [24.0, 28.0], [8, 8], [NEGOTIATION, NEGOTIATION], [ego_path, other], ["S", "E"], [0, -1]
    )
    for _ in range(7):
        ctl.decide(o)
    assert ctl.stats()["decisions"] == 3  # calls 1, 4, 7
    with pytest.raises(ValueError, match="decision_period"):
        Schedule(decision_period=0)


def test_factored_decision_reports_itself_and_is_reproducible(caplog, monkeypatch):
    import braid_controller.policy as policy

    monkeypatch.setattr(policy, "_WARNED", [False])
    _, o = five_cars()
    exact = BraidController(8.0, 0.7)
    exact.choose(o)
    assert exact.last.exact and exact.last.modelled == 5
    cfg = {"rollout_budget": 432, "approximation": "factored"}
    fac = make_controller("C2", 8.0, 0.7, cfg)
    fac.choose(o)
    assert not fac.last.exact and fac.counts.approximate == 1 and fac.last.belief is None
    # a core of four (432 rollouts) and the fifth car's 2 x 6 option pairs
    assert fac.last.rollouts == 432 + 12
    assert fac.last.choice == exact.last.choice
    # the factored entropy leaves out the order in which the ego meets the fifth car
    assert np.all(np.asarray(fac.last.entropy) <= np.asarray(exact.last.entropy) + 1e-9)
    again = make_controller("C2", 8.0, 0.7, cfg)
    again.choose(o)
    assert again.last.entropy == fac.last.entropy and np.array_equal(again.last.mass, fac.last.mass)
    # the log says so once per process, not per decision
    said = [r for r in caplog.records if "exceeds the rollout budget" in r.getMessage()]
    assert len(said) == 1 and said[0].levelname == "WARNING"


def test_two_left_turners_with_equal_arrival_times_c6_safe_c1_collides(paper_junction):
    """S->W and E->S both turn left, same speed, same distance: the symmetric case
    where both braid cars used to keep v_high into the box."""
    from sumo_net.runtime import VehicleSpec, run

    def specs(cond):
        return [
            VehicleSpec("a", ("S2C", "C2W"), make_controller(cond, 8.0, 0.7), 8.0),
            VehicleSpec("b", ("E2C", "C2S"), make_controller(cond, 8.0, 0.7), 8.0),
        ]

    r1 = run(paper_junction, specs("C1"))
    assert r1.collisions or r1.sumo_collisions
    r6 = run(paper_junction, specs("C6"))
    assert r6.collisions == [] and r6.sumo_collisions == []
    assert set(r6.arrival_time) == {"a", "b"}  # nobody waits for good


def test_the_recommended_driver_drives_cars_through_a_junction(paper_junction):
    """The recipe users run (``braid``), built by name as a scenario builds it,
    on real SUMO: three cars whose paths cross, two left-turners among them, all
    arrive without collision, each having decided, and within twice its
    free-flow time."""
    from braid_controller.catalogue import RECOMMENDED, recipe
    from braid_controller.recipes import BRAID
    from sumo_net.runtime import VehicleSpec, run

    assert recipe(RECOMMENDED) is BRAID
    routes = {"a": ("S2C", "C2W"), "b": ("E2C", "C2S"), "c": ("N2C", "C2S")}
    cars = {v: make_controller(RECOMMENDED, 8.0, 0.7) for v in routes}
    res = run(paper_junction, [VehicleSpec(v, r, cars[v], 8.0) for v, r in routes.items()])
    assert res.collisions == [] and res.sumo_collisions == [] and not res.timeout
    assert set(res.arrival_time) == set(routes)
    assert all(c.stats()["decisions"] > 0 for c in cars.values())
    free = max(paper_junction.movement(*r).length for r in routes.values()) / 8.0
    assert res.max_time_to_destination < 2 * free


def test_observers_see_every_decision_and_every_filter_step_while_registered():
    from braid_controller.observers import DecisionObserver, watching

    _, o = five_cars()
    seen, steps = [], []

    class Watch(DecisionObserver):
        def decided(self, controller, obs, speed):
            seen.append((controller, speed, controller.last.choice))

        def commanded(self, controller, obs, trace, speed):
            steps.append((controller, [type(s.filter).__name__ for s in trace], trace, speed))

    ctl = make_controller("braid", 8.0, 0.7)
    with watching(Watch()):
        u = ctl.decide(o)
    assert len(seen) == 1 and seen[0][0] is ctl and seen[0][1] == seen[0][2]
    (c, names, trace, speed), = steps
    assert c is ctl and speed == u and len(names) == len(ctl.filters) == 5
    assert trace[0].before == ctl.command and trace[-1].after == u
    assert all(a.after == b.before for a, b in zip(trace, trace[1:], strict=False))
    ctl.decide(o)  # no longer registered: nothing recorded
    assert len(seen) == 1 and len(steps) == 1


def test_what_if_decides_under_another_recipe_without_touching_the_original():
    from dataclasses import replace

    from braid_controller.budget import Budget

    _, o = five_cars()
    ctl = make_controller("C2", 8.0, 0.7)
    ctl.choose(o)
    exact = ctl.last
    other = ctl.what_if(replace(ctl.recipe, budget=Budget(432, "factored")))
    other.choose(o)
    assert not other.last.exact and exact.exact and ctl.last is exact
    assert ctl.counts.decisions == 1 and other.counts.decisions == 2
