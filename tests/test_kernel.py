"""The compiled braid kernel against the numpy reference (braid_controller.kernel):
the same crossing words, errors and crossing times bit for bit, and the same
decisions."""

from __future__ import annotations

import numpy as np
import pytest
from scenes import five_cars

from braid_controller import kernel
from braid_controller.braids.product import stacked_crossing_words
from braid_controller.policy import BraidController
from braid_controller.rollouts import build_rollouts, link_followers


def _both(X, Y, sizes, option):
    out = []
    for kind in kernel.KERNELS:
        with kernel.using(kind):
            out.append(stacked_crossing_words(X, Y, sizes, option))
    return out


def _same(a, b) -> tuple[int, int]:
    """Assert two CrossingWords are identical; (rollouts, errors) compared."""
    assert a.n == b.n
    assert np.array_equal(a.lengths, b.lengths)
    assert a.gens.shape == b.gens.shape and np.array_equal(a.gens, b.gens)
    assert (a.times is None) == (b.times is None)
    if a.times is not None:
        assert a.times.tobytes() == b.times.tobytes()  # floats bit for bit
    errors = 0
    for r in range(len(a.lengths)):
        ea, eb = a.errors[r], b.errors[r]
        assert type(ea) is type(eb)
        if ea is not None:
            errors += 1
            assert (ea.strands, ea.sample, str(ea)) == (eb.strands, eb.sample, str(eb))
    return len(a.lengths), errors


def test_compiled_words_equal_the_reference_on_random_batches():
    rng = np.random.default_rng(7)
    total = errors = 0
    for trial in range(300):
        n, T = int(rng.integers(2, 7)), int(rng.integers(2, 30))
        sizes = tuple(int(k) for k in rng.integers(1, 4, size=n))
        start = np.repeat(rng.normal(size=n) * 3, sizes)[:, None]
        X = start + np.cumsum(rng.normal(size=(sum(sizes), T)), axis=1)
        Y = rng.normal(size=(sum(sizes), T))
        if trial % 4 == 0:  # on a grid: simultaneous crossings, coincidences, ties
            X = np.round(X)
        if trial % 3 == 0:
            Y = np.round(Y)
        option = np.indices(sizes).reshape(n, -1).T
        if trial % 5 == 0:  # a sampled subset, repeats included
            option = option[rng.integers(0, len(option), size=len(option) + 3)]
        a, b = _both(X, Y, sizes, option)
        r, e = _same(a, b)
        total, errors = total + r, errors + e
    assert total > 5000 and errors > 200  # the degenerate cases were exercised


def test_simultaneous_crossings_of_strands_not_adjacent_are_finished_alike():
    """Three strands meet x' = 0 at one time (braidlab takes the adjacent pair
    first): the compiled permutation stops there and Python finishes it."""
    X = np.array([[-1.0, 1.0], [0.0, 0.0], [1.0, -1.0]])
    Y = np.array([[0.0, 0.0], [-1.0, -1.0], [1.0, 1.0]])
    X[1] = [-0.5, 0.5]  # strand 1 crosses the others at the same time, not between them
    a, b = _both(X, Y, (1, 1, 1), np.zeros((1, 3), dtype=np.intp))
    _same(a, b)
    assert a.word(0) == b.word(0) and len(a.word(0)) == 3


def _five_car_agents():
    """The five-car scene's agents as C2 models them, without and with
    following: (agents, ego index) twice."""
    _, o = five_cars()
    agents, k = BraidController(8.0, 0.7).agents(o)
    return [(agents, k), (link_followers(agents, 4.7), k)]


def test_compiled_words_equal_the_reference_on_recorded_scenes():
    """Rollouts of five cars (2,592 combinations), with and without following."""
    for agents, k in _five_car_agents():
        ro = build_rollouts(agents, k, 0.3, horizon=10.0, dt=0.2)
        a, b = _both(ro.X, ro.Y, ro.sizes, ro.option)
        total, _ = _same(a, b)
        assert total == len(ro.option) and a.gens.shape[1] > 0


