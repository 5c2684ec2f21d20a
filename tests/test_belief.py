"""Braid classes, beliefs and entropies (braid_controller.belief)."""

from __future__ import annotations

import math

import numpy as np
import pytest  # noqa: F401
from scenes import Line, two_strands

from braid_controller.belief import beliefs, braid_classes, collision_probability, entropy
from braid_controller.braids import crossing_words, crossing_words_projected
from braid_controller.rollouts import AgentOptions, build_rollouts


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


def test_braid_keys_group_timing_variants_and_c4_separates_them():
    xa, ya = two_strands(5.3)
    xb, yb = two_strands(12.7)  # same crossing, other time
    xc, yc = two_strands(12.7)
    yc = -yc  # crossing on the other side: another braid
    xp = np.concatenate([xa, xb, xc], axis=1)
    yp = np.concatenate([ya, yb, yc], axis=1)
    cls = braid_classes(xp, yp, clustering=True)
    assert cls.ids[0] == cls.ids[1] != cls.ids[2]
    assert cls.count == 2 and cls.unclassified == 0
    c4 = braid_classes(xp, yp, clustering=False)
    assert len(set(c4.ids.tolist())) == 3


def test_unclassifiable_rollout_is_its_own_outcome_and_counted():
    xa, ya = two_strands(5.3)
    xb, yb = two_strands(5.0)  # strand 1 sits on x' = 0 at sample 5: coincident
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
