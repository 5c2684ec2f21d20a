"""The rollouts' two inner loops compiled with numba: the points of every
option on the junction's paths (:meth:`~.rollouts.PathAtlas.points_at`) and
the closest approach of every option pair on each segment (for
:func:`~.rollouts.segment_min` on the pair tables). The same IEEE operations
in the same order as the numpy reference, so the tables are equal bit for bit
(the tests compare them); :mod:`braid_controller.kernel` chooses which runs.

Units: m.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _right(a, lo, hi, v):
    """numpy's ``searchsorted(side="right")`` within ``a[lo:hi]`` (sorted): the
    first index there whose value is above ``v`` (``hi`` if none)."""
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] <= v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True, nogil=True)
def _points(atlas, path, s, extend):
    """Points (Q, T, 2) of atlas paths ``path`` (Q,) at arc lengths ``s`` (Q, T)
    (``atlas``: the PathAtlas's arrays, ``bounds`` (2, paths) each path's first
    and last segment row)."""
    cum, base, points, dirs, bounds, length, end_dir = atlas
    Q, T = s.shape
    N = cum.shape[0]
    out = np.empty((Q, T, 2))
    for q in range(Q):
        p = path[q]
        L, b = length[p], base[p]
        for t in range(T):
            v = s[q, t]
            g = min(max(v, 0.0), L) + b
            lo = _right(cum, 0, N, g)
            idx = min(max(lo - 1, bounds[0, p]), bounds[1, p])
            f = g - cum[idx]
            x = points[idx, 0] + f * dirs[idx, 0]
            y = points[idx, 1] + f * dirs[idx, 1]
            if extend:
                e = max(v - L, 0.0)
                x += e * end_dir[p, 0]
                y += e * end_dir[p, 1]
            out[q, t, 0] = x
            out[q, t, 1] = y
    return out


@numba.njit(cache=True, nogil=True)
def _closest(C, ga, gb):
    """Per combo c and segment t, the relative position of rows ``ga[c]`` and
    ``gb[c]`` of ``C`` (rows, T) complex where it is least on that segment
    (linear relative motion): (combos, T - 1) complex, or the relative
    positions themselves (combos, T) when T < 2. The absolute value and the
    minimum are numpy's (its complex absolute value is its own algorithm,
    not libm's hypot: the last bit differed)."""
    combos, T = ga.shape[0], C.shape[1]
    out = np.empty((combos, T - 1 if T >= 2 else T), np.complex128)
    for c in range(combos):
        a, b = ga[c], gb[c]
        if T < 2:
            for t in range(T):
                out[c, t] = C[a, t] - C[b, t]
            continue
        px, py = C[a, 0].real - C[b, 0].real, C[a, 0].imag - C[b, 0].imag
        for t in range(1, T):
            nx, ny = C[a, t].real - C[b, t].real, C[a, t].imag - C[b, t].imag
            qx, qy = nx - px, ny - py
            qq = max(qx * qx + qy * qy, 1e-300)  # q = 0: tau = 0
            tau = min(max(-(px * qx + py * qy) / qq, 0.0), 1.0)
            out[c, t - 1] = complex(px + tau * qx, py + tau * qy)
            px, py = nx, ny
    return out


@numba.njit(cache=True, nogil=True)
def _follow(arc, links, order, shared):
    """:func:`~.rollouts.follow_leaders` on ``arc`` (rows, T), a copy returned:
    ``links`` (row offsets per vehicle, leader or -1, gap m), vehicles in
    ``order`` (leaders first), ``shared`` (rows,) m: how far each row shares
    its leader's road. numpy's ``maximum`` is ``a if a >= b else b``."""
    off, leader, gap = links
    out = arc.copy()
    T = arc.shape[1]
    bound = np.empty(T)
    for j in order:
        lead = leader[j]
        if lead < 0:
            continue
        for t in range(T):
            m = out[off[lead], t]
            for r in range(off[lead] + 1, off[lead + 1]):
                if out[r, t] < m:
                    m = out[r, t]
            bound[t] = m - gap[j]
        for r in range(off[j], off[j + 1]):
            acc = 0.0
            for t in range(T):
                lag = 0.0
                if bound[t] <= shared[r]:
                    d = out[r, t] - bound[t]
                    lag = d if d >= 0.0 else 0.0
                acc = lag if t == 0 else (acc if acc >= lag else lag)
                out[r, t] = out[r, t] - acc
    return out


def follow(arc: np.ndarray, links: tuple, order: np.ndarray, shared: np.ndarray) -> np.ndarray:
    """The compiled :func:`~.rollouts.follow_leaders` (see :func:`_follow`)."""
    return _follow(np.ascontiguousarray(arc), links, order, shared)


def points(atlas, path: np.ndarray, s: np.ndarray, extend: bool) -> np.ndarray:
    """:meth:`~.rollouts.PathAtlas.points_at`, compiled (``extend``: after_end
    ``"extend"``)."""
    return _points(
        atlas.arrays,
        np.ascontiguousarray(path),
        np.ascontiguousarray(s, dtype=float),
        extend,
    )


def pair_minima(C: np.ndarray, ga: np.ndarray, gb: np.ndarray) -> np.ndarray:
    """Per combo c, the least distance (m) between option rows ``ga[c]`` and
    ``gb[c]`` of ``C`` over the horizon (:func:`~.rollouts.segment_min`)."""
    return np.abs(_closest(np.ascontiguousarray(C), ga, gb)).min(axis=1)


@numba.njit(cache=True, nogil=True)
def _choose(cdf, start, u, out, cols):
    """Column ``cols[a]`` of ``out`` (m, n): for each uniform draw ``u[a, i]``
    the first index of agent a's cumulative probabilities (``cdf[start[a]:
    start[a + 1]]``) above it, as numpy's ``searchsorted(side="right")``."""
    for a in range(cols.shape[0]):
        lo0, hi0 = start[a], start[a + 1]
        for i in range(u.shape[1]):
            out[i, cols[a]] = _right(cdf, lo0, hi0, u[a, i]) - lo0


def choose(w_rows: list, cols: list, m: int, rng: np.random.Generator, out: np.ndarray) -> bool:
    """``rng.choice(k, size=m, p=w / w.sum())`` for each agent in ``cols`` in
    turn, into those columns of ``out`` (m, n): the same cumulative
    probabilities, the same m uniform draws per agent from ``rng`` in the same
    order, the same search, without choice's per-call checks. False (nothing
    drawn) when some probabilities are not finite and non-negative: choice
    itself must then raise."""
    cdfs = []
    for j in cols:
        p = w_rows[j] / w_rows[j].sum()
        if not (np.isfinite(p).all() and (p >= 0.0).all()):
            return False
        cdf = p.cumsum()
        cdf /= cdf[-1]
        cdfs.append(cdf)
    start = np.zeros(len(cols) + 1, np.int64)
    start[1:] = np.cumsum([len(c) for c in cdfs])
    u = rng.random(m * len(cols)).reshape(len(cols), m)
    _choose(np.concatenate(cdfs), start, u, out, np.asarray(cols, np.int64))
    return True
