"""Rollouts, option tables, sampling and car-following (braid_controller.rollouts)."""

from __future__ import annotations

import numpy as np
import pytest
from scenes import Line, five_cars

from braid_controller.budget import draws_for
from braid_controller.policy import BraidController
from braid_controller.rollouts import (
    AgentOptions,
    build_rollouts,
    min_distance,
    sample_options,
)


def test_rollout_enumeration_weights_and_dmin():
    north = Line(0, (1.8, -50), (0, 1), lane="S")
    west = Line(1, (50, 1.8), (-1, 0), lane="E")
    south = Line(2, (50, 1.8), (0, -1), lane="E")  # a second hypothesis from E
    agents = [
        AgentOptions(((north, 1.0),), ((4.0, 0.3), (8.0, 0.7)), 0.0),
        AgentOptions(((west, 0.5), (south, 0.5)), ((3.0, 0.4), (6.0, 0.6)), 0.0),
    ]
    ro = build_rollouts(agents, 0, 0.0, horizon=10.0, dt=0.2)
    assert ro.count == 2 * 4
    assert ro.expanded()[0].shape == (2, 8, 51)
    assert sorted(ro.weight.tolist()) == pytest.approx(sorted([0.5 * 0.4, 0.5 * 0.6] * 4))
    # weights of the other vehicle sum to one for each ego option
    for u in range(2):
        assert ro.weight[ro.ego_speed == u].sum() == pytest.approx(1.0)
    # d_min is exact between samples: two points passing each other
    ctr = np.array([[[0 + 0j, 10 + 0j]], [[10 + 1j, 0 + 1j]]])
    assert min_distance(ctr)[0] == pytest.approx(1.0)


@pytest.mark.parametrize("after_end", ["extend", "stay"])
def test_atlas_matches_per_path_lookup(paper_junction, after_end):
    from braid_controller.rollouts import PathAtlas

    mv = paper_junction.movement_tuple
    atlas = PathAtlas(mv)
    agents = [
        AgentOptions(((mv[7], 1.0),), ((4.0, 0.3), (8.0, 0.7)), 20.0),
        AgentOptions(tuple((mv[k], 1 / 3) for k in (0, 1, 2)), ((3.0, 0.4), (9.0, 0.6)), 40.0),
        AgentOptions(((mv[4], 1.0),), ((7.0, 1.0),), 90.0),
    ]
    # the atlas answers what each path's own polyline says (and drives on past
    # the end along the last direction, or stays there)
    s = np.linspace(-5.0, 130.0, 271)
    for m in mv:
        got = atlas.points_at(np.array([m.index]), s[None, :], after_end)[0]
        want = m.point_at(s)
        if after_end == "extend":
            want = want + np.maximum(s - m.length, 0.0)[:, None] * m.end_direction
        assert np.allclose(got, want, atol=1e-9)
    # the junction's atlas and one built from the agents' own paths agree
    a = build_rollouts(agents, 0, 0.3, horizon=10.0, dt=0.2, after_end=after_end, atlas=atlas)
    b = build_rollouts(agents, 0, 0.3, horizon=10.0, dt=0.2, after_end=after_end)
    for ta, tb in zip(a.xp_tab + a.yp_tab, b.xp_tab + b.yp_tab, strict=True):
        assert np.allclose(ta, tb, atol=1e-9)
    assert np.allclose(a.d_min, b.d_min, atol=1e-9)
    if after_end == "stay":  # the third car ends its path within the horizon
        assert a.xp_tab[2][0, -1] == pytest.approx(a.xp_tab[2][0, -2])


def test_rollout_budget_is_honoured_and_sampling_weights_sum_to_one():
    _, o = five_cars()
    ctl = BraidController(8.0, 0.7)
    agents, k = ctl.agents(o)
    exact = build_rollouts(agents, k, 0.3, horizon=10.0, dt=0.2)
    assert exact.exact and exact.count == 2592
    rng = np.random.default_rng(1)
    ro = build_rollouts(agents, k, 0.3, horizon=10.0, dt=0.2, draws=1000, rng=rng)
    assert not ro.exact and ro.count <= 1000
    for u in range(2):
        assert ro.weight[ro.ego_speed == u].sum() == pytest.approx(1.0)
    assert draws_for([len(a.paths) * len(a.speeds) for a in agents], 2592) is None
    assert draws_for([2, 6, 6, 6, 6], 2000) == 2000


