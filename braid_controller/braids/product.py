"""Braid words of rollouts that are all combinations of per-strand options.

In a decision every rollout picks one option (path, speed) per vehicle, so what
happens between two strands depends only on *their two* options. This module
finds the crossings of every strand pair once per option pair (K_a x K_b small
tables instead of R rollouts), gathers each rollout's crossings from them, and
applies braidlab's ordering and running permutation vectorised over rollouts.
The result is identical to :func:`crossing_words_projected` on the expanded
arrays (same formulas, same tie rules), at a fraction of the work.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .. import kernel
from . import compiled
from .errors import BraidError
from .trajectories import (
    CrossingWords,
    LazyErrors,
    apply_crossings,
    finish_fallbacks,
    first_error,
    interpolate_crossings,
    no_crossings,
)


class Layout(NamedTuple):
    """Where every (strand pair, option pair) sits in the stacked option tables:
    combo c compares stacked rows ``ga[c]`` and ``gb[c]``; pair p = (pa[p], pb[p])
    starts at combo ``offset[p]`` (``option[:, pa] * kb + option[:, pb]`` within
    it); strand j's options start at stacked row ``voff[j]``."""

    pairs: list
    ga: np.ndarray
    gb: np.ndarray
    offset: np.ndarray
    voff: np.ndarray
    pa: np.ndarray
    pb: np.ndarray
    kb: np.ndarray

    def combos(self, option: np.ndarray) -> np.ndarray:
        """(R, P) combo index of every rollout's strand pairs."""
        return self.offset + option[:, self.pa] * self.kb + option[:, self.pb]


# Process-local cache keyed by the strands' option counts: a Layout is a pure
# function of them and never mutated, so sharing it between decisions is safe.
_LAYOUT: dict[tuple[int, ...], Layout] = {}


def layout(sizes: tuple[int, ...]) -> Layout:
    """The :class:`Layout` for strands with ``sizes`` options (cached)."""
    lay = _LAYOUT.get(sizes)
    if lay is None:
        n = len(sizes)
        voff = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
        ga, gb, offset = [], [], []
        for a, b in pairs:
            offset.append(sum(len(x) for x in ga))
            ga.append(voff[a] + np.repeat(np.arange(sizes[a]), sizes[b]))
            gb.append(voff[b] + np.tile(np.arange(sizes[b]), sizes[a]))
        lay = _LAYOUT[sizes] = Layout(
            pairs,
            np.concatenate(ga),
            np.concatenate(gb),
            np.array(offset),
            voff,
            np.array([a for a, _ in pairs], dtype=np.intp),
            np.array([b for _, b in pairs], dtype=np.intp),
            np.array([sizes[b] for _, b in pairs], dtype=np.intp),
        )
    return lay


