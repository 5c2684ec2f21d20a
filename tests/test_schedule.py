"""When a vehicle decides (braid_controller.schedule)."""

from __future__ import annotations

import numpy as np
import pytest
from scenes import Line, obs_for

from braid_controller.observation import EXECUTION, NEGOTIATION
from braid_controller.schedule import PAPER_SCHEDULE, Schedule


def test_the_clock_is_due_on_the_first_call_and_every_period_after():
    clock = Schedule(decision_period=3, hold_max=0.0).clock()
    assert [clock.due() for _ in range(7)] == [True, False, False, True, False, False, True]
    assert all(PAPER_SCHEDULE.clock().due() for _ in range(3))
    with pytest.raises(ValueError, match="decision_period"):
        Schedule(decision_period=0)


def test_the_paper_holds_in_the_box_and_a_schedule_may_decide_there():
    mv = [Line(0, (1.8, -50), (0, 1), lane="S"), Line(1, (50, 1.8), (-1, 0), lane="E")]
    inside = obs_for(0, [50.5, 10], [4, 8], [EXECUTION, NEGOTIATION], mv, ["S", "E"], [0, -1])
    before = obs_for(0, [20.0, 10], [4, 8], [NEGOTIATION] * 2, mv, ["S", "E"], [0, -1])
    assert PAPER_SCHEDULE.holds(inside) and not PAPER_SCHEDULE.holds(before)
    assert not Schedule(decide_in_box=True).holds(inside)


def test_a_hold_schedule_decides_when_the_situation_changes_and_holds_otherwise():
    from braid_controller.decision import Decision

    mv = [
        Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S"),
        Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E"),
    ]

    def obs(t, s_ego=20.0, others=((10.0, 8.0),)):
        s = [s_ego] + [x for x, _ in others]
        v = [8.0] + [x for _, x in others]
        known = [0] + [-1] * len(others)
        o = obs_for(0, s, v, [NEGOTIATION] * len(s), mv, ["S"] + ["E"] * len(others), known)
        o.scene.time = t
        return o

    safe = Decision((4.0, 8.0), (0.0, 0.0), (0.05, 0.0), 8.0, mass=np.ones(2))
    clock = Schedule(hold_max=1.0, hold_near=20.0, hold_queued=False).clock()
    assert clock.due(obs(0.0), None)  # the first call decides
    assert not clock.due(obs(0.1), safe) and clock.held == 1  # nothing changed: held
    assert clock.due(obs(0.2, others=((10.0, 0.0),)), safe)  # the other car stopped
    assert clock.due(obs(0.3, others=((10.0, 0.0), (5.0, 8.0))), safe)  # a new car
    assert not clock.due(obs(0.4, others=((10.0, 0.0), (5.0, 8.0))), safe)
    assert clock.due(obs(1.3, others=((10.0, 0.0), (5.0, 8.0))), safe)  # 1 s has passed
    risky = Decision((4.0, 8.0), (0.0, 0.0), (0.05, 0.0), 8.0, mass=np.array([0.2, 0.3]))
    # a risky option alone does not re-decide: the filters act on it every step
    assert not clock.due(obs(1.4, others=((10.0, 0.0), (5.0, 8.0))), risky)
    near = obs(1.5, s_ego=40.0, others=((10.0, 0.0), (5.0, 8.0)))  # 17 m from the entry
    assert clock.due(near, safe) and clock.due(near, safe)  # near the line: every call
    with pytest.raises(ValueError, match="hold_max"):
        Schedule(hold_max=-1.0)


