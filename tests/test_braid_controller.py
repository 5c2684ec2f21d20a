"""The braid controller: rollouts, belief, entropy, conditions (no SUMO), and one
short co-simulation check with SUMO."""

from __future__ import annotations

import math

import numpy as np
import pytest

from braid_controller.belief import beliefs, braid_classes, collision_probability, entropy
from braid_controller.braids import crossing_words, crossing_words_projected
from braid_controller.config import BraidConfig, draw_p_high
from braid_controller.geometry import Polyline
from braid_controller.observation import EXECUTION, NEGOTIATION, Observation, Scene
from braid_controller.policy import BraidController, make_controller
from braid_controller.rollouts import AgentOptions, build_rollouts, min_distance


def test_projected_words_equal_xy_words():
    rng = np.random.default_rng(3)
    xy = np.cumsum(rng.normal(size=(30, 40, 4, 2)), axis=1)
    angle = 0.37
    c, s = math.cos(angle), math.sin(angle)
    xp = (c * xy[..., 0] + s * xy[..., 1]).transpose(2, 0, 1)
    yp = (-s * xy[..., 0] + c * xy[..., 1]).transpose(2, 0, 1)
    a, b = crossing_words(xy, angle), crossing_words_projected(xp, yp)
    for r in range(30):
        assert (a.errors[r] is None) == (b.errors[r] is None)
        if a.errors[r] is None:
            assert a.word(r) == b.word(r)


def _two_strands(t_cross: float, T: int = 21):
    """Strand 0 fixed at x = 0 with y = 0; strand 1 moves left to right at y = 1,
    passing x = 0 at time t_cross (in samples)."""
    t = np.arange(T, dtype=float)
    x1 = (t - t_cross) * 0.5
    xp = np.stack([np.full(T, 0.0), x1])[:, None, :]
    yp = np.stack([np.zeros(T), np.ones(T)])[:, None, :]
    return xp, yp


def test_braid_keys_group_timing_variants_and_c4_separates_them():
    xa, ya = _two_strands(5.3)
    xb, yb = _two_strands(12.7)  # same crossing, other time
    xc, yc = _two_strands(12.7)
    yc = -yc  # crossing on the other side: another braid
    xp = np.concatenate([xa, xb, xc], axis=1)
    yp = np.concatenate([ya, yb, yc], axis=1)
    cls = braid_classes(xp, yp, clustering=True)
    assert cls.ids[0] == cls.ids[1] != cls.ids[2]
    assert cls.count == 2 and cls.unclassified == 0
    c4 = braid_classes(xp, yp, clustering=False)
    assert len(set(c4.ids.tolist())) == 3


def test_unclassifiable_rollout_is_its_own_outcome_and_counted():
    xa, ya = _two_strands(5.3)
    xb, yb = _two_strands(5.0)  # strand 1 sits on x' = 0 at sample 5: coincident
    xp = np.concatenate([xa, xb, xa], axis=1)
    yp = np.concatenate([ya, yb, ya], axis=1)
    cls = braid_classes(xp, yp)
    assert cls.unclassified == 1
    assert cls.ids[0] == cls.ids[2] and cls.ids[1] not in (cls.ids[0],)
    assert cls.words[cls.ids[1]] is None


def test_hand_computed_two_vehicle_belief():
    # Four rollouts of (ego speed, braid) with known weights and d_min.
    class_ids = np.array([0, 1, 0, 1])
    ego_speed = np.array([0, 0, 1, 1])
    weight = np.array([0.3, 0.7, 0.3, 0.7])
    d_min = np.array([10.0, 2.0, 0.5, 8.0])
    a, delta = 1.0, 3.0
    pc = [1 / (1 + math.exp(a * (d - delta))) for d in d_min]
    assert np.allclose(collision_probability(d_min, a, delta), pc, rtol=0, atol=1e-15)
    bel = beliefs(class_ids, 2, weight, 1 - np.array(pc), ego_speed, 2)
    expect = np.array(
        [[0.3 * (1 - pc[0]), 0.7 * (1 - pc[1])], [0.3 * (1 - pc[2]), 0.7 * (1 - pc[3])]]
    )
    assert np.abs(bel - expect).max() < 1e-12
    for u in range(2):
        p = expect[u] / expect[u].sum()
        h = -sum(x * math.log(x) for x in p)
        assert abs(entropy(bel[u]) - h) < 1e-12
        hu = -sum(x * math.log(x) for x in expect[u])
        assert abs(entropy(bel[u], "unnormalized") - hu) < 1e-12
    assert entropy(np.zeros(3)) == math.inf  # nothing left but collisions


