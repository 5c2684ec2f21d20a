"""Who passes first inside the junction box (braid_controller.history.box_order)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import Line, obs_for

from braid_controller.config import BraidConfig
from braid_controller.crossings import crossings
from braid_controller.history.box_order import BoxOrder
from braid_controller.observation import EXECUTION, NEGOTIATION

NORTH = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")  # crosses EAST at s = 60
EAST = Line(1, (-60, 0), (1, 0), length=120, entry=57, lane="W")
SOUTH = Line(2, (3.0, 60), (0, -1), length=120, entry=57, lane="N")  # beside NORTH, 3 m off


def box(s, v, zones=(EXECUTION, EXECUTION), ids=None):
    return obs_for(0, s, v, list(zones), [NORTH, EAST, SOUTH], ["S", "W"], [0, 1], ids=ids)


def test_bands_are_where_two_paths_come_close_enough_to_touch():
    cr = crossings((NORTH, EAST, SOUTH))
    assert cr.enter[0, 1] == pytest.approx(58.25) and cr.leave[0, 1] == pytest.approx(61.75)
    assert math.isnan(cr.enter[0, 2])  # 3 m apart all along: they never touch


def test_the_car_that_reaches_its_band_later_yields_and_the_other_goes():
    f = BoxOrder().build(BraidConfig())
    assert f(box([57.8, 57.0], [8.0, 8.0]), 8.0, None) == 8.0  # the ego is there first
    held = f(box([57.0, 58.0], [8.0, 8.0]), 8.0, None)  # the other is there first
    assert held == pytest.approx(math.sqrt(2 * 4.5 * (58.25 - 1.0 - 57.0)))
    # a tie at equal distance and speed: the lower id goes, the other yields
    tie = [57.2, 57.2], [6.0, 6.0]
    assert f(box(*tie, ids=["a", "b"]), 8.0, None) == 8.0
    assert f(box(*tie, ids=["b", "a"]), 8.0, None) < 8.0
    # the other is in its band: the ego yields even though it is faster
    assert f(box([57.0, 59.0], [9.0, 1.0]), 8.0, None) < 8.0
    # the ego is in its band already: it goes on; before the box the filter is off
    assert f(box([58.5, 57.0], [2.0, 9.0]), 8.0, None) == 8.0
    assert f(box([56.0, 57.5], [8.0, 8.0], zones=(NEGOTIATION, EXECUTION)), 8.0, None) == 8.0
    # the other is past the crossing: nothing to yield to
    assert f(box([57.0, 62.0], [8.0, 8.0]), 8.0, None) == 8.0


def test_a_car_that_would_arrive_after_the_other_has_cleared_passes_behind():
    f = BoxOrder().build(BraidConfig())
    # the other is in its band at 8 m/s, its rear clear of it in (61.75 - 59 + 4.7) / 8
    # = 0.93 s; the ego at 1 m/s is 1.25 s from its band: no need to brake
    assert f(box([57.0, 59.0], [1.0, 8.0]), 1.0, None) == 1.0
    assert f(box([57.0, 59.0], [4.0, 8.0]), 4.0, None) < 4.0  # at 4 m/s: 0.31 s, it yields


def test_a_merge_band_ends_at_the_box_exit():
    from braid_controller.geometry import Polyline

    # a path from the east that turns onto NORTH's line at (0, 5), inside the box
    # (NORTH's s = 65, its exit at 67), and runs on with it
    merge = Line(3, (60, 5), (-1, 0), length=120, entry=57, lane="E")
    merge.polyline = Polyline(np.array([[60.0, 5.0], [0.0, 5.0], [0.0, 120.0]]))
    cr = crossings((NORTH, EAST, SOUTH, merge))
    assert cr.leave[0, 3] == NORTH.exit_s  # not the end of the shared lane
    assert 62.0 < cr.enter[0, 3] < 65.0


def test_two_paths_onto_lanes_of_one_short_road_are_ordered_like_a_merge():
    """From two roads onto the two lanes of a 7.8 m road (3 m apart: they never
    touch): the whole box is their band, so that one goes after the other and
    nobody stands side by side where neither can change lanes. Onto a long road,
    or from one road's two lanes, nothing changes."""
    from braid_controller.crossings import SHORT_EXIT

    a = Line(0, (0, -60), (0, 1), length=60 + 7.8, entry=50, lane="S_0")  # exit_s 60
    b = Line(1, (3.0, -60), (0, 1), length=60 + 7.8, entry=50, lane="W_0")
    a.to_edge = b.to_edge = "short"
    cr = crossings((a, b))
    assert cr.enter[0, 1] == a.entry_s and cr.leave[0, 1] == a.exit_s
    assert cr.enter[1, 0] == b.entry_s
    long_a = Line(0, (0, -60), (0, 1), length=60 + SHORT_EXIT, entry=50, lane="S_0")
    long_b = Line(1, (3.0, -60), (0, 1), length=60 + SHORT_EXIT, entry=50, lane="W_0")
    long_a.to_edge = long_b.to_edge = "long"
    assert math.isnan(crossings((long_a, long_b)).enter[0, 1])
    c = Line(0, (0, -60), (0, 1), length=67.8, entry=50, lane="S_0")
    d = Line(1, (3.0, -60), (0, 1), length=67.8, entry=50, lane="S_1")  # the same road
    c.to_edge = d.to_edge = "short"
    assert math.isnan(crossings((c, d)).enter[0, 1])
    e = Line(0, (0, -60), (0, 1), length=67.8, entry=50, lane="S_0")  # no to_edge known
    f = Line(1, (3.0, -60), (0, 1), length=67.8, entry=50, lane="W_0")
    assert math.isnan(crossings((e, f)).enter[0, 1])
