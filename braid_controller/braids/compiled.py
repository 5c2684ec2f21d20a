"""The crossing words of stacked option tables, compiled with numba: the same
arithmetic as :mod:`.product` (its :class:`~.product.PairEvents`, the sorted
events and braidlab's running permutation in
:func:`~.trajectories.apply_crossings`) as loops over the combos and rollouts,
one pass each instead of dozens of numpy calls on small arrays.

The numpy path stays the reference (:mod:`braid_controller.kernel` chooses);
the tests compare the two on random and recorded batches: identical
generators, lengths, errors and crossing times bit for bit (the same IEEE
operations in the same order; numba does not contract or reassociate floats
without ``fastmath``).

Units: the crossing times are in braidlab's sample units, as in the numpy path.
"""

from __future__ import annotations

from types import SimpleNamespace

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _near(X, Y, ga, gb, tol):
    """Per combo: any sample with |x'_a - x'_b| < tol, whether one of them also
    has |y'_a - y'_b| < tol (coincident particles), and the first sample of
    the latter if any, else of the former (-1: none)."""
    combos, T = ga.shape[0], X.shape[1]
    near = np.zeros(combos, np.bool_)
    particles = np.zeros(combos, np.bool_)
    sample = np.full(combos, -1, np.int64)
    for c in range(combos):
        a, b = ga[c], gb[c]
        first = -1
        for t in range(T):
            if abs(X[a, t] - X[b, t]) < tol:
                if first < 0:
                    first = t
                if abs(Y[a, t] - Y[b, t]) < tol:
                    particles[c] = True
                    sample[c] = t
                    break
        if first >= 0:
            near[c] = True
            if not particles[c]:
                sample[c] = first
    return near, particles, sample


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _crossings(X, Y, ga, gb):
    """Per combo its crossings in time order, padded: times ``tc`` (inf),
    ``direction`` (+-1, 0 where the sign is unresolved) and ``a_left``
    (strand a left of b before it); and per combo whether a crossing's sign
    is unresolved and the first such sample (-1: none)."""
    combos, T = ga.shape[0], X.shape[1]
    counts = np.zeros(combos, np.int64)
    for c in range(combos):
        a, b = ga[c], gb[c]
        prev = X[a, 0] - X[b, 0] > 0
        for k in range(1, T):
            now = X[a, k] - X[b, k] > 0
            if now != prev:
                counts[c] += 1
            prev = now
    E = counts.max() if combos else 0
    tc = np.full((combos, E), np.inf)
    direction = np.zeros((combos, E), np.int64)
    a_left = np.zeros((combos, E), np.bool_)
    ambiguous = np.zeros(combos, np.bool_)
    amb_sample = np.full(combos, -1, np.int64)
    for c in range(combos):
        a, b = ga[c], gb[c]
        slot = 0
        for k in range(T - 1):
            x1k, x1k1, x2k, x2k1 = X[a, k], X[a, k + 1], X[b, k], X[b, k + 1]
            if (x1k - x2k > 0) == (x1k1 - x2k1 > 0):
                continue
            y1k, y1k1, y2k, y2k1 = Y[a, k], Y[a, k + 1], Y[b, k], Y[b, k + 1]
            dtc = -(x2k - x1k) / ((x2k1 - x2k) - (x1k1 - x1k))
            tc[c, slot] = (k + 1.0) + dtc
            gap = (y1k + dtc * (y1k1 - y1k)) - (y2k + dtc * (y2k1 - y2k))
            dY = 1 if gap > 0 else (-1 if gap < 0 else 0)
            if dY == 0 and not ambiguous[c]:
                ambiguous[c] = True
                amb_sample[c] = k
            left = x1k < x2k
            a_left[c, slot] = left
            direction[c, slot] = dY if left else -dY
            slot += 1
    return tc, direction, a_left, ambiguous, amb_sample