class Line:
    """A straight path for tests: from ``start`` along ``direction``, ``length`` m,
    entering the junction at ``entry`` m (a PathGeometry)."""

    def __init__(self, index, start, direction, length=100.0, entry=45.0, lane="L"):
        self.index = index
        start = np.asarray(start, float)
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        self.polyline = Polyline(np.array([start, start + length * d]))
        self.entry_s = entry
        self.exit_s = entry + 10.0
        self.from_lane = lane
        self.lateral_axis = np.array([d[1], -d[0]])

    @property
    def length(self):
        return self.polyline.length

    @property
    def projection_angle(self):
        return math.atan2(self.lateral_axis[1], self.lateral_axis[0])

    def point_at(self, s):
        return self.polyline.point_at(s)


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


def obs_for(ego, s, speed, zone, movements, approach, known, true=None, ids=None):
    n = len(s)
    scene = Scene(
        time=0.0,
        ids=tuple(ids or [f"v{k}" for k in range(n)]),
        position=np.zeros((n, 2)),
        heading=np.zeros(n),
        speed=np.asarray(speed, float),
        s=np.asarray(s, float),
        zone=np.asarray(zone),
        approach=tuple(approach),
        known_movement=np.asarray([k if j != ego else -1 for j, k in enumerate(known)]),
        movements=tuple(movements),
    )
    own = known[ego] if known[ego] >= 0 else 0
    return Observation(scene=scene, ego=ego, own_movement=own, true_movement=true)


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


def test_conditions_and_config():
    base = BraidConfig()
    assert base.for_condition("C1").w == 1.0
    assert base.for_condition("C4").clustering is False
    assert base.for_condition("C5").true_paths and not base.for_condition("C5").clustering
    assert base.for_condition("C3").true_paths and base.for_condition("C3").clustering
    with pytest.raises(ValueError, match="unknown condition"):
        base.for_condition("C9")
    with pytest.raises(ValueError, match="entropy"):
        BraidConfig(entropy="weird")
    p = draw_p_high(7, 2)
    assert 0.6 <= p <= 0.8 and p == draw_p_high(7, 2) != draw_p_high(7, 3)
    assert make_controller("C2", 8.0, 0.7, inattentive=True).w == 1.0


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


def test_product_words_equal_expanded_words():
    from braid_controller.braids.product import product_crossing_words

    rng = np.random.default_rng(0)
    total = errors = 0
    for trial in range(120):
        n, T = int(rng.integers(2, 6)), int(rng.integers(2, 25))
        K = rng.integers(1, 4, size=n)
        start = rng.normal(size=n) * 3
        xt = [start[j] + np.cumsum(rng.normal(size=(K[j], T)), axis=1) for j in range(n)]
        if trial % 4 == 0:  # on a grid: simultaneous crossings and coincidences
            xt = [np.round(x) for x in xt]
        yt = [
            np.round(rng.normal(size=(K[j], T))) if trial % 3 == 0 else rng.normal(size=(K[j], T))
            for j in range(n)
        ]
        option = np.indices(K).reshape(n, -1).T
        xp = np.stack([xt[j][option[:, j]] for j in range(n)])
        yp = np.stack([yt[j][option[:, j]] for j in range(n)])
        a, b = crossing_words_projected(xp, yp), product_crossing_words(xt, yt, option)
        for r in range(len(option)):
            total += 1
            ea, eb = a.errors[r], b.errors[r]
            assert type(ea) is type(eb)
            if ea is None:
                assert a.word(r) == b.word(r)
            else:
                errors += 1
                assert (ea.strands, ea.sample) == (eb.strands, eb.sample)
    assert total > 1000 and errors > 50  # the degenerate cases were exercised


