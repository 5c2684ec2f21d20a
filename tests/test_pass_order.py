"""The order of passage (braid_controller.pass_order)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import Line, obs_for

from braid_controller.config import BraidConfig
from braid_controller.crosswalks import STOP_GAP as PEOPLE_STOP_GAP
from braid_controller.crosswalks import CrossingMap, Crosswalks, People
from braid_controller.observation import EXECUTION, NEGOTIATION
from braid_controller.pass_order import STOP_MARGIN, OrderKeys, PassOrder

NORTH = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")  # crosses EAST at s = 60
EAST = Line(1, (-60, 0), (1, 0), length=120, entry=57, lane="W")
NORTH2 = Line(2, (3.0, -60), (0, 1), length=120, entry=57, lane="S2")  # beside NORTH

N, E = NORTH, EAST
LEN = BraidConfig().vehicle_length
# EAST's band around the crossing with NORTH (Crossings, TOUCH = 1.8 m)
BAND_IN, BAND_OUT = 58.25, 61.75


#: The order's settings these tests were written for (the historical C9's, with
#: every later option off); each test turns on what it is about. The defaults
#: are the recommended driver's (test_the_defaults_are_the_recommended_drivers).
C9_ORDER = dict(box_clear=True, until_revealed=False, hard_decel=math.inf)


def _order(**kw) -> PassOrder:
    return PassOrder(**{**C9_ORDER, **kw})


def test_the_defaults_are_the_recommended_drivers():
    from braid_controller.recipes import BRAID

    (order,) = [p for p in BRAID.filters if isinstance(p, PassOrder)]
    assert order == PassOrder()



def scene(s, v, zones=None, ids=None, lanes=("S", "W"), known=None):
    n = len(s)
    zones = zones or [EXECUTION if x >= 57 else NEGOTIATION for x in s]
    known = known if known is not None else [-1] * n
    return obs_for(0, s, v, list(zones), [NORTH, EAST, NORTH2], list(lanes), known, ids=ids)


def f():
    return _order().build(BraidConfig())


def test_the_nearer_car_goes_and_the_later_one_slows_to_pass_behind():
    # the ego (N) 20 m from the entry, the other (E) 10 m: the other goes first
    u = f()(scene([37.0, 47.0], [8.0, 8.0], known=[0, -1]), 8.0, None)
    t_clear = (BAND_OUT - 47.0 + LEN) / 8.0
    assert u == pytest.approx((BAND_IN - 37.0) / (t_clear + 0.5))
    assert 0 < u < 8.0
    # the ego is the nearer one: it goes at its command
    assert f()(scene([47.0, 37.0], [8.0, 8.0], known=[0, -1]), 8.0, None) == 8.0


def test_an_earlier_car_that_stands_holds_the_later_one_before_the_entry():
    # the other stands 1 m before the entry (1 s at CRAWL), the ego 2.3 s away
    u = f()(scene([50.0, 56.0], [3.0, 0.0], known=[0, -1]), 8.0, None)
    assert u == pytest.approx(math.sqrt(2 * 3.0 * (57.0 - STOP_MARGIN - 50.0)))  # commit_decel
    # the ego 0.7 s away at its speed now goes first
    assert f()(scene([50.0, 56.0], [10.0, 0.0], known=[0, -1]), 8.0, None) == 8.0
    assert f()(scene([56.0, 56.8], [0.0, 0.0], known=[0, -1]), 8.0, None) == 0.0


def test_the_first_car_of_each_lane_goes_before_the_cars_queued_behind():
    # the other is nearer but second on its lane (a car of lane W ahead of it):
    # the ego, first on its own lane, goes before it
    o = obs_for(
        0,
        [45.0, 50.0, 56.0],
        [8.0, 6.0, 0.0],
        [NEGOTIATION] * 3,
        [NORTH, EAST, NORTH2],
        ["S", "W", "W"],
        [0, -1, -1],
    )
    keys = OrderKeys(o.scene)
    assert list(keys.rank) == [1, 2, 1]
    assert keys.earlier(0, 1) and keys.earlier(2, 0)


def test_a_car_in_its_band_or_past_the_crossing_is_not_held():
    # the ego is in its band: committed, it goes on whatever the order
    assert f()(scene([59.0, 58.9], [8.0, 8.0], known=[0, 1]), 8.0, None) == 8.0
    # the other's rear has left its band: nothing to yield to
    assert f()(scene([50.0, BAND_OUT + LEN + 0.1], [8.0, 8.0], known=[0, 1]), 8.0, None) == 8.0
    # the other is in its band (committed) although the ego is deeper in the box
    u = f()(scene([57.5, 58.5], [8.0, 8.0], known=[0, 1]), 8.0, None)
    assert u < 8.0


def test_paths_that_do_not_meet_do_not_wait_for_each_other():
    o = scene([50.0, 55.0], [8.0, 0.0], lanes=("S", "S2"), known=[0, 2])
    assert f()(o, 8.0, None) == 8.0


def test_every_car_derives_the_same_order():
    o = scene([50.0, 50.0], [8.0, 8.0], ids=["a", "b"], known=[0, -1])
    keys = OrderKeys(o.scene)
    assert keys.earlier(0, 1) and not keys.earlier(1, 0)  # a tie: by id
    with pytest.raises(ValueError, match="order_gap"):
        _order(order_gap=-1.0)


def test_a_car_that_cannot_stop_comfortably_goes_first_whatever_the_order():
    # the ego stands 1 m before the entry (first in the order: 1 s at CRAWL); the
    # other is 1.2 s away at 10 m/s, 12 m before its band: braking at 3 m/s^2 it
    # would need 16.7 m, so it is committed and the ego waits for it
    o = scene([56.0, 46.25], [0.0, 10.0], known=[0, -1])
    keys = OrderKeys(o.scene)
    assert keys.earlier(0, 1)
    assert f()(o, 8.0, None) < 8.0
    # without commitment by braking (inf) the order alone decides: the ego goes
    g = _order(commit_decel=math.inf).build(BraidConfig())
    assert g(o, 8.0, None) == 8.0
    with pytest.raises(ValueError, match="commit_decel"):
        _order(commit_decel=0.0)


def test_a_car_waits_before_the_box_while_an_earlier_one_in_it_has_not_cleared():
    # the other is in the box, moving, 1 m before its band; the ego 5 m before the entry
    o = scene([52.0, 57.25], [6.0, 6.0], known=[0, 1])
    u = f()(o, 8.0, None)
    assert u == pytest.approx(math.sqrt(2 * 3.0 * (57.0 - STOP_MARGIN - 52.0)))
    # without box_clear it times its arrival at its band to pass behind instead
    g = _order(box_clear=False, enter_clear=False).build(BraidConfig())
    t_clear = (BAND_OUT - 57.25 + LEN) / 6.0
    assert g(o, 8.0, None) == pytest.approx((BAND_IN - 52.0) / (t_clear + 0.5))


def test_with_enter_clear_alone_a_car_times_its_entry_behind_one_moving_in_the_box():
    """C10 (box_clear off, enter_clear on): behind an earlier car moving in the
    box a car times its arrival at the entry for when that car has cleared,
    instead of keeping able to stop there and starting from a crawl; if that
    car stands, it stops before the entry all the same."""
    from braid_controller.catalogue import recipe

    (order,) = [p for p in recipe("C10").filters if isinstance(p, PassOrder)]
    assert not order.box_clear and order.enter_clear
    g = order.build(BraidConfig())
    o = scene([52.0, 57.25], [6.0, 6.0], known=[0, 1])
    t_clear = (BAND_OUT - 57.25 + LEN) / 6.0
    timed = min((BAND_IN - 52.0) / (t_clear + 0.5), (57.0 - STOP_MARGIN - 52.0) / t_clear)
    assert g(o, 8.0, None) == pytest.approx(timed)
    # with box_clear it would keep able to stop at the entry (and then start from a crawl)
    assert f()(o, 8.0, None) == pytest.approx(math.sqrt(2 * 3.0 * (57.0 - STOP_MARGIN - 52.0)))
    o = scene([52.0, 57.25], [6.0, 0.0], known=[0, 1])
    assert g(o, 8.0, None) == pytest.approx(math.sqrt(2 * 3.0 * (57.0 - STOP_MARGIN - 52.0)))


def test_a_car_standing_close_to_its_band_is_not_committed():
    # an east path whose box starts at 58 m, its band at 58.25 m; both cars stand
    # 0.1 m before their entries (a tie, the ego "a" first): the other, 0.35 m
    # before its band, has stopped and is not committed, so the ego goes
    east = Line(1, (-60, 0), (1, 0), length=120, entry=58, lane="W")
    o = obs_for(
        0,
        [56.9, 57.9],
        [0.0, 0.0],
        [NEGOTIATION] * 2,
        [NORTH, east],
        ["S", "W"],
        [0, -1],
        ids=["a", "b"],
    )
    assert OrderKeys(o.scene).earlier(0, 1)
    assert f()(o, 8.0, None) == 8.0


def test_a_car_does_not_count_itself_committed_against_one_standing_in_the_box():
    # the other stands in the box 1 m before its band; the ego comes at 6 m/s,
    # 4.25 m before its band: it could stop there only braking at 5.5 m/s^2, so
    # it would count as committed, but not against a car standing in the box
    # (900 veh/h, hold_near 0: the two locked the box): it stops before the entry
    o = scene([54.0, 57.25], [6.0, 0.0], known=[0, 1])
    u = f()(o, 8.0, None)
    assert u == pytest.approx(math.sqrt(2 * 3.0 * max(57.0 - STOP_MARGIN - 54.0, 0.0)))
    # without box_standing (C8) its commitment counts: it goes first
    assert _order(box_standing=False).build(BraidConfig())(o, 8.0, None) == 8.0
    # against a car that stands before the box the ego still counts as
    # committed and goes first
    o = scene([54.0, 56.0], [6.0, 0.0], known=[0, 1])
    assert f()(o, 8.0, None) == 8.0
    # and against one moving in the box too (it can still yield): an east path
    # whose box starts at 52 m, the other in it 4.25 m before its band at 1 m/s
    east = Line(1, (-60, 0), (1, 0), length=120, entry=52, lane="W")
    o = obs_for(
        0, [54.0, 54.0], [6.0, 1.0], [NEGOTIATION, EXECUTION], [NORTH, east], ["S", "W"], [0, 1]
    )
    assert f()(o, 8.0, None) == 8.0


def test_a_car_times_its_entry_to_follow_an_earlier_one_that_has_cleared():
    # the other (earlier, moving at 6 m/s 4 m before its band) clears in
    # t_clear s; the ego, 3 m before the entry at 4 m/s, would reach its band
    # 0.5 s after that, but its entry sooner: it slows to enter once the other
    # has cleared (a car that stops in the box then never holds it there)
    o = scene([54.0, 54.25], [4.0, 6.0], known=[0, 1])
    t_clear = (BAND_OUT - 54.25 + LEN) / 6.0
    behind = (BAND_IN - 54.0) / (t_clear + 0.5)
    enter = (57.0 - STOP_MARGIN - 54.0) / t_clear
    assert enter < behind
    assert f()(o, 8.0, None) == pytest.approx(enter)
    g = _order(enter_clear=False).build(BraidConfig())
    assert g(o, 8.0, None) == pytest.approx(behind)
    # within the stop margin of the entry it waits there
    o = scene([56.5, 54.25], [1.0, 6.0], known=[0, 1])
    assert f()(o, 8.0, None) == 0.0


def test_until_revealed_a_car_that_may_not_meet_the_ego_is_not_passed_behind_yet():
    """C11: the other car (earlier, path unrevealed) comes from a lane with two
    paths, one crossing the ego's and one that never comes near it. With
    ``until_revealed`` the ego does not slow to pass behind it yet, it only
    stays able to stop before its entry; once the other shows the crossing
    path (it entered the box), or when every path of its lane crosses, the ego
    passes behind it as C10 does."""
    away = Line(3, (-60, -70), (1, 0), length=120, entry=57, lane="W")  # misses NORTH
    movements = [NORTH, EAST, NORTH2, away]

    def obs(known):
        return obs_for(0, [37.0, 47.0], [8.0, 8.0], [NEGOTIATION] * 2, movements, ["S", "W"], known)

    c10 = _order(box_clear=False).build(BraidConfig())
    c11 = _order(box_clear=False, until_revealed=True).build(BraidConfig())
    t_clear = (BAND_OUT - 47.0 + LEN) / 8.0
    behind = min((BAND_IN - 37.0) / (t_clear + 0.5), (57.0 - STOP_MARGIN - 37.0) / t_clear)
    stoppable = math.sqrt(2 * 3.0 * (57.0 - STOP_MARGIN - 37.0))
    assert stoppable > behind
    assert c10(obs([0, -1]), 13.0, None) == pytest.approx(behind)
    assert c11(obs([0, -1]), 13.0, None) == pytest.approx(stoppable)
    # revealed on the crossing path: passed behind as before
    assert c11(obs([0, 1]), 13.0, None) == pytest.approx(behind)
    # revealed on the other path: nothing to yield to
    assert c11(obs([0, 3]), 13.0, None) == 13.0
    # every path of its lane crosses the ego's: passed behind at once, as C10 does
    crossing = Line(3, (-60, 10), (1, 0), length=120, entry=57, lane="W")  # crosses at s 70
    both = obs_for(
        0, [37.0, 47.0], [8.0, 8.0], [NEGOTIATION] * 2, [NORTH, EAST, NORTH2, crossing],
        ["S", "W"], [0, -1],
    )
    assert c11(both, 13.0, None) == c10(both, 13.0, None) < stoppable


def test_a_u_turn_is_guessed_in_the_order_but_never_makes_other_paths_less_certain():
    """A car on an approach may turn around into the ego's exit (SUMO's bs3d: the
    ego took the merge believing the other went straight on, the other yielded
    too late and stopped on the merge). The order of passage guesses the U-turn:
    the ego stays able to stop until the other reveals its path. A U-turn that
    misses the ego's path does not make the other's crossing path less certain:
    the ego passes behind it as before."""

    def uturn(line):
        line.turnaround = True
        return line

    away = Line(3, (-60, -70), (1, 0), length=120, entry=57, lane="W")  # misses NORTH
    order = PassOrder().build(BraidConfig())
    t_clear = (BAND_OUT - 47.0 + LEN) / 8.0
    behind = min((BAND_IN - 37.0) / (t_clear + 0.5), (57.0 - STOP_MARGIN - 37.0) / t_clear)
    stoppable = math.sqrt(2 * 3.0 * (57.0 - STOP_MARGIN - 37.0))

    def obs(movements, known):
        return obs_for(0, [37.0, 47.0], [8.0, 8.0], [NEGOTIATION] * 2, movements, ["S", "W"], known)

    # the other's lane: a path that misses the ego's and a U-turn that crosses it
    crossing_uturn = uturn(Line(1, (-60, 0), (1, 0), length=120, entry=57, lane="W"))
    movements = [NORTH, crossing_uturn, NORTH2, away]
    assert OrderKeys(obs(movements, [0, -1]).scene).cands[1] == [3, 1]
    assert order(obs(movements, [0, -1]), 13.0, None) == pytest.approx(stoppable)
    assert order(obs(movements, [0, 1]), 13.0, None) == pytest.approx(behind)  # revealed
    assert order(obs(movements, [0, 3]), 13.0, None) == 13.0
    # a crossing path and a U-turn that misses the ego's: passed behind at once
    away_uturn = uturn(Line(3, (-60, -70), (1, 0), length=120, entry=57, lane="W"))
    assert order(obs([NORTH, EAST, NORTH2, away_uturn], [0, -1]), 13.0, None) == pytest.approx(
        behind
    )


def test_with_hard_decel_of_two_committed_cars_the_one_that_cannot_stop_goes_first():
    """C12: the ego creeps in the box towards its band (1.6 m/s, 1.25 m before
    it: committed at 3 m/s^2 and within STOP_MARGIN of being so at 4.5, but it
    can stop before the band itself); the other arrives at 7.6 m/s 3 m before its
    own band (it cannot). The order puts the car in the box first, so without
    ``hard_decel`` the other yields and, unable to stop in time, ends up inside
    its band on the ego's path (C11's lock in the box); with it the other goes
    first and the ego waits, and both cars agree."""
    s, v = [57.0, BAND_IN - 3.0], [1.6, 7.6]
    assert 1.6**2 > 2 * 4.5 * (BAND_IN - 57.0 - STOP_MARGIN)  # the margin would count it
    zones = [EXECUTION, NEGOTIATION]

    def obs(ego, speeds=v):
        # the known list gives each ego its own path (the other's lane has one)
        return obs_for(ego, s, speeds, zones, [NORTH, EAST, NORTH2], ["S", "W"], [0, 1])

    c11 = _order(box_clear=False, until_revealed=True).build(BraidConfig())
    c12 = _order(box_clear=False, until_revealed=True, hard_decel=4.5).build(BraidConfig())
    assert c11(obs(0), 8.0, None) == 8.0 and c11(obs(1), 8.0, None) < 7.6
    assert c12(obs(0), 8.0, None) < 1.6 and c12(obs(1), 8.0, None) == 8.0
    # both committed at 3 m/s^2, both able to stop at 4.5 (the other at 4 m/s):
    # the order decides, as in C11
    for ego in (0, 1):
        o = obs(ego, [1.6, 4.0])
        assert c12(o, 8.0, None) == c11(o, 8.0, None)
    with pytest.raises(ValueError, match="hard_decel"):
        _order(hard_decel=2.0)


def test_a_head_of_queue_that_has_waited_goes_before_a_regular_stream():
    """The starvation case: the ego (N) slows for the car standing at its line
    (E) and so comes within a second of the entry, earlier than E by the time
    key; once E has stood longer than ``wait_after`` at the head of its queue,
    E stays earlier and N stops for it (it still can, comfortably)."""
    o = scene([52.0, 56.0], [5.5, 0.0], known=[0, -1])
    assert OrderKeys(o.scene, PassOrder()).earlier(0, 1)  # not yet waited: N first
    assert f()(o, 8.0, None) == 8.0
    o.scene.waited = [0.0, PassOrder().wait_after - 1.0]
    assert OrderKeys(o.scene, PassOrder()).earlier(0, 1)  # waiting under wait_after: no credit
    o.scene.waited = [0.0, PassOrder().wait_after + 5.0]
    o.scene.work = None  # the step's shared keys are made again
    keys = OrderKeys(o.scene, PassOrder())
    assert keys.earlier(1, 0)
    assert keys.time[1] == pytest.approx(1.0 - 5.0)  # 1 m at ORDER_CRAWL, less 5 s
    u = f()(o, 8.0, None)
    assert u == pytest.approx(math.sqrt(2 * 3.0 * (57.0 - STOP_MARGIN - 52.0)))
    assert OrderKeys(o.scene).earlier(0, 1)  # without the settings: no waiting
    assert OrderKeys(o.scene, _order(wait_weight=0.0)).earlier(0, 1)
    with pytest.raises(ValueError, match="wait_after"):
        _order(wait_after=-1.0)


def test_a_queue_moving_up_behind_its_lane_in_the_box_goes_as_a_batch():
    """With batches on (``platoon``, off by default since braid-4), the head of
    lane W moving up 10 m behind the W car in the box comes at most ``platoon``
    s after it, before a car of S arriving at the same time."""
    o = obs_for(
        0,
        [47.0, 60.0, 50.0],
        [5.0, 6.0, 3.0],
        [NEGOTIATION, EXECUTION, NEGOTIATION],
        [NORTH, EAST, NORTH2],
        ["S", "W", "W"],
        [-1, 1, -1],
    )
    batches = PassOrder(platoon=2.0)
    keys = OrderKeys(o.scene, batches)
    assert keys.rank == [1, 0, 1]
    assert keys.time[2] == pytest.approx((57.0 - 60.0) / 6.0 + 2.0)
    assert keys.earlier(2, 0)  # the batch goes on
    assert PassOrder().platoon == math.inf
    plain = OrderKeys(o.scene, PassOrder())
    assert plain.earlier(0, 2)  # by the time to the entry alone: 2.0 s before 2.3 s
    o.scene.speed[2] = 0.0  # a standing head is no batch: it waits its turn
    assert OrderKeys(o.scene, batches).earlier(0, 2)


def test_a_car_that_people_hold_at_its_zebra_does_not_hold_the_others():
    # a zebra across EAST 2.5-5.5 m before its box entry; E stands at its stop
    # point, earlier in the order than the slow ego (N)
    walks = Crosswalks((CrossingMap("z", (-4.5, -5.0), (-4.5, 5.0), 3.0, True),))
    stop = walks.zones(EAST)[0].s_in - PEOPLE_STOP_GAP
    o = scene([50.0, stop], [1.0, 0.0], known=[0, -1])
    # one person walking across E's lane, one past it and walking away
    across = People(np.array([[-4.5, -0.5]]), np.array([[0.0, 1.3]]), walks)
    past = People(np.array([[-4.5, 4.0]]), np.array([[0.0, 1.3]]), walks)
    ego = PassOrder().build(BraidConfig())
    for people, held in ((None, False), (past, False), (across, True)):
        o.scene.people, o.scene.work = people, None
        assert math.isinf(OrderKeys(o.scene, PassOrder(), LEN).time[1]) == held
        # held, E is out of the order and the ego goes; free, the ego waits for it
        assert (ego(o, 8.0, None) == 8.0) == held
    # without the setting (the history's drivers) a held car keeps its place
    assert math.isfinite(OrderKeys(o.scene, PassOrder(people_held=False), LEN).time[1])
