"""Decisions above the rollout budget without enumerating every combination:
a core (enumerated or sampled) and pairwise factors for everyone else.

Enumerating every option combination costs 2 x 6^(k-1) rollouts for k
vehicles. Above the budget (:mod:`braid_controller.budget`, which chooses the
core) a decision is made on a *core* of vehicles and, for the vehicles outside
it, on their pairs with the ego. The "sample" approximation puts the ego and
the seven most relevant others in the core and samples it
(:func:`~braid_controller.rollouts.sample_options`, with the Miller-Madow
correction below). The "factored" one keeps the vehicles that matter most to
the ego (the soonest to come close to it under some option) in a core
enumerated exactly, as many as fit the budget, and models each remaining
vehicle j only through its pair with the ego:

* the core's belief over braids of the core's strands, per ego option, as in
  the exact computation;
* per remaining vehicle j, the belief over the braid of the (ego, j) pair (a
  2-strand braid, so its class is the exponent sum of the pair's crossings) of
  every (ego option, option of j), weighted by j's option probability and the
  pair's P(no collision).

Given the ego's option the vehicles' options are independent, so if the
outcomes of these factors were independent and their collision terms
multiplied, the joint belief would be their product: its normalised entropy is
the sum of the factors' entropies, and its collision-free mass the product of
theirs. That is the approximation; what it leaves out is the braid's memory of
*which order* the ego meets the remaining vehicles in relative to the core (and
the remaining vehicles' crossings with each other, which do not depend on the
ego's choice). Its agreement with exact enumeration is measured in
EXPERIMENTS.md (``tools/approx_agreement.py``).

The cost is one exact enumeration within the budget plus K_ego x K_j option
pairs per remaining vehicle: linear in the number of vehicles instead of
exponential.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import kernel, pair_kernel
from .belief import beliefs, collision_probability, rollout_classes
from .braids.product import pair_events
from .rollouts import OptionTables, pair_minima, rollouts_of


@dataclass
class FactoredBelief:
    """The approximate belief of one decision: ``entropy`` (nats) and
    ``mass`` (collision-free mass) per ego speed option; ``rollouts``: the core's
    rollouts plus the pair factors' option pairs; ``classes``: the core's braid
    classes plus the pair factors' classes; ``core``: the vehicles enumerated
    exactly (indices into the tables)."""

    entropy: tuple[float, ...]
    mass: np.ndarray
    rollouts: int
    classes: int
    unclassified: int
    core: tuple[int, ...]
    core_belief: np.ndarray
    #: collision-free mass per ego option counting only the ego's own collisions
    #: (None unless asked: ``ego_pairs``)
    ego_mass: np.ndarray | None = None


def factored_belief(
    tab: OptionTables,
    core: Sequence[int],
    *,
    a: float,
    delta: float,
    clustering: bool = True,
    form: str = "normalized",
    draws: int | None = None,
    rng: np.random.Generator | None = None,
    ego_pairs: bool = False,
) -> FactoredBelief:
    """The factored belief of tables ``tab`` with ``core`` (indices, the ego
    among them) enumerated exactly, or, with ``draws`` rollouts, sampled
    (:func:`~braid_controller.rollouts.sample_options` with ``rng``); the
    collision sigmoid's ``a`` (1/m) and ``delta`` (m); ``clustering`` False makes
    every option pair its own outcome (C4, C5); ``form``: the entropy form (see
    :func:`~braid_controller.belief.entropy`).

    A sampled core's plug-in entropy is biased low by about (S - 1) / (2 m) for
    S classes seen in m draws, more for the option that meets more classes; the
    normalised entropy gets that Miller-Madow correction (agreement with exact
    enumeration on recorded flow states: EXPERIMENTS.md).

    ``ego_pairs``: also the collision-free mass that counts only collisions
    between the ego and another vehicle (``ego_mass``; the pair factors are
    the ego's pairs already)."""
    K = tab.ego_speeds
    sub = tab.subset(core)
    ro = rollouts_of(sub, draws, rng, ego_pairs=ego_pairs)
    cls = rollout_classes(ro, clustering=clustering)
    pnc = 1.0 - collision_probability(ro.d_min, a, delta)
    core_bel = beliefs(cls.ids, cls.count, ro.weight, pnc, ro.ego_speed, K)
    bias = np.zeros(K)
    if not ro.exact and form == "normalized":
        per_option = max(draws // K, 1)
        bias = (np.count_nonzero(core_bel > 0, axis=1) - 1).clip(0) / (2 * per_option)
    factors = [core_bel]
    rollouts, classes, unclassified = ro.count, cls.count, cls.unclassified
    in_core = set(core)
    rest = [j for j in range(len(tab.sizes)) if j not in in_core]
    if rest:
        pair_bel, n_cls, n_bad, n_pairs = pair_beliefs(tab, rest, a, delta, clustering)
        factors += pair_bel
        rollouts += n_pairs
        classes += n_cls
        unclassified += n_bad
    masses = [f.sum(axis=1) for f in factors]
    mass = np.prod(masses, axis=0)
    h = tuple(_product_entropy([f[u] for f in factors], form) + bias[u] for u in range(K))
    ego_mass = None
    if ego_pairs:
        pnc_ego = 1.0 - collision_probability(ro.d_min_ego, a, delta)
        core_ego = np.bincount(ro.ego_speed, weights=ro.weight * pnc_ego, minlength=K)
        ego_mass = np.prod([core_ego, *masses[1:]], axis=0)
    return FactoredBelief(h, mass, rollouts, classes, unclassified, tuple(core), core_bel, ego_mass)


def pair_beliefs(
    tab: OptionTables, rest: Sequence[int], a: float, delta: float, clustering: bool
) -> tuple[list[np.ndarray], int, int, int]:
    """Per vehicle j of ``rest``, ``bel[u, c]``: mass of the (ego, j) pair's braid
    class c among the option pairs with ego speed u (weighted by j's option
    probability and the pair's P(no collision)); all pairs in one batch of
    crossing events. Returns the beliefs, their class count, the option pairs
    whose braid could not be computed (each its own class) and the option pairs.
    For a scene of the ego and one other vehicle this is the exact belief."""
    e = tab.rows(tab.ego)
    ego_rows = np.arange(e.start, e.stop)
    fast = kernel.compiled()
    ga, gb, owner = _pair_rows(tab, rest, fast)
    ev = pair_events(tab.X, tab.Y, ga, gb, 1e-10)
    bad = ev.near | ev.ambiguous
    # a 2-strand braid is sigma_1^m: its class is the exponent sum m
    expo = ev.direction.sum(axis=1) if ev.E else np.zeros(len(ga), dtype=np.int64)
    d = pair_minima(tab.C, ga, gb)
    pnc = 1.0 - collision_probability(d, a, delta)
    if fast:
        kj = np.array([tab.sizes[j] for j in rest], np.int64)
        w_off = np.concatenate(([0], np.cumsum(kj)[:-1]))
        w_all = np.concatenate([tab.weights[j] for j in rest])
        out = pair_kernel.pair_classes(
            (expo, bad, pnc, ga, bool(clustering)),
            (owner, kj, w_off, w_all),
            e.start,
            tab.ego_speeds,
        )
        return out, sum(o.shape[1] for o in out), int(bad.sum()), len(ga)
    out, n_cls, start = [], 0, 0
    for j, m in zip(rest, owner, strict=True):
        sl = slice(start, start + m)
        start += m
        kj = tab.sizes[j]
        u = (ga[sl] - ego_rows[0]) % tab.ego_speeds
        w = np.tile(tab.weights[j], len(ego_rows))
        nb = bad[sl]
        if clustering:
            ids = np.zeros(m, dtype=np.intp)
            _, inv = np.unique(expo[sl][~nb], return_inverse=True)
            ids[~nb] = inv.reshape(-1)
        else:
            ids = np.tile(np.arange(kj), len(ego_rows))
        count = int(ids[~nb].max()) + 1 if (~nb).any() else 0
        if nb.any():  # each unclassifiable option pair is its own outcome
            ids[nb] = count + np.arange(int(nb.sum()))
            count += int(nb.sum())
        out.append(beliefs(ids, count, w, pnc[sl], u, tab.ego_speeds))
        n_cls += count
    return out, n_cls, int(bad.sum()), len(ga)


def _pair_rows(tab: OptionTables, rest: Sequence[int], fast: bool) -> tuple:
    """(ga, gb, owner): the option rows of every (ego option, option of j)
    pair, j in ``rest`` in order, ego option-major; ``owner``: pairs per j."""
    if fast:
        return pair_kernel.pair_rows(tab.row_starts, np.array(rest, np.int64), tab.ego)
    e = tab.rows(tab.ego)
    ego_rows = np.arange(e.start, e.stop)
    ga, gb, owner = [], [], []
    for j in rest:
        r = tab.rows(j)
        rows = np.arange(r.start, r.stop)
        ga.append(np.repeat(ego_rows, len(rows)))  # ego option-major
        gb.append(np.tile(rows, len(ego_rows)))
        owner.append(len(ga[-1]))
    return np.concatenate(ga), np.concatenate(gb), owner


def _product_entropy(masses: Sequence[np.ndarray], form: str) -> float:
    """Entropy (nats) of the product of independent class masses: the sum of the
    factors' entropies when normalised (+inf when a factor has no mass left);
    unnormalised, ``-sum m log m`` of the product measure, which is
    ``sum_f h_f prod_{g != f} M_g`` (h_f the factor's own ``-sum m log m``, M_g
    a factor's total)."""
    ms = [m[m > 0] for m in masses]
    totals = [float(m.sum()) for m in ms]
    if form == "normalized":
        if min(totals) <= 1e-300:
            return math.inf
        h = 0.0
        for m, t in zip(ms, totals, strict=True):
            p = m / t
            h -= float((p * np.log(p)).sum())
        return h
    if form == "unnormalized":
        h = 0.0
        for f, m in enumerate(ms):
            rest = math.prod(t for g, t in enumerate(totals) if g != f)
            h += rest * float(-(m * np.log(m)).sum())
        return h
    raise ValueError(f"entropy form must be 'normalized' or 'unnormalized', got {form!r}")