def test_rollout_classes_match_expanded_classes():
    from braid_controller.belief import rollout_classes

    north = Line(0, (1.8, -50), (0, 1), lane="S")
    hyps = [Line(k, (50, 1.8), d, lane="E") for k, d in ((1, (-1, 0)), (2, (0, -1)), (3, (0, 1)))]
    agents = [
        AgentOptions(((north, 1.0),), ((4.0, 0.3), (8.0, 0.7)), 10.0),
        AgentOptions(tuple((h, 1 / 3) for h in hyps), ((3.0, 0.4), (6.0, 0.6)), 12.0),
    ]
    ro = build_rollouts(agents, 0, 1e-3, horizon=10.0, dt=0.2)
    a = rollout_classes(ro)
    b = braid_classes(*ro.expanded())
    assert a.ids.tolist() == b.ids.tolist() and a.count == b.count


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
    a = build_rollouts(agents, 0, 0.3, 10.0, 0.2, after_end=after_end, atlas=atlas)
    b = build_rollouts(agents, 0, 0.3, 10.0, 0.2, after_end=after_end)
    for ta, tb in zip(a.xp_tab + a.yp_tab, b.xp_tab + b.yp_tab, strict=True):
        assert np.allclose(ta, tb, atol=1e-9)
    assert np.allclose(a.d_min, b.d_min, atol=1e-9)
    if after_end == "stay":  # the third car ends its path within the horizon
        assert a.xp_tab[2][0, -1] == pytest.approx(a.xp_tab[2][0, -2])


def test_decision_period_holds_between_decisions():
    ego_path = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")
    other = Line(1, (60, 0), (-1, 0), length=120, entry=57, lane="E")
    ctl = BraidController(8.0, 0.7, BraidConfig(decision_period=3))
    o = obs_for(
        0, [24.0, 28.0], [8, 8], [NEGOTIATION, NEGOTIATION], [ego_path, other], ["S", "E"], [0, -1]
    )
    for _ in range(7):
        ctl.decide(o)
    assert ctl.stats()["decisions"] == 3  # calls 1, 4, 7
    with pytest.raises(ValueError, match="decision_period"):
        BraidConfig(decision_period=0)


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


def _five_cars():
    """Five negotiating cars, two of them on the ego's cross street: 2 x 6^4 =
    2,592 option combinations."""
    mv = [
        Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S"),
        Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E"),
        Line(2, (60, 1.8), (0, 1), length=120, entry=57, lane="E"),
        Line(3, (60, 1.8), (0, -1), length=120, entry=57, lane="E"),
        Line(4, (-1.8, 60), (0, -1), length=120, entry=57, lane="N"),
        Line(5, (-1.8, 60), (1, 0), length=120, entry=57, lane="N"),
        Line(6, (-1.8, 60), (-1, 0), length=120, entry=57, lane="N"),
    ]
    o = obs_for(
        0,
        [30.0, 28.0, 20.0, 33.0, 25.0],
        [8, 8, 7, 8, 9],
        [NEGOTIATION] * 5,
        mv,
        ["S", "E", "E", "N", "N"],
        [0, -1, -1, -1, -1],
    )
    return mv, o


def test_rollout_budget_is_honoured_and_sampling_weights_sum_to_one():
    _, o = _five_cars()
    ctl = BraidController(8.0, 0.7)
    agents, k = ctl.agents(o)
    exact = build_rollouts(agents, k, 0.3, 10.0, 0.2)
    assert exact.exact and exact.count == 2592
    rng = np.random.default_rng(1)
    ro = build_rollouts(agents, k, 0.3, 10.0, 0.2, budget=1000, rng=rng)
    assert not ro.exact and ro.count <= 1000
    for u in range(2):
        assert ro.weight[ro.ego_speed == u].sum() == pytest.approx(1.0)
    assert build_rollouts(agents, k, 0.3, 10.0, 0.2, budget=2592).exact


def test_sampled_belief_approximates_exact_and_is_reproducible():
    _, o = _five_cars()
    exact = BraidController(8.0, 0.7)
    exact.choose(o)
    sampled = BraidController(8.0, 0.7, BraidConfig(rollout_budget=2000, approximation="sample"))
    sampled.choose(o)
    assert exact.counts.approximate == 0 and sampled.counts.approximate == 1
    assert sampled.last.rollouts <= 2000
    assert np.allclose(sampled.last.entropy, exact.last.entropy, atol=0.1)
    again = BraidController(8.0, 0.7, BraidConfig(rollout_budget=2000, approximation="sample"))
    again.choose(o)  # the same state, controller and count: the same samples
    assert again.last.entropy == sampled.last.entropy and again.last.choice == sampled.last.choice