def _decisions(make) -> list:
    """The five-car scene's decision by a controller ``make()`` under each
    kernel, as the bytes of its choice, entropies, costs, masses and counts."""
    _, o = five_cars()
    seen = []
    for kind in kernel.KERNELS:
        with kernel.using(kind):
            ctl = make()
            u = ctl.decide(o)
            d = ctl.last
            fields = (u, d.entropy, d.cost, d.mass, d.classes, d.rollouts)
            seen.append([np.asarray(x, dtype=float).tobytes() for x in fields])
    return seen


def test_decisions_are_the_same_under_both_kernels():
    a, b = _decisions(lambda: BraidController(8.0, 0.7))
    assert a == b


def test_the_kernel_is_chosen_by_its_variable(monkeypatch):
    saved = kernel.current()
    try:
        for value, want in (("numpy", "numpy"), ("numba", "numba"), ("", "numba")):
            monkeypatch.setenv(kernel.VARIABLE, value)
            kernel.reset()
            assert kernel.current() == want
        monkeypatch.setenv(kernel.VARIABLE, "cuda")
        kernel.reset()
        with pytest.raises(ValueError, match="BRAID_KERNEL='cuda': allowed numba, numpy"):
            kernel.current()
    finally:
        monkeypatch.setenv(kernel.VARIABLE, saved)
        kernel.reset()
    with pytest.raises(ValueError, match="allowed"):
        with kernel.using("fortran"):
            pass


def test_the_command_line_refuses_a_kernel_that_does_not_exist(monkeypatch, capsys):
    from sumo_net.study import cli

    saved = kernel.current()
    monkeypatch.setenv(kernel.VARIABLE, "cuda")
    kernel.reset()
    try:
        assert cli.main(["conditions"]) == 2
    finally:
        monkeypatch.setenv(kernel.VARIABLE, saved)
        kernel.reset()
    assert "BRAID_KERNEL='cuda': allowed numba, numpy" in capsys.readouterr().err