def test_a_followers_rollout_keeps_its_gap_behind_the_leader():
    from braid_controller.rollouts import FOLLOW_GAP, link_followers

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    turn = Line(1, (1.8, -60), (1, 0), length=120, entry=57, lane="S")  # same lane, other way
    fast_slow = ((3.0, 0.5), (9.0, 0.5))
    agents = link_followers(
        [
            AgentOptions(((north, 1.0),), fast_slow, 40.0),  # leader
            AgentOptions(((north, 0.5), (turn, 0.5)), fast_slow, 30.0),  # follower, 10 m back
            AgentOptions(((north, 1.0),), fast_slow, 26.0),  # third in the queue, 4 m back
        ],
        4.7,
    )
    assert [a.leader for a in agents] == [None, 0, 1]
    assert agents[1].gap == pytest.approx(4.7 + FOLLOW_GAP) and agents[2].gap == pytest.approx(4.0)
    ro = build_rollouts(agents, 0, 0.0, horizon=10.0, dt=0.2)
    arc = ro.Y  # the projection at angle 0 puts the northbound arc on y'
    lead, foll, third = (arc[0:2], arc[2:6], arc[6:8])
    lead_slowest = lead.min(axis=0) + 60.0  # back to arc lengths
    for rows, gap, ahead in ((foll[:2], agents[1].gap, lead_slowest), (third, 4.0, None)):
        s = rows + 60.0
        if ahead is not None:
            assert np.all(s <= ahead - gap + 1e-9)  # never closer than the gap
        assert np.all(np.diff(s, axis=1) >= -1e-9)  # never backwards
        assert np.all(np.diff(s, axis=1) <= 9.0 * 0.2 + 1e-9)  # never above its own speed
    # the third car never drives through the second one, whatever both choose
    _, yp = ro.expanded()
    on_north = ro.option[:, 1] < 2  # the second car's 'north' options
    assert np.all(yp[1][on_north] - yp[2][on_north] >= 4.0 - 1e-9)
    assert ro.count == 2 * 4 * 2
    # the leader may take another path: then the hold ends at the junction entry
    (s_turn,) = link_followers(
        [
            AgentOptions(((turn, 1.0),), ((3.0, 1.0),), 40.0),
            AgentOptions(((north, 1.0),), ((9.0, 1.0),), 30.0),
        ],
        4.7,
    )[1:]
    ro = build_rollouts(
        [AgentOptions(((turn, 1.0),), ((3.0, 1.0),), 40.0), s_turn], 0, 0.0, horizon=10.0, dt=0.2
    )
    s = ro.Y[1] + 60.0
    assert s[-1] > 40.0 + 3.0 * ro.times[-1]  # past the leader's position: released
    assert np.all(np.diff(s) <= 9.0 * 0.2 + 1e-9)


def test_queued_rollouts_are_classifiable_with_following():
    from braid_controller.braids import CoincidentParticlesError
    from braid_controller.braids.product import stacked_crossing_words
    from braid_controller.rollouts import link_followers

    _, o = five_cars()  # two cars queued on E, two on N

    def meetings(follow: bool) -> int:
        agents, k = BraidController(8.0, 0.7).agents(o)
        if follow:
            agents = link_followers(agents, 4.7)
        ro = build_rollouts(agents, k, 0.3, horizon=10.0, dt=0.2)
        cw = stacked_crossing_words(ro.X, ro.Y, ro.sizes, ro.option)
        return sum(isinstance(e, CoincidentParticlesError) for e in cw.errors)

    assert meetings(False) > 100  # constant speeds: followers drive through their leaders
    assert meetings(True) == 0


def test_rollouts_may_speed_up_or_slow_down_from_the_speed_now():
    from braid_controller.rollouts import SLOW_DOWN, arc_lengths

    t = np.arange(0.0, 8.0, 0.5)
    s0, v = np.array([5.0, 5.0, 5.0]), np.array([8.0, 8.0, 4.0])
    plain = arc_lengths(s0, v, t)
    assert np.array_equal(plain, s0[:, None] + v[:, None] * t)
    moved = arc_lengths(s0, v, t, v0=np.array([3.0, 0.0, 8.0]), accel=np.array([0.0, 2.0, 2.0]))
    assert np.array_equal(moved[0], plain[0])  # accel 0: the option's speed from the start
    # from rest at 2 m/s^2 to 8 m/s: 4 s speeding up (16 m), then 8 m/s
    assert moved[1, t == 2.0] == pytest.approx(5.0 + 4.0)
    assert moved[1, t == 6.0] == pytest.approx(5.0 + 16.0 + 16.0)
    te = 4.0 / SLOW_DOWN  # from 8 to 4 m/s
    want = 5.0 + 8.0 * te - 0.5 * SLOW_DOWN * te * te + 4.0 * (3.0 - te)
    assert moved[2, t == 3.0] == pytest.approx(want)
    assert (np.diff(moved, axis=1) >= 0).all()  # never backwards


def test_sampled_combinations_are_the_distinct_draws_in_row_order_with_their_counts():
    """sample_options merges repeated draws into one rollout (rows in the order
    np.unique(axis=0) gives them, weights their shares), the same combinations
    for every ego option."""
    sizes, ego, draws = [6, 2, 6, 3], 1, 400
    weights = [np.arange(1.0, k + 1.0) for k in sizes]
    option, weight = sample_options(sizes, ego, weights, draws, np.random.default_rng(5))
    rng = np.random.default_rng(5)  # the same draws, by hand
    m = draws // sizes[ego]
    others = np.zeros((m, len(sizes)), dtype=np.intp)
    for j, k in enumerate(sizes):
        if j != ego:
            others[:, j] = rng.choice(k, size=m, p=weights[j] / weights[j].sum())
    drawn, count = np.unique(others, axis=0, return_counts=True)
    half = len(drawn)
    assert len(option) == 2 * half and half < m  # some draws repeat
    for u in range(sizes[ego]):
        rows = option[u * half : (u + 1) * half]
        assert (rows[:, ego] == u).all()
        rest = np.delete(rows, ego, axis=1)
        assert np.array_equal(rest, np.delete(drawn, ego, axis=1))
        assert np.array_equal(weight[u * half : (u + 1) * half], count / m)