def _tables(o, ctl):
    from braid_controller.rollouts import option_tables

    agents, k = ctl.agents(o)
    angle = o.movements[o.own_movement].projection_angle + ctl.config.tilt
    return agents, k, option_tables(agents, k, angle, 10.0, 0.2)


def test_factored_belief_is_exact_with_everyone_in_the_core_or_one_other():
    from braid_controller.factored import factored_belief
    from braid_controller.rollouts import rollouts_of

    _, o = _five_cars()
    ctl = BraidController(8.0, 0.7)
    agents, k, tab = _tables(o, ctl)
    ro = rollouts_of(tab)
    for clustering in (True, False):
        cls = braid_classes(*ro.expanded(), clustering=clustering)
        pnc = 1.0 - collision_probability(ro.d_min, 1.0, 3.0)
        bel = beliefs(cls.ids, cls.count, ro.weight, pnc, ro.ego_speed, 2)
        fb = factored_belief(tab, range(len(agents)), 1.0, 3.0, clustering)
        assert fb.entropy == pytest.approx((entropy(bel[0]), entropy(bel[1])))
        assert np.allclose(fb.mass, bel.sum(axis=1)) and fb.rollouts == ro.count
        # the ego and one other: the pair factor alone is the exact 2-strand belief
        for j in range(len(agents)):
            if j == k:
                continue
            pair = tab.subset(sorted((k, j)))
            two = rollouts_of(pair)
            c2 = braid_classes(*two.expanded(), clustering=clustering)
            p2 = 1.0 - collision_probability(two.d_min, 1.0, 3.0)
            b2 = beliefs(c2.ids, c2.count, two.weight, p2, two.ego_speed, 2)
            f2 = factored_belief(pair, [pair.ego], 1.0, 3.0, clustering)
            assert f2.entropy == pytest.approx((entropy(b2[0]), entropy(b2[1])))
            assert np.allclose(f2.mass, b2.sum(axis=1))


def test_factored_core_fits_the_budget_and_takes_the_most_relevant_first():
    from braid_controller.factored import choose_core, relevance_order

    _, o = _five_cars()
    ctl = BraidController(8.0, 0.7)
    agents, k, tab = _tables(o, ctl)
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
    from braid_controller.factored import sampled_core

    # sampling takes the ego and the seven most relevant, in index order
    assert sampled_core([9, 3, 1, 7, 2, 8, 6, 5, 4], 0) == [0, 1, 2, 3, 6, 7, 8, 9]


def test_factored_decision_reports_itself_and_is_reproducible(caplog, monkeypatch):
    import braid_controller.policy as policy

    monkeypatch.setattr(policy, "_WARNED", [False])
    _, o = _five_cars()
    exact = BraidController(8.0, 0.7)
    exact.choose(o)
    assert exact.last.exact and exact.last.modelled == 5
    cfg = BraidConfig(rollout_budget=432, approximation="factored")
    fac = BraidController(8.0, 0.7, cfg)
    fac.choose(o)
    assert not fac.last.exact and fac.counts.approximate == 1 and fac.last.belief is None
    # a core of four (432 rollouts) and the fifth car's 2 x 6 option pairs
    assert fac.last.rollouts == 432 + 12
    assert fac.last.choice == exact.last.choice
    # the factored entropy leaves out the order in which the ego meets the fifth car
    assert np.all(np.asarray(fac.last.entropy) <= np.asarray(exact.last.entropy) + 1e-9)
    again = BraidController(8.0, 0.7, cfg)
    again.choose(o)
    assert again.last.entropy == fac.last.entropy and np.array_equal(again.last.mass, fac.last.mass)
    # the log says so once per process, not per decision
    said = [r for r in caplog.records if "exceeds the rollout budget" in r.getMessage()]
    assert len(said) == 1 and said[0].levelname == "WARNING"


@pytest.mark.parametrize("clustering", [True, False])
def test_two_vehicle_decisions_equal_the_general_computation(clustering):
    from braid_controller.rollouts import rollouts_of

    mv, _ = _five_cars()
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
        agents, k, tab = _tables(o, ctl)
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