def test_compiled_rollout_tables_equal_the_reference():
    from braid_controller.geometry import Polyline
    from braid_controller.rollouts import PathAtlas, pair_minima

    rng = np.random.default_rng(3)

    class Path:
        def __init__(self, pts):
            self.polyline = Polyline(pts)

    paths = [Path(np.cumsum(rng.normal(size=(int(rng.integers(2, 9)), 2)) * 5, axis=0))
             for _ in range(6)]  # fmt: skip
    atlas = PathAtlas(paths)
    path = rng.integers(0, len(paths), size=40)
    s = rng.uniform(-10, 60, size=(40, 25))
    s[0, :3] = [0.0, atlas.length[path[0]], -0.0]  # the ends exactly
    for after_end in ("extend", "stay"):
        pts = []
        for kind in kernel.KERNELS:
            with kernel.using(kind):
                pts.append(atlas.points_at(path, s, after_end))
        assert pts[0].shape == pts[1].shape and pts[0].tobytes() == pts[1].tobytes()
    for T in (1, 2, 30):
        C = rng.normal(size=(12, T)) + 1j * rng.normal(size=(12, T))
        C[3] = C[2]  # coincident rows: no relative motion
        C[5, : T // 2] = C[4, : T // 2]
        ga, gb = np.repeat(np.arange(12), 12), np.tile(np.arange(12), 12)
        out = []
        for kind in kernel.KERNELS:
            with kernel.using(kind):
                out.append(pair_minima(C, ga, gb))
        assert out[0].tobytes() == out[1].tobytes()


def test_the_recommended_drivers_decisions_are_the_same_under_both_kernels():
    from braid_controller.catalogue import make_controller
    from sumo_net.study.conditions import DEFAULT

    a, b = _decisions(lambda: make_controller(DEFAULT, 8.0, 0.7))
    assert a == b


def test_the_compiled_order_of_passage_equals_the_reference_on_random_scenes():
    """Random cars on crossing, merging and U-turn paths, in and before the box,
    standing and moving, revealed or not: the same cap for every car."""
    from scenes import Line, obs_for

    from braid_controller.config import BraidConfig
    from braid_controller.observation import EXECUTION, NEGOTIATION
    from braid_controller.pass_order import PassOrder

    rng = np.random.default_rng(11)
    turn = Line(4, (-60, 0), (1, 0), length=120, entry=57, lane="W")
    turn.turnaround = True
    paths = [
        Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S"),
        Line(1, (-60, 0), (1, 0), length=120, entry=57, lane="W"),
        Line(2, (3.0, -60), (0, 1), length=120, entry=57, lane="S2"),
        Line(3, (-60, -70), (1, 0), length=120, entry=57, lane="W"),
        turn,
        Line(5, (60, 1.0), (-1, 0), length=120, entry=57, lane="E"),
    ]
    lanes = ["S", "W", "S2", "E"]
    own_paths = {"S": [0], "W": [1, 3, 4], "S2": [2], "E": [5]}
    orders = [PassOrder(), PassOrder(box_clear=True, until_revealed=False, hard_decel=np.inf)]
    compared = 0
    for _ in range(150):
        n = int(rng.integers(2, 9))
        lane = [lanes[i] for i in rng.integers(0, len(lanes), size=n)]
        s = rng.uniform(20, 75, size=n)
        s[rng.random(n) < 0.1] = np.nan  # a car without a place on the paths
        v = rng.choice([0.0, 0.3, 2.0, 8.0, 13.9], size=n)
        zone = [EXECUTION if x >= 57 else NEGOTIATION for x in s]
        known = [int(rng.choice(own_paths[ln])) if rng.random() < 0.5 else -1 for ln in lane]
        for ego in range(n):
            if not np.isfinite(s[ego]):
                continue
            kn = list(known)
            kn[ego] = int(rng.choice(own_paths[lane[ego]]))
            o = obs_for(ego, s, v, zone, paths, lane, kn, ids=[f"c{j}" for j in rng.permutation(n)])
            for params in orders:
                u = float(rng.choice([0.0, 6.0, 13.9]))
                out = []
                for kind in kernel.KERNELS:
                    with kernel.using(kind):
                        out.append(params.build(BraidConfig())(o, u, None))
                assert np.float64(out[0]).tobytes() == np.float64(out[1]).tobytes(), (o, out)
                compared += out[0] != u
    assert compared > 100  # the cap bound often, not only passed the command through


def test_compiled_pair_factors_equal_the_reference():
    """The pair beliefs of every vehicle with the ego, clustered or not, with and
    without following (unclassifiable pairs included)."""
    from braid_controller.factored import pair_beliefs
    from braid_controller.rollouts import option_tables

    for agents, k in _five_car_agents():
        tab = option_tables(agents, k, 0.3, horizon=10.0, dt=0.2)
        rest = [j for j in range(len(agents)) if j != k]
        for clustering in (True, False):
            out = []
            for kind in kernel.KERNELS:
                with kernel.using(kind):
                    out.append(pair_beliefs(tab, rest, 1.5, 4.0, clustering))
            (bel_a, *ca), (bel_b, *cb) = out
            assert ca == cb
            assert [b.shape for b in bel_a] == [b.shape for b in bel_b]
            assert all(x.tobytes() == y.tobytes() for x, y in zip(bel_a, bel_b, strict=True))


def test_compiled_following_equals_the_reference():
    """Followers held behind their leaders (queues of four cars on one lane and
    two on another, leaders on the same or other paths)."""
    from scenes import Line, obs_for

    from braid_controller.observation import NEGOTIATION
    from braid_controller.rollouts import follow_leaders, option_tables

    paths = [
        Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S"),
        Line(1, (0, -60), (1, 1), length=120, entry=57, lane="S"),
        Line(2, (-60, 0), (1, 0), length=120, entry=57, lane="W"),
    ]
    rng = np.random.default_rng(5)
    for _ in range(20):
        s = np.concatenate([np.sort(rng.uniform(0, 55, 4)), np.sort(rng.uniform(0, 55, 2))])
        v = rng.uniform(0, 13.9, 6)
        o = obs_for(0, s, v, [NEGOTIATION] * 6, paths, ["S"] * 4 + ["W"] * 2, [0, -1, 1, -1, 2, -1])
        agents, k = BraidController(8.0, 0.7).agents(o)
        agents = link_followers(agents, 4.7)
        assert sum(a.leader is not None for a in agents) >= 3
        sizes = [len(a.paths) * len(a.speeds) for a in agents]
        tab = option_tables(agents, k, 0.3, horizon=10.0, dt=0.2)
        arc = rng.uniform(0, 120, size=(sum(sizes), len(tab.times))).cumsum(axis=1) / 20
        out = []
        for kind in kernel.KERNELS:
            with kernel.using(kind):
                out.append(follow_leaders(agents, sizes, arc))
        assert out[0].tobytes() == out[1].tobytes()
        assert not np.array_equal(out[0], arc)  # someone was held back


def test_compiled_dynnikov_coordinates_equal_the_reference():
    """Random words of mixed lengths, some long enough to overflow (reported
    and reset at the same letters)."""
    from braid_controller.braids.dynnikov import loop_coordinates

    rng = np.random.default_rng(2)
    for n, L in ((2, 5), (3, 40), (4, 120), (6, 300)):
        W = 60
        lengths = rng.integers(0, L + 1, size=W)
        gens = np.zeros((W, L), dtype=np.int64)
        for w, m in enumerate(lengths):
            gens[w, :m] = rng.integers(1, n, size=m) * rng.choice([-1, 1], size=m)
        if n > 2:  # (sigma_1 sigma_2^-1)^k grows geometrically: these overflow
            lengths[:5] = L
            gens[:5] = np.tile([1, -2], L)[:L]
        out = []
        for kind in kernel.KERNELS:
            with kernel.using(kind):
                out.append(loop_coordinates(gens, lengths, n))
        (ca, oa), (cb, ob) = out
        assert np.array_equal(ca, cb) and np.array_equal(oa, ob)
        if L >= 120:
            assert oa.any()  # the overflow path was taken


def test_compiled_row_groups_equal_the_reference():
    from braid_controller.braids.rows import row_groups

    rng = np.random.default_rng(11)
    for trial in range(200):
        W, C = int(rng.integers(1, 400)), int(rng.integers(1, 25))
        # few distinct values and trailing zeros: many equal rows and long
        # common prefixes, as zero-padded words have
        rows = rng.integers(-3, 4, size=(W, C))
        rows[:, int(rng.integers(0, C + 1)) :] = 0
        if trial % 3 == 0:
            rows = rows[rng.integers(0, W, size=W)]  # repeats
        out = []
        for kind in kernel.KERNELS:
            with kernel.using(kind):
                out.append(row_groups(rows))
        (f_a, i_a), (f_b, i_b) = out
        assert f_a.dtype == f_b.dtype and i_a.dtype == i_b.dtype
        assert np.array_equal(f_a, f_b) and np.array_equal(i_a, i_b), trial


def test_compiled_option_draws_equal_numpys_choice():
    from braid_controller.rollouts import sample_options

    rng = np.random.default_rng(5)
    for trial in range(200):
        n = int(rng.integers(2, 9))
        sizes = [int(k) for k in rng.integers(1, 7, size=n)]
        w_rows = [rng.random(k) ** 3 for k in sizes]  # uneven, some near 0
        if trial % 7 == 0:
            w_rows[0][:] = 0.0
            w_rows[0][-1] = 1.0
        ego, draws, seed = int(rng.integers(0, n)), int(rng.integers(1, 3000)), int(trial)
        out, after = [], []
        for kind in kernel.KERNELS:
            g = np.random.default_rng(seed)
            with kernel.using(kind):
                out.append(sample_options(sizes, ego, w_rows, draws, g))
            after.append(g.random())  # the stream left where choice leaves it
        (o_a, w_a), (o_b, w_b) = out
        assert np.array_equal(o_a, o_b) and w_a.tobytes() == w_b.tobytes(), trial
        assert after[0] == after[1]