class PairEvents:
    """Crossings of every strand pair for every option pair, in one batch."""

    def __init__(self, X: np.ndarray, Y: np.ndarray, ga, gb, tol: float) -> None:
        T = X.shape[1]
        d = X[ga] - X[gb]  # (combos, T): x'_a - x'_b
        combos = len(d)
        near = np.abs(d) < tol
        self.near = near.any(axis=1)
        self.particles = np.zeros(combos, dtype=bool)
        self.near_sample = np.full(combos, -1)
        if self.near.any():
            for c in np.flatnonzero(self.near):
                both = near[c] & (np.abs(Y[ga[c]] - Y[gb[c]]) < tol)
                hit = both if both.any() else near[c]
                self.particles[c] = bool(both.any())
                self.near_sample[c] = int(np.flatnonzero(hit)[0])
        sg = d > 0
        combo, k = np.divmod(np.flatnonzero(sg[:, 1:] != sg[:, :-1]), T - 1)
        ra, rb = ga[combo], gb[combo]
        X1k, X2k = X[ra, k], X[rb, k]
        x = (X1k, X[ra, k + 1], X2k, X[rb, k + 1])
        y = (Y[ra, k], Y[ra, k + 1], Y[rb, k], Y[rb, k + 1])
        tc, dY = interpolate_crossings(k, x, y)
        a_left = X1k < X2k
        self.ambiguous = np.zeros(combos, dtype=bool)
        self.amb_sample = np.full(combos, -1)
        amb = dY == 0
        if amb.any():
            for q in np.flatnonzero(amb)[::-1]:  # the first crossing of a combo wins
                self.ambiguous[combo[q]] = True
                self.amb_sample[combo[q]] = int(k[q])
        counts = np.bincount(combo, minlength=combos)
        E = int(counts.max()) if len(combo) else 0
        self.E = E
        self.tc = np.full((combos, E), np.inf)
        self.direction = np.zeros((combos, E), dtype=np.int64)
        self.a_left = np.zeros((combos, E), dtype=bool)
        if E:
            # a combo's crossings come in time order (flatnonzero is row-major)
            first = np.cumsum(counts) - counts
            slot = np.arange(len(combo)) - first[combo]
            self.tc[combo, slot] = tc
            self.direction[combo, slot] = np.where(a_left, dY, -dY)
            self.a_left[combo, slot] = a_left

    def live_columns(self, offset: np.ndarray) -> np.ndarray:
        """Flat (pair, slot) indices p * E + e where some option pair of pair p has
        an e-th crossing, in pair-major order."""
        if self.E == 0:
            return np.zeros(0, dtype=np.intp)
        # a pair's combos are contiguous from offset[p] (and every pair has one)
        live = np.logical_or.reduceat(np.isfinite(self.tc), offset, axis=0)  # (P, E)
        return np.flatnonzero(live)


def pair_events(X: np.ndarray, Y: np.ndarray, ga: np.ndarray, gb: np.ndarray, tol: float):
    """The :class:`PairEvents` of rows ``ga`` against rows ``gb`` (or the same
    attributes from the compiled kernel, which :mod:`braid_controller.kernel`
    chooses)."""
    if kernel.compiled():
        return compiled.pair_events(X, Y, ga, gb, tol)
    return PairEvents(X, Y, ga, gb, tol)


def product_crossing_words(
    xp_tab: Sequence[np.ndarray],
    yp_tab: Sequence[np.ndarray],
    option: np.ndarray,
    tol: float = 1e-10,
) -> CrossingWords:
    """Braid words of the rollouts ``option`` (R, n): rollout r has strand j on
    option ``option[r, j]`` of ``xp_tab[j]`` / ``yp_tab[j]`` (shape (K_j, T), the
    projected coordinates x', y' sampled at times 1..T)."""
    sizes = tuple(len(t) for t in xp_tab)
    if len(sizes) < 2:
        return no_crossings(len(option), len(sizes))
    return stacked_crossing_words(
        np.concatenate(xp_tab), np.concatenate(yp_tab), sizes, option, tol
    )


def stacked_crossing_words(
    X: np.ndarray, Y: np.ndarray, sizes: tuple[int, ...], option: np.ndarray, tol: float = 1e-10
) -> CrossingWords:
    """:func:`product_crossing_words` on the option tables stacked strand after
    strand: ``X``, ``Y`` (sum of sizes, T)."""
    n = len(sizes)
    R = len(option)
    if n < 2 or R == 0:
        return no_crossings(R, n)
    lay = layout(sizes)
    fast = kernel.compiled()
    ev = pair_events(X, Y, lay.ga, lay.gb, tol)
    if fast:
        order, rank, combo, bad = compiled.labels(X, Y, option, lay, ev.near | ev.ambiguous)
    else:
        rows = option + lay.voff  # (R, n): stacked row of each strand's option
        order = np.lexsort((Y[rows, 0], X[rows, 0]), axis=-1)  # label -> index
        rank = np.empty_like(order)
        rank[np.arange(R)[:, None], order] = np.arange(n)  # index -> label
        combo = lay.combos(option)  # (R, P)
        bad = (ev.near[combo] | ev.ambiguous[combo]).any(axis=1)
    errors = LazyErrors(bad, lambda r: _rollout_error(r, order[r], lay.pairs, ev, combo[r]))
    if ev.E == 0:
        return CrossingWords(np.zeros((R, 0), np.int64), np.zeros(R, np.int64), errors, n)
    # Only the rollouts that have a braid, and only the (pair, slot) columns where
    # some option pair has a crossing: in dense scenes half the rollouts fail and
    # most pairs never cross, and the sort below dominates otherwise.
    good = np.flatnonzero(~bad)
    if fast:
        words = _compiled_words(ev, lay, combo[good], rank[good], order[good], _Sub(errors, good))
    else:
        rows = _sorted_events(ev, lay, combo[good], rank[good], n)
        words = apply_crossings(
            n,
            *rows,
            bad=np.zeros(len(good), dtype=bool),
            order=order[good],
            errors=_Sub(errors, good),
        )
    gens = np.zeros((R, words.gens.shape[1]), np.int64)
    gens[good] = words.gens
    lengths = np.zeros(R, np.int64)
    lengths[good] = words.lengths
    times = None
    if words.times is not None:
        times = np.full((R, words.times.shape[1]), np.inf)
        times[good] = words.times
    return CrossingWords(gens, lengths, errors, n, times)