def test_interaction_set_drops_followers_and_vehicles_past_the_conflicts():
    from braid_controller.interaction import ConflictZones, interaction_set

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")
    zones = ConflictZones([north, west])
    assert 60 < zones.last[0, 1] < 70  # west's path meets north's around x = 1.8
    speeds = ((4.0, 0.3), (8.0, 0.7))
    agents = [
        AgentOptions(((north, 1.0),), speeds, 30.0),  # the ego
        AgentOptions(((north, 1.0),), speeds, 10.0),  # behind it on its lane: a follower
        AgentOptions(((north, 1.0),), speeds, 45.0),  # ahead of it: a leader, kept
        AgentOptions(((west, 1.0),), speeds, 40.0),  # approaching the crossing: kept
        AgentOptions(((west, 1.0),), speeds, 90.0),  # past the crossing: dropped
    ]
    kept, at = interaction_set(agents, 0, zones)
    assert at == 0 and [a.s0 for a in kept] == [30.0, 45.0, 40.0]


def test_follow_speed_caps_the_command_behind_a_car_ahead():
    from braid_controller.policy import FOLLOW_DECEL, FOLLOW_GAP, follow_speed

    lane = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")
    cross = Line(1, (60, 0), (-1, 0), length=120, entry=57, lane="E")

    def obs(gap_front: float, v_lead: float):
        o = obs_for(
            0,
            [20.0, 20.0 + gap_front, 10.0],
            [8, v_lead, 8],
            [NEGOTIATION] * 3,
            [lane, cross],
            ["S", "S", "E"],
            [0, 0, -1],
        )
        o.scene.position = np.array(
            [lane.point_at(20.0), lane.point_at(20.0 + gap_front), cross.point_at(10.0)]
        )
        o.scene.heading = np.array([math.pi / 2, math.pi / 2, math.pi])
        return o

    stopped = obs(6.0, 0.0)  # 6 m front to front: 1.3 m to its rear, inside the margin
    assert follow_speed(stopped, 4.7) == 0.0
    far = obs(30.0, 5.0)
    room = 30.0 - 4.7 - FOLLOW_GAP - 5.0 * 0.1
    assert follow_speed(far, 4.7) == pytest.approx(math.sqrt(25.0 + 2 * FOLLOW_DECEL * room))
    c6 = make_controller("C6", 8.0, 0.7)
    assert c6.decide(stopped) == 0.0  # whatever it chose, never above the follow speed
    assert c6.decide(far) <= follow_speed(far, 4.7) + 1e-12
    c2 = make_controller("C2", 8.0, 0.7)
    assert c2.decide(stopped) in (4.0, 8.0)  # the paper's method has no such layer
    crossing = obs(6.0, 0.0)
    crossing.scene.heading = np.array([math.pi / 2, 0.0, math.pi])  # it crosses the path
    # an obstacle on the path ahead all the same, moving at 0 m/s along the path
    assert follow_speed(crossing, 4.7) == pytest.approx(math.sqrt(2 * FOLLOW_DECEL * 3.5))
    # its front has left the path (3 m to the east) but its rear still blocks it
    crossing.scene.position[1] = lane.point_at(26.0) + np.array([3.0, 0.0])
    assert follow_speed(crossing, 4.7) == pytest.approx(math.sqrt(2 * FOLLOW_DECEL * 3.5))
    crossing.scene.position[1] = lane.point_at(26.0) + np.array([7.0, 0.0])  # cleared
    assert math.isinf(follow_speed(crossing, 4.7))
    assert math.isinf(
        follow_speed(
            obs_for(0, [20.0, 10.0], [8, 8], [NEGOTIATION] * 2, [lane, cross], ["S", "E"], [0, -1]),
            4.7,
        )
    )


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
    ro = build_rollouts(agents, 0, 0.0, 10.0, 0.2)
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
        [AgentOptions(((turn, 1.0),), ((3.0, 1.0),), 40.0), s_turn], 0, 0.0, 10.0, 0.2
    )
    s = ro.Y[1] + 60.0
    assert s[-1] > 40.0 + 3.0 * ro.times[-1]  # past the leader's position: released
    assert np.all(np.diff(s) <= 9.0 * 0.2 + 1e-9)


def test_queued_rollouts_are_classifiable_with_following():
    from braid_controller.braids import CoincidentParticlesError
    from braid_controller.braids.product import stacked_crossing_words
    from braid_controller.rollouts import link_followers

    _, o = _five_cars()  # two cars queued on E, two on N

    def meetings(follow: bool) -> int:
        agents, k = BraidController(8.0, 0.7).agents(o)
        if follow:
            agents = link_followers(agents, 4.7)
        ro = build_rollouts(agents, k, 0.3, 10.0, 0.2)
        cw = stacked_crossing_words(ro.X, ro.Y, ro.sizes, ro.option)
        return sum(isinstance(e, CoincidentParticlesError) for e in cw.errors)

    assert meetings(False) > 100  # constant speeds: followers drive through their leaders
    assert meetings(True) == 0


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


