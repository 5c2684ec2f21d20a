"""The factored belief: a core and pair factors (braid_controller.factored)."""

from __future__ import annotations

import numpy as np
import pytest
from scenes import five_cars, tables

from braid_controller.belief import beliefs, braid_classes, collision_probability, entropy
from braid_controller.policy import BraidController


def test_factored_belief_is_exact_with_everyone_in_the_core_or_one_other():
    from braid_controller.factored import factored_belief
    from braid_controller.rollouts import rollouts_of

    _, o = five_cars()
    ctl = BraidController(8.0, 0.7)
    agents, k, tab = tables(o, ctl)
    ro = rollouts_of(tab)
    for clustering in (True, False):
        cls = braid_classes(*ro.expanded(), clustering=clustering)
        pnc = 1.0 - collision_probability(ro.d_min, 1.0, 3.0)
        bel = beliefs(cls.ids, cls.count, ro.weight, pnc, ro.ego_speed, 2)
        fb = factored_belief(tab, range(len(agents)), a=1.0, delta=3.0, clustering=clustering)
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
            f2 = factored_belief(pair, [pair.ego], a=1.0, delta=3.0, clustering=clustering)
            assert f2.entropy == pytest.approx((entropy(b2[0]), entropy(b2[1])))
            assert np.allclose(f2.mass, b2.sum(axis=1))
