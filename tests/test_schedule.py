"""When a vehicle decides (braid_controller.schedule)."""

from __future__ import annotations

import pytest
from scenes import Line, obs_for

from braid_controller.observation import EXECUTION, NEGOTIATION
from braid_controller.schedule import Schedule


def test_the_clock_is_due_on_the_first_call_and_every_period_after():
    clock = Schedule(decision_period=3).clock()
    assert [clock.due() for _ in range(7)] == [True, False, False, True, False, False, True]
    assert all(Schedule().clock().due() for _ in range(3))
    with pytest.raises(ValueError, match="decision_period"):
        Schedule(decision_period=0)


def test_the_paper_holds_in_the_box_and_a_schedule_may_decide_there():
    mv = [Line(0, (1.8, -50), (0, 1), lane="S"), Line(1, (50, 1.8), (-1, 0), lane="E")]
    inside = obs_for(0, [50.5, 10], [4, 8], [EXECUTION, NEGOTIATION], mv, ["S", "E"], [0, -1])
    before = obs_for(0, [20.0, 10], [4, 8], [NEGOTIATION] * 2, mv, ["S", "E"], [0, -1])
    assert Schedule().holds(inside) and not Schedule().holds(before)
    assert not Schedule(decide_in_box=True).holds(inside)