def test_stop_line_holds_a_car_whose_options_are_both_risky_then_patience_releases_it():
    from braid_controller.policy import STOP_MARGIN

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")

    def obs(t, speeds):
        o = obs_for(0, [50.0, 50.0], speeds, [NEGOTIATION] * 2, [north, west], ["S", "E"], [0, -1])
        o.scene.time = t
        o.scene.position = np.array([north.point_at(50.0), west.point_at(50.0)])
        o.scene.heading = np.array([math.pi / 2, math.pi])
        return o

    ctl = BraidController(8.0, 0.7, BraidConfig(stop_risk=0.1, stop_patience=(2.0, 2.0)))
    u = ctl.decide(obs(0.0, [8.0, 8.0]))  # both 7 m from the conflict at 8 m/s
    chosen = 0 if ctl.last.choice == ctl.v_low else 1
    assert 1.0 - ctl.last.belief[chosen].sum() > 0.1  # the chosen option's collision mass
    assert u <= math.sqrt(2 * 4.5 * (57.0 - 50.0 - STOP_MARGIN)) + 1e-9
    assert ctl.decide(obs(0.1, [0.0, 0.0])) < 8.0  # standing: waits (patience 2 s)
    assert ctl.decide(obs(1.0, [0.0, 8.0])) < 8.0  # the other moves: waits
    assert ctl.decide(obs(2.5, [0.0, 0.0])) in (4.0, 8.0)  # waited 2.4 s, nobody moves: goes
    assert ctl.decide(obs(2.6, [0.0, 8.0])) in (4.0, 8.0)  # and does not stop again


def test_a_lone_ego_decides_as_the_full_computation_does():
    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    o = obs_for(0, [30.0], [8.0], [NEGOTIATION], [north], ["S"], [0])
    fast = BraidController(8.0, 0.7)
    assert fast.choose(o) == 8.0
    agents, k = fast.agents(o)
    ro = build_rollouts(agents, k, north.projection_angle, 10.0, 0.2)
    cls = braid_classes(*ro.expanded())
    bel = beliefs(cls.ids, cls.count, ro.weight, np.ones(ro.count), ro.ego_speed, 2)
    assert fast.last.rollouts == ro.count == 2 and fast.last.classes == cls.count == 1
    assert np.array_equal(fast.last.belief, bel)
    assert fast.last.entropy == (entropy(bel[0]), entropy(bel[1])) == (0.0, 0.0)


def test_a_users_parameters_survive_a_condition_that_sets_them():
    cfg = BraidConfig(stop_risk=0.8, w=0.3)
    c6 = make_controller("C6", 8.0, 0.7, cfg, keep=("stop_risk", "w"))
    assert c6.config.stop_risk == 0.8 and c6.config.risk_weight == 1.0  # C6's own value
    assert make_controller("C6", 8.0, 0.7, cfg).config.stop_risk == 0.6
    c1 = make_controller("C1", 8.0, 0.7, cfg, keep=("w",))
    assert c1.config.w == 1.0  # w = 1 is what C1 is


def test_interaction_set_drops_a_vehicle_that_cannot_arrive_before_the_ego_has_passed():
    from braid_controller.interaction import ConflictZones, interaction_set

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")
    zones = ConflictZones([north, west])
    assert zones.first[0, 1] < zones.last[0, 1]
    ego = AgentOptions(((north, 1.0),), ((4.0, 0.3), (8.0, 0.7)), 50.0)  # 10 m from x = 1.8
    near = AgentOptions(((west, 1.0),), ((4.0, 0.3), (8.0, 0.7)), 45.0)
    far = AgentOptions(((west, 1.0),), ((2.0, 0.3), (4.0, 0.7)), 0.0)  # ~50 m at <= 4 m/s
    kept, at = interaction_set([ego, near, far], 0, zones, horizon=10.0, length=4.7)
    assert at == 0 and [a.s0 for a in kept] == [50.0, 45.0]
    # without a horizon (C2-C5 below the budget) the far car stays
    assert len(interaction_set([ego, near, far], 0, zones)[0]) == 3