def _sorted_events(ev: PairEvents, lay, cg: np.ndarray, rank: np.ndarray, n: int) -> tuple:
    """The crossings of rollouts with option-pair combos ``cg`` (G, P) and
    labels ``rank`` (G, n), a row per rollout sorted by (time, sign with -
    first, left label, right label): (tc, direction, left, right, counts), the
    first four (G, width), padded with tc = inf."""
    live = ev.live_columns(lay.offset)  # (P * E,) flat (pair, slot) indices
    col_pair, col_slot = np.divmod(live, ev.E)
    picked = cg[:, col_pair]  # (G, C) combo of each live column
    tc = ev.tc[picked, col_slot]  # inf where no event
    direction = ev.direction[picked, col_slot]
    a_left = ev.a_left[picked, col_slot]
    la = rank[:, lay.pa[col_pair]]
    lb = rank[:, lay.pb[col_pair]]
    left = np.where(a_left, la, lb)
    right = np.where(a_left, lb, la)
    tie = ((direction + 1) * n + left) * n + right
    g_idx = np.arange(len(cg))[:, None]
    srt = np.lexsort((tie, tc), axis=-1)
    tc, direction = tc[g_idx, srt], direction[g_idx, srt]
    left, right = left[g_idx, srt], right[g_idx, srt]
    counts = np.count_nonzero(tc < np.inf, axis=1)
    width = int(counts.max()) if len(cg) else 0
    return tc[:, :width], direction[:, :width], left[:, :width], right[:, :width], counts


def _compiled_words(ev, lay, cg: np.ndarray, rank: np.ndarray, order: np.ndarray, errors):
    """:func:`_sorted_events` and :func:`apply_crossings` compiled: the same
    CrossingWords (rollouts with simultaneous crossings of strands that are
    not adjacent finished by the same Python as there)."""
    tc, direction, left, right, counts, gens, fallback = compiled.sorted_words(
        ev, np.ascontiguousarray(cg), np.ascontiguousarray(rank), lay.pa, lay.pb
    )
    lengths = counts.copy()
    finish_fallbacks(gens, lengths, errors, fallback, (tc, direction, left, right), order)
    return CrossingWords(gens, lengths, errors, rank.shape[1], tc - 1.0)


class _Sub:
    """Rows ``rows`` of an error list, as a list of their own (so that
    :func:`apply_crossings` on a subset records errors in the full batch)."""

    def __init__(self, errors, rows: np.ndarray) -> None:
        self.errors, self.rows = errors, rows

    def __setitem__(self, i: int, err) -> None:
        self.errors[int(self.rows[i])] = err


def _rollout_error(r, order, pairs, ev, combo_r) -> BraidError:
    """The error the expanded computation gives rollout r (same precedence)."""
    index = {p: k for k, p in enumerate(pairs)}

    def near_info(a: int, b: int):
        c = combo_r[index[(a, b)]]
        return (bool(ev.particles[c]), int(ev.near_sample[c])) if ev.near[c] else None

    amb = {
        key: int(ev.amb_sample[c]) for key, c in zip(pairs, combo_r, strict=True) if ev.ambiguous[c]
    }
    return first_error(r, order, near_info, amb)