@numba.njit(cache=True, nogil=True)
def _sorted_rows(events, cg, rank, pairs):
    """Each rollout's crossings (``events``: the combos' tc, direction and
    a_left; combos ``cg`` (G, P), labels ``rank`` (G, n); ``pairs``: each
    pair's strands) gathered pair after pair and sorted by (time, sign with -
    first, left label, right label), padded with tc = inf: (tc, direction,
    left, right, counts), the first four (G, width)."""
    tc, direction, a_left = events
    pa, pb = pairs
    G, P = cg.shape
    n = rank.shape[1]
    E = tc.shape[1]
    counts = np.zeros(G, np.int64)
    for g in range(G):
        for p in range(P):
            for e in range(E):
                if not tc[cg[g, p], e] < np.inf:
                    break
                counts[g] += 1
    width = counts.max() if G else 0
    tcs = np.full((G, width), np.inf)
    dirs = np.zeros((G, width), np.int64)
    lefts = np.zeros((G, width), np.int64)
    rights = np.zeros((G, width), np.int64)
    ties = np.zeros(width, np.int64)
    for g in range(G):
        m = 0
        for p in range(P):
            c = cg[g, p]
            la, lb = rank[g, pa[p]], rank[g, pb[p]]
            for e in range(E):
                t = tc[c, e]
                if not t < np.inf:
                    break
                d = direction[c, e]
                lft, rgt = (la, lb) if a_left[c, e] else (lb, la)
                tie = ((d + 1) * n + lft) * n + rgt
                # insertion (stable: equal keys keep the gathering order)
                i = m
                while i > 0 and (tcs[g, i - 1] > t or (tcs[g, i - 1] == t and ties[i - 1] > tie)):
                    tcs[g, i], ties[i] = tcs[g, i - 1], ties[i - 1]
                    dirs[g, i], lefts[g, i] = dirs[g, i - 1], lefts[g, i - 1]
                    rights[g, i] = rights[g, i - 1]
                    i -= 1
                tcs[g, i], ties[i], dirs[g, i], lefts[g, i], rights[g, i] = t, tie, d, lft, rgt
                m += 1
    return tcs, dirs, lefts, rights, counts


@numba.njit(cache=True, nogil=True)
def _permute(n, dirs, lefts, rights, counts):
    """braidlab's running permutation over sorted rows: (gens, fallback), a
    rollout whose next crossing is not between adjacent strands stopping there
    (``fallback``: finished in Python, as the numpy path does)."""
    G, width = dirs.shape
    gens = np.zeros((G, width), np.int64)
    fallback = np.zeros(G, np.bool_)
    pos = np.empty(n, np.int64)
    for g in range(G):
        for j in range(n):
            pos[j] = j
        for i in range(counts[g]):
            lft, rgt = lefts[g, i], rights[g, i]
            pl, pr = pos[lft], pos[rgt]
            if pr != pl + 1:
                fallback[g] = True
                break
            gens[g, i] = (pl + 1) * dirs[g, i]
            pos[lft], pos[rgt] = pr, pl
    return gens, fallback


@numba.njit(cache=True, nogil=True)
def _loops(gens, lengths, n, limit):
    """:func:`~.dynnikov.loop_coordinates` word by word: the same integer
    updates, and the overflow check at the same letters (every 8th of the
    batch's longest word and its last, for the words that have a letter there)."""
    W = gens.shape[0]
    L = lengths.max() if W else 0
    a = np.zeros((W, n), np.int64)
    b = np.full((W, n), -1, np.int64)
    overflow = np.zeros(W, np.bool_)
    for w in range(W):
        for t in range(L):
            g = gens[w, t]
            if g == 0:
                continue
            s = 1 if g > 0 else -1
            i1 = abs(g) - 1
            i2 = i1 + 1
            a1, a2, b1, b2 = a[w, i1], a[w, i2], b[w, i1], b[w, i2]
            b1p, b1n = max(b1, 0), min(b1, 0)
            b2p, b2n = max(b2, 0), min(b2, 0)
            sc = s * (a1 - a2) + (b1n - b2p)
            scn = min(sc, 0)
            a[w, i1] = a1 - s * (b1p + max(b2p + sc, 0))
            b[w, i1] = b2 + scn
            a[w, i2] = a2 - s * (b2n + min(b1n - sc, 0))
            b[w, i2] = b1 - scn
            if t % 8 == 7 or t == L - 1:
                big = False
                for c in range(n):
                    if abs(a[w, c]) > limit or abs(b[w, c]) > limit:
                        big = True
                if big:
                    overflow[w] = True
                    for c in range(n):
                        a[w, c], b[w, c] = 0, -1
    return np.concatenate((a, b), axis=1), overflow


@numba.njit(cache=True, nogil=True)
def _labels(first, option, lay, flagged):
    """Per rollout: ``order`` (label -> strand: strands sorted by x' then y' at
    the first sample, ties by index, as a stable lexsort), ``rank`` (its
    inverse), ``combo`` (R, P) each pair's option-pair combo and ``bad``:
    some combo ``flagged`` (coincident or ambiguous). ``first``: x', y' of
    every stacked row at the first sample; ``lay``: voff, offset, pa, pb, kb."""
    X0, Y0 = first
    voff, offset, pa, pb, kb = lay
    R, n = option.shape
    P = pa.shape[0]
    order = np.empty((R, n), np.int64)
    rank = np.empty((R, n), np.int64)
    combo = np.empty((R, P), np.int64)
    bad = np.zeros(R, np.bool_)
    for r in range(R):
        for i in range(n):
            x, y = X0[option[r, i] + voff[i]], Y0[option[r, i] + voff[i]]
            q = i
            while q > 0:
                o = order[r, q - 1]
                xo, yo = X0[option[r, o] + voff[o]], Y0[option[r, o] + voff[o]]
                if xo > x or (xo == x and yo > y):
                    order[r, q] = o
                    q -= 1
                else:
                    break
            order[r, q] = i
        for i in range(n):
            rank[r, order[r, i]] = i
        for p in range(P):
            c = offset[p] + option[r, pa[p]] * kb[p] + option[r, pb[p]]
            combo[r, p] = c
            if flagged[c]:
                bad[r] = True
    return order, rank, combo, bad


