"""The pair factors' per-vehicle loop compiled with numba: for every vehicle
outside the core, its option pairs with the ego, their braid classes (the
exponent sum of sigma_1, B_2 being the integers) and the belief of each class
per ego speed (:func:`~braid_controller.factored.pair_beliefs`). The same
sums in the same order as numpy's ``bincount`` (index order), so the beliefs
are equal bit for bit; :mod:`braid_controller.kernel` chooses which runs.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _pair_rows(starts, rest, ego):
    """Option rows of every (ego option, option of j) pair, j in ``rest`` in
    order, ego option-major: (ga, gb, owner: pairs per j)."""
    e0, e1 = starts[ego], starts[ego + 1]
    owner = np.empty(rest.shape[0], np.int64)
    for i in range(rest.shape[0]):
        owner[i] = (starts[rest[i] + 1] - starts[rest[i]]) * (e1 - e0)
    total = owner.sum()
    ga = np.empty(total, np.int64)
    gb = np.empty(total, np.int64)
    q = 0
    for i in range(rest.shape[0]):
        j = rest[i]
        for eo in range(e0, e1):
            for r in range(starts[j], starts[j + 1]):
                ga[q], gb[q] = eo, r
                q += 1
    return ga, gb, owner


@numba.njit(cache=True, nogil=True)
def _pair_classes(pairs, owner, kj, weights, e0, speeds):
    """Per vehicle (``owner[i]`` pairs, ``kj[i]`` options, weights from
    ``weights[1]`` at offset ``weights[0][i]``) its beliefs bel[u, c] flat
    (offsets and class counts returned beside them)."""
    expo, bad, pnc, ga, clustering = pairs
    w_off, w_all = weights
    n = owner.shape[0]
    counts = np.zeros(n, np.int64)
    ids = np.empty(ga.shape[0], np.int64)
    start = 0
    for i in range(n):
        m, k = owner[i], kj[i]
        good = 0
        for q in range(start, start + m):
            good += not bad[q]
        if clustering:
            vals = np.empty(good, np.int64)
            g = 0
            for q in range(start, start + m):
                if not bad[q]:
                    vals[g] = expo[q]
                    g += 1
            vals = np.unique(vals)
            for q in range(start, start + m):
                ids[q] = np.searchsorted(vals, expo[q]) if not bad[q] else 0
            count = vals.shape[0]
        else:
            count = 0
            for q in range(start, start + m):
                ids[q] = (q - start) % k
                if not bad[q] and ids[q] + 1 > count:
                    count = ids[q] + 1
        extra = 0
        for q in range(start, start + m):
            if bad[q]:  # each unclassifiable option pair is its own outcome
                ids[q] = count + extra
                extra += 1
        counts[i] = count + extra
        start += m
    offsets = np.zeros(n + 1, np.int64)
    for i in range(n):
        offsets[i + 1] = offsets[i] + speeds * counts[i]
    bel = np.zeros(offsets[n])
    start = 0
    for i in range(n):
        c = counts[i]
        for q in range(start, start + owner[i]):
            u = (ga[q] - e0) % speeds
            w = w_all[w_off[i] + (q - start) % kj[i]]
            bel[offsets[i] + u * c + ids[q]] += w * pnc[q]
        start += owner[i]
    return bel, offsets, counts


def pair_rows(starts: np.ndarray, rest: np.ndarray, ego: int) -> tuple:
    """(ga, gb, owner) of :func:`_pair_rows`: the option-row pairs of the ego
    with every vehicle of ``rest`` (``starts``: each vehicle's first row)."""
    return _pair_rows(starts, rest, ego)


def pair_classes(pairs: tuple, tables: tuple, e0: int, speeds: int) -> list[np.ndarray]:
    """Per vehicle of ``rest`` its belief bel[u, c] ((speeds, classes) views of
    one array): ``pairs`` (exponent sums, unclassifiable, P(no collision), ego
    rows, clustering), ``tables`` (pairs per vehicle, options per vehicle,
    weights' offsets, all weights)."""
    owner, kj, w_off, w_all = tables
    bel, offsets, counts = _pair_classes(pairs, owner, kj, (w_off, w_all), e0, speeds)
    return [bel[offsets[i] : offsets[i + 1]].reshape(speeds, counts[i]) for i in range(len(owner))]