def test_a_queued_car_keeps_its_command_until_it_is_first_on_its_lane():
    from braid_controller.decision import Decision

    mv = [
        Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S"),
        Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E"),
    ]

    def obs(t, s_lead, zone_lead=NEGOTIATION, cross_v=8.0):
        # ego (S, 45 m: near its entry) behind a leader on S; a crossing car on E
        o = obs_for(
            0,
            [45.0, s_lead, 30.0],
            [5.0, 5.0, cross_v],
            [NEGOTIATION, zone_lead, NEGOTIATION],
            mv,
            ["S", "S", "E"],
            [0, -1, -1],
        )
        o.scene.time = t
        return o

    safe = Decision((4.0, 8.0), (0.0, 0.0), (0.05, 0.0), 8.0, mass=np.ones(2))
    sched = Schedule(hold_max=1.0, hold_near=20.0, hold_queued=True)
    clock = sched.clock()
    assert clock.due(obs(0.0, 52.0), None)  # the first call decides
    # behind its leader: held though it is near the line and the crossing car stopped
    assert not clock.due(obs(0.1, 52.5, cross_v=0.0), safe)
    assert not clock.due(obs(0.5, 54.0), safe) and clock.held == 2
    assert clock.due(obs(1.0, 55.0), safe)  # hold_max has passed: decides once
    assert not clock.due(obs(1.1, 55.5), safe)
    # the leader entered the junction: the ego is first, near the line: every call
    assert clock.due(obs(1.2, 58.0, EXECUTION), safe)
    assert clock.due(obs(1.3, 58.5, EXECUTION), safe)
    # without hold_queued the same car decides every call near the line
    plain = Schedule(hold_max=1.0, hold_near=20.0, hold_queued=False).clock()
    assert plain.due(obs(0.0, 52.0), None) and plain.due(obs(0.1, 52.5), safe)
    with pytest.raises(ValueError, match="hold_queued"):
        Schedule(hold_queued=1)


def test_a_queued_car_keeps_up_at_its_desired_speed():
    from braid_controller.catalogue import make_controller

    mv = [
        Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S"),
        Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E"),
    ]

    def obs(t, s_ego, s_lead):
        o = obs_for(
            0,
            [s_ego, s_lead, 50.0],
            [8.0, 8.0, 8.0],
            [NEGOTIATION] * 3,
            mv,
            ["S", "S", "E"],
            [0, -1, -1],
        )
        o.scene.time = t
        return o

    ctl = make_controller("C7", 8.0, 0.7)
    ctl.decide(obs(0.0, 30.0, 45.0))  # the first call decides, whatever it chooses
    ctl.command = ctl.v_low  # say it chose the lower speed
    ctl.decide(obs(0.1, 30.8, 45.8))  # queued behind the car ahead: no decision
    assert ctl.counts.decisions == 1 and ctl.command == ctl.v_high


def test_box_desired_drives_at_the_desired_speed_in_the_box_without_deciding():
    from braid_controller.catalogue import make_controller

    with pytest.raises(ValueError, match="box_desired"):
        Schedule(box_desired=1)
    mv = [Line(0, (1.8, -50), (0, 1), lane="S"), Line(1, (50, 1.8), (-1, 0), lane="E")]
    inside = obs_for(0, [50.5, 10], [4, 8], [EXECUTION, NEGOTIATION], mv, ["S", "E"], [0, -1])
    c8 = make_controller("C8", 8.0, 0.7)
    c8.command = 4.0  # as if it had entered at its slow option
    assert c8.decide(inside) == 8.0 and c8.counts.decisions == 0
    c7 = make_controller("C7", 8.0, 0.7)  # C7 decides in the box
    c7.decide(inside)
    assert c7.counts.decisions == 1
    paper = make_controller("C2", 8.0, 0.7)  # the paper holds the entry command
    paper.command = 4.0
    assert paper.decide(inside) == 4.0 and paper.counts.decisions == 0


def test_the_verdict_is_one_answer_per_call():
    from braid_controller.schedule import Verdict

    mv = [Line(0, (1.8, -50), (0, 1), lane="S"), Line(1, (50, 1.8), (-1, 0), lane="E")]
    inside = obs_for(0, [50.5, 10], [4, 8], [EXECUTION, NEGOTIATION], mv, ["S", "E"], [0, -1])
    before = obs_for(0, [20.0, 10], [8, 8], [NEGOTIATION, NEGOTIATION], mv, ["S", "E"], [0, -1])
    assert PAPER_SCHEDULE.clock().verdict(inside, None) is Verdict.HOLD
    assert Schedule().clock().verdict(inside, None) is Verdict.DESIRED  # box_desired
    assert Schedule(decide_in_box=True).clock().verdict(inside, None) is Verdict.DECIDE
    assert PAPER_SCHEDULE.clock().verdict(before, None) is Verdict.DECIDE
    # an inattentive car (w = 1) never decides and is not counted as holding
    lazy = PAPER_SCHEDULE.clock(always_desired=True)
    assert lazy.verdict(before, None) is Verdict.DESIRED and lazy.calls == 0
    # between decision periods the command is held
    slow = Schedule(decision_period=2, hold_max=0.0).clock()
    assert [slow.verdict(before, None) for _ in range(3)] == [
        Verdict.DECIDE,
        Verdict.HOLD,
        Verdict.DECIDE,
    ]