def labels(X: np.ndarray, Y: np.ndarray, option: np.ndarray, lay, flagged: np.ndarray) -> tuple:
    """(order, rank, combo, bad) of :func:`_labels` for a strand-pair layout."""
    first = (np.ascontiguousarray(X[:, 0]), np.ascontiguousarray(Y[:, 0]))
    arrays = (lay.voff.astype(np.int64), lay.offset.astype(np.int64), lay.pa, lay.pb, lay.kb)
    return _labels(first, np.ascontiguousarray(option, dtype=np.int64), arrays, flagged)


def loop_coordinates(gens: np.ndarray, lengths: np.ndarray, n: int, limit: int) -> tuple:
    """Compiled :func:`~.dynnikov.loop_coordinates` (integers: exact)."""
    return _loops(np.ascontiguousarray(gens, dtype=np.int64), lengths.astype(np.int64), n, limit)


def pair_events(X: np.ndarray, Y: np.ndarray, ga: np.ndarray, gb: np.ndarray, tol: float):
    """What :class:`~.product.PairEvents` holds, compiled (the same attributes)."""
    near, particles, near_sample = _near(X, Y, ga, gb, tol)
    tc, direction, a_left, ambiguous, amb_sample = _crossings(X, Y, ga, gb)
    return SimpleNamespace(
        near=near,
        particles=particles,
        near_sample=near_sample,
        ambiguous=ambiguous,
        amb_sample=amb_sample,
        tc=tc,
        direction=direction,
        a_left=a_left,
        E=tc.shape[1],
    )


def sorted_words(ev, cg: np.ndarray, rank: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> tuple:
    """The sorted crossings of rollouts with combos ``cg`` and labels ``rank``
    and their words: (tc, direction, left, right, counts, gens, fallback)."""
    tcs, dirs, lefts, rights, counts = _sorted_rows(
        (ev.tc, ev.direction, ev.a_left), cg, rank, (pa, pb)
    )
    gens, fallback = _permute(rank.shape[1], dirs, lefts, rights, counts)
    return tcs, dirs, lefts, rights, counts, gens, fallback


@numba.njit(cache=True, nogil=True)
def _row_less(rows, i, j):
    """Whether row i of ``rows`` comes before row j (lexicographic, signed)."""
    for c in range(rows.shape[1]):
        a, b = rows[i, c], rows[j, c]
        if a != b:
            return a < b
    return False


@numba.njit(cache=True, nogil=True)
def _row_groups(rows):
    """:func:`~.rows.row_groups`: a stable bottom-up merge sort of the row
    indices, then one pass cutting where a row changes."""
    W = rows.shape[0]
    idx = np.arange(W)
    tmp = np.empty(W, np.int64)
    width = 1
    while width < W:
        for lo in range(0, W, 2 * width):
            mid, hi = min(lo + width, W), min(lo + 2 * width, W)
            i, j, k = lo, mid, lo
            while i < mid and j < hi:
                # the left run wins ties: equal rows keep their index order
                if _row_less(rows, idx[j], idx[i]):
                    tmp[k] = idx[j]
                    j += 1
                else:
                    tmp[k] = idx[i]
                    i += 1
                k += 1
            # the runs' rests copied element by element: a slice assignment
            # compiles numba's shape-mismatch message (3 s of a cold start)
            for r in range(i, mid):
                tmp[k] = idx[r]
                k += 1
            for r in range(j, hi):
                tmp[k] = idx[r]
                k += 1
        idx, tmp = tmp, idx
        width *= 2
    inverse = np.empty(W, np.int64)
    first = np.empty(W, np.int64)
    g = -1
    for k in range(W):
        r = idx[k]
        if k == 0 or _row_less(rows, idx[k - 1], r):
            g += 1
            first[g] = r
        inverse[r] = g
    return first[: g + 1], inverse


def row_groups(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Compiled :func:`~.rows.row_groups` (intp arrays, as the reference's)."""
    first, inverse = _row_groups(np.ascontiguousarray(rows, dtype=np.int64))
    return first.astype(np.intp, copy=False), inverse.astype(np.intp, copy=False)
