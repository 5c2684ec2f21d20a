"""Braids from sampled planar trajectories, with braidlab's ``braid(XY, proj)``
semantics (docs/design.md, "Braid conventions"), vectorised over a batch of rollouts.

Conventions (identical to braidlab):

* rotate by ``angle`` (rad): ``x' = cos(a) x + sin(a) y``, ``y' = -sin(a) x + cos(a) y``;
* strands are labelled by their order in ``(x', y')`` at the first sample;
* strands I, J cross between samples k and k+1 where ``sign(x'_I - x'_J)``
  changes; the crossing time and both ``y'`` come from linear interpolation
  (samples are at times 1..T, as in braidlab);
* crossings are applied in time order to a running permutation; the generator
  index is the position of the left strand (1-based), ``+`` when the left strand's
  ``y'`` is larger at the crossing;
* exactly simultaneous crossings are ordered by sign (``-`` first), then by the
  labels of the left and right strand; a crossing whose strands are not adjacent
  is resolved by first taking the next same-time crossing whose strands are.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import numpy as np

from .errors import (
    AmbiguousCrossingError,
    BraidError,
    CoincidentParticlesError,
    CoincidentProjectionError,
    InconsistentCrossingError,
)
from .group import Braid
from .rows import row_groups


def _as_batch(xy: object, batched: bool) -> np.ndarray:
    arr = np.asarray(xy, dtype=float)
    want = 4 if batched else 3
    shape = "(R, T, n, 2)" if batched else "(T, n, 2)"
    if arr.ndim != want or arr.shape[-1] != 2:
        raise ValueError(f"trajectories must have shape {shape}, got {arr.shape}")
    if arr.shape[-3] < 1:
        raise ValueError("trajectories need at least one sample (T >= 1), got T = 0")
    if arr.shape[-2] < 1:
        raise ValueError("trajectories need at least one strand (n >= 1), got n = 0")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(
            f"trajectories contain NaN or inf (first at index {tuple(int(i) for i in bad)})"
        )
    return arr if batched else arr[None]


class LazyErrors:
    """The per-rollout errors of a batch, made only when read: a decision needs
    only which rollouts failed, and building thousands of exception objects (in
    dense queues over half the rollouts fail) cost more than the braids.

    Reads as a list of R entries (None or the :class:`BraidError`); ``make(r)``
    builds the error of a rollout flagged in ``bad``; assigning an entry records
    an error found later (or clears one)."""

    __slots__ = ("_bad", "_make", "_made")

    def __init__(self, bad: np.ndarray, make) -> None:
        self._bad = np.array(bad, dtype=bool)
        self._make = make
        self._made: dict[int, BraidError | None] = {}

    def __len__(self) -> int:
        return len(self._bad)

    def __getitem__(self, r: int) -> BraidError | None:
        r = int(r)
        if r < 0:
            r += len(self._bad)
        if r in self._made:
            return self._made[r]
        if not self._bad[r]:  # (an IndexError past the end, as a list)
            return None
        err = self._made[r] = self._make(r)
        return err

    def __setitem__(self, r: int, err: BraidError | None) -> None:
        self._made[int(r)] = err
        self._bad[int(r)] = err is not None

    def __iter__(self):
        return (self[r] for r in range(len(self._bad)))

    def mask(self) -> np.ndarray:
        """(R,) bool: the rollouts that have an error (a copy)."""
        return self._bad.copy()


class CrossingWords:
    """Raw result of :func:`crossing_words` for a batch of R rollouts.

    ``gens``: int array (R, C) of generators, padded with 0; ``lengths``: (R,)
    word lengths; ``errors``: list of R entries, ``None`` or the
    :class:`BraidError` that rollout raises; ``n``: strands; ``times`` (R, C): the
    interpolated time of each generator in sample units (0 = first sample), or
    None when there was no crossing.
    """

    __slots__ = ("gens", "lengths", "errors", "n", "times")

    def __init__(
        self,
        gens: np.ndarray,
        lengths: np.ndarray,
        errors: list,
        n: int,
        times: np.ndarray | None = None,
    ):
        self.gens = gens
        self.lengths = lengths
        self.errors = errors
        self.n = n
        self.times = times

    def distinct(self) -> tuple[np.ndarray, np.ndarray]:
        """Distinct words: ``first`` (U,) a rollout holding each distinct word and
        ``group`` (R,) which of them each rollout has, distinct words in the
        zero-padded rows' lexicographic order (:func:`~.rows.row_groups`).
        Rollouts with an error have the empty row and fall in its group."""
        gens = self.gens
        R = len(gens)
        if gens.shape[1] == 0 or R == 0:
            return np.zeros(min(R, 1), dtype=np.intp), np.zeros(R, dtype=np.intp)
        return row_groups(gens)

    @property
    def failed(self) -> np.ndarray:
        """(R,) bool: rollouts whose braid could not be computed."""
        if isinstance(self.errors, LazyErrors):
            return self.errors.mask()
        return np.array([e is not None for e in self.errors], dtype=bool)

    def word(self, r: int) -> tuple[int, ...]:
        """The braid word of rollout r (raises its error if it has one)."""
        err = self.errors[r]
        if err is not None:
            raise err
        return tuple(self.gens[r, : self.lengths[r]].tolist())


def crossing_words(xy: np.ndarray, angle: float = 0.0, tol: float = 1e-10) -> CrossingWords:
    """Braid words of R rollouts ``xy`` of shape (R, T, n, 2), errors collected.

    Crossing detection, interpolation, sorting and the running permutation are
    vectorised over all rollouts; only rollouts with non-adjacent simultaneous
    crossings (rare, degenerate) take a sequential path.
    """
    xy = _as_batch(xy, batched=True)
    return _crossing_words(xy, float(angle), float(tol))


class _Workspace:
    """Reusable scratch arrays for one (R, T, n): fresh multi-megabyte arrays on
    every decision cost more in page faults than the arithmetic on them."""

    def __init__(self, R: int, T: int, n: int) -> None:
        P = n * (n - 1) // 2
        self.P = P
        self.pa, self.pb = np.triu_indices(n, 1)
        self.shape = (R, T, n)
        self.xp_rtn = np.empty(R * T * n)
        self.xp = np.empty((n, R, T))
        self.d = np.empty((P, R, T))
        self.absd = np.empty((P, R, T))
        self.sg = np.empty((P, R, T), dtype=bool)
        self.change = np.empty((P, R, max(T - 1, 0)), dtype=bool)


# Scratch arrays reused between calls of the same shape, one set per thread
# (threading.local): no two calls ever share a workspace at the same time.
_WS = threading.local()


def _workspace(R: int, T: int, n: int) -> _Workspace:
    ws = getattr(_WS, "ws", None)
    if ws is None or ws.shape != (R, T, n):
        ws = _WS.ws = _Workspace(R, T, n)
    return ws


def _crossing_words(xy: np.ndarray, angle: float, tol: float) -> CrossingWords:
    R, T, n, _ = xy.shape
    if n < 2 or R == 0:
        return no_crossings(R, n)
    c, s = np.cos(angle), np.sin(angle)
    ws = _workspace(R, T, n)
    # x' strand-major (n, R, T): every pair difference below is a contiguous block.
    np.matmul(xy.reshape(-1, 2), np.array([c, s]), out=ws.xp_rtn)
    xp = ws.xp
    np.copyto(xp, ws.xp_rtn.reshape(R, T, n).transpose(2, 0, 1))
    yrot = np.array([-s, c])
    flat_xy = xy.reshape(-1, 2)

    def y_at(ss: np.ndarray, rr: np.ndarray, kk: np.ndarray) -> np.ndarray:
        return flat_xy.take((rr * T + kk) * n + ss, axis=0) @ yrot

    return _words(xp, ws, xy[:, 0] @ yrot, y_at, lambda: (xy @ yrot).transpose(2, 0, 1), tol)


def interpolate_crossings(
    k: np.ndarray, x: Sequence[np.ndarray], y: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """braidlab's crossing interpolation (its ``interpcross``), vectorised over
    crossings: strands 1 and 2 swap their order in x' between samples ``k`` and
    ``k + 1`` (0-based); ``x`` is (X1k, X1k1, X2k, X2k1): x' of strand 1 at sample
    k, at k + 1, of strand 2 at k, at k + 1, and ``y`` the same of y'. Returns
    the crossing time in braidlab's sample units (samples at times 1..T, so
    ``k + 1 + fraction``) and the sign of y'_1 - y'_2 at that time (0: the
    crossing's sign cannot be resolved)."""
    X1k, X1k1, X2k, X2k1 = x
    Y1k, Y1k1, Y2k, Y2k1 = y
    dtc = -(X2k - X1k) / ((X2k1 - X2k) - (X1k1 - X1k))
    tc = (k + 1.0) + dtc
    dY = np.sign((Y1k + dtc * (Y1k1 - Y1k)) - (Y2k + dtc * (Y2k1 - Y2k)))
    return tc, dY


def no_crossings(R: int, n: int) -> CrossingWords:
    return CrossingWords(np.zeros((R, 0), np.int64), np.zeros(R, np.int64), [None] * R, n)


def crossing_words_projected(xp: np.ndarray, yp: np.ndarray, tol: float = 1e-10) -> CrossingWords:
    """Like :func:`crossing_words` for trajectories already projected: ``xp`` and
    ``yp`` are x' and y' of shape (n, R, T) (strand-major). The controller builds
    its rollouts this way and skips the rotation."""
    xp = np.asarray(xp, dtype=float)
    yp = np.asarray(yp, dtype=float)
    if xp.ndim != 3 or xp.shape != yp.shape:
        raise ValueError(f"xp and yp must both have shape (n, R, T), got {xp.shape}, {yp.shape}")
    n, R, T = xp.shape
    if n < 2 or R == 0:
        return no_crossings(R, n)
    ws = _workspace(R, T, n)
    np.copyto(ws.xp, xp)

    def y_at(ss: np.ndarray, rr: np.ndarray, kk: np.ndarray) -> np.ndarray:
        return yp[ss, rr, kk]

    return _words(ws.xp, ws, yp[:, :, 0].T, y_at, lambda: yp, tol)


def _words(xp, ws, y_first, y_at, y_all, tol) -> CrossingWords:
    """The shared core: ``xp`` (n, R, T) x'; ``y_first`` (R, n) y' at sample 0;
    ``y_at(strand, rollout, sample)`` y' at index arrays; ``y_all()`` (n, R, T)."""
    n, R, T = xp.shape
    errors: list[BraidError | None] = [None] * R
    pa, pb, P = ws.pa, ws.pb, ws.P
    # Labels: order by (x', y') at the first sample. The work below stays in array
    # order (pairs a < b of array indices) and maps to labels only per crossing;
    # braidlab's interpolation is antisymmetric in the pair, so this is exact.
    order = np.lexsort((y_first, xp[:, :, 0].T), axis=-1)  # (R, n): label -> index
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.arange(n)[None, :], axis=1)  # index -> label
    d = ws.d
    for p in range(P):
        np.subtract(xp[pa[p]], xp[pb[p]], out=d[p])

    bad = np.zeros(R, dtype=bool)
    amb_at: dict[int, dict[tuple[int, int], int]] = {}  # rollout -> pair -> first sample
    if np.abs(d, out=ws.absd).min() < tol:
        bad |= (np.abs(d) < tol).any(axis=(0, 2))

    sg = np.greater(d, 0.0, out=ws.sg)
    flat = np.flatnonzero(np.not_equal(sg[:, :, 1:], sg[:, :, :-1], out=ws.change))
    if len(flat) == 0:
        if bad.any():
            _collect_errors(errors, bad, order, xp, y_all=y_all, amb_at=amb_at, tol=tol)
        gens = np.zeros((R, 0), np.int64)
        return CrossingWords(gens, np.zeros(R, np.int64), errors, n)
    p_i, rk = np.divmod(flat, R * (T - 1))
    r_i, k_i = np.divmod(rk, T - 1)
    A = pa[p_i]
    B = pb[p_i]
    C = len(r_i)
    rr = np.tile(r_i, 4)
    kk = np.concatenate((k_i, k_i + 1, k_i, k_i + 1))
    ss = np.concatenate((A, A, B, B))
    X = xp.reshape(-1).take((ss * R + rr) * T + kk).reshape(4, C)
    tc, dY = interpolate_crossings(k_i, X, y_at(ss, rr, kk).reshape(4, C))
    a_left = X[0] < X[2]
    direction = np.where(a_left, dY, -dY).astype(np.int64)
    la, lb = rank[r_i, A], rank[r_i, B]
    left = np.where(a_left, la, lb)
    right = np.where(a_left, lb, la)

    amb = dY == 0
    if amb.any():
        for q in np.flatnonzero(amb):
            r = int(r_i[q])
            pair = (int(A[q]), int(B[q]))
            first = amb_at.setdefault(r, {})
            first[pair] = min(first.get(pair, int(k_i[q])), int(k_i[q]))
            bad[r] = True
    if bad.any():
        _collect_errors(errors, bad, order, xp, y_all=y_all, amb_at=amb_at, tol=tol)
    rows = _rows_of_events(R, n, r_i, tc, direction, (left, right))
    return apply_crossings(n, *rows, bad=bad, order=order, errors=errors)


def _rows_of_events(R: int, n: int, r_i, tc, direction, labels) -> tuple:
    """Crossing events (rollout ``r_i``, time ``tc``, ``direction``, ``labels``
    (left, right)) as one row per rollout sorted by (time, sign with - first,
    left label, right label), padded with tc = inf: (tc, direction, left,
    right, counts), the first four (R, E)."""
    left, right = labels
    tie = ((direction + 1) * n + left) * n + right
    srt = np.argsort(tie, kind="stable")
    srt = srt[np.argsort(tc[srt], kind="stable")]
    srt = srt[np.argsort(r_i[srt], kind="stable")]
    r_s, tc_s, dir_s = r_i[srt], tc[srt], direction[srt]
    left_s, right_s = left[srt], right[srt]
    counts = np.bincount(r_s, minlength=R)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    cmax = int(counts.max())
    slot = np.arange(len(r_s)) - starts[r_s]
    tc2 = np.full((R, cmax), np.inf)
    dir2 = np.zeros((R, cmax), np.int64)
    left2 = np.zeros((R, cmax), np.int64)
    right2 = np.zeros((R, cmax), np.int64)
    tc2[r_s, slot], dir2[r_s, slot] = tc_s, dir_s
    left2[r_s, slot], right2[r_s, slot] = left_s, right_s
    return tc2, dir2, left2, right2, counts


def apply_crossings(
    n: int,
    tc: np.ndarray,
    direction: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    counts: np.ndarray,
    *,
    bad: np.ndarray,
    order: np.ndarray,
    errors: list,
) -> CrossingWords:
    """braidlab's running permutation, vectorised over rollouts.

    Row r holds rollout r's crossings sorted by (time, sign, left label, right
    label): ``tc`` (R, E) crossing times (inf past ``counts[r]``), ``direction``
    +-1, ``left`` / ``right`` the labels of the strands left / right before it.
    Rollouts whose next crossing is not between adjacent strands (simultaneous
    crossings) are finished by :func:`_sequential`; ``bad`` rows get no word.
    """
    R = len(tc)
    cmax = int(counts.max()) if R else 0
    gens = np.zeros((R, cmax), np.int64)
    pos = np.empty((R, n), dtype=np.intp)
    pos[:] = np.arange(n)  # label -> current position
    fallback = np.zeros(R, dtype=bool)
    active = (counts > 0) & ~bad
    for cidx in range(cmax):
        sel = np.flatnonzero(active & (counts > cidx))
        if len(sel) == 0:
            break
        lft, rgt = left[sel, cidx], right[sel, cidx]
        pl, pr = pos[sel, lft], pos[sel, rgt]
        ok = pr == pl + 1
        if not ok.all():
            fallback[sel[~ok]] = True
            active &= ~fallback
            sel, lft, rgt, pl, pr = sel[ok], lft[ok], rgt[ok], pl[ok], pr[ok]
        gens[sel, cidx] = (pl + 1) * direction[sel, cidx]
        pos[sel, lft] = pr
        pos[sel, rgt] = pl
    lengths = np.where(bad, 0, counts)
    finish_fallbacks(gens, lengths, errors, fallback, (tc, direction, left, right), order)
    gens[bad] = 0
    # braidlab's times are 1..T; same-time swaps keep the times in order
    return CrossingWords(gens, lengths, errors, n, tc[:, :cmax] - 1.0)


def finish_fallbacks(gens, lengths, errors, fallback: np.ndarray, rows: tuple, order) -> None:
    """Every rollout flagged in ``fallback`` (its next crossing was between
    strands not adjacent) finished by :func:`finish_sequentially` from its
    sorted ``rows`` (tc, direction, left, right: (R, E) each, ``lengths[r]``
    of them its own)."""
    tc, direction, left, right = rows
    for r in np.flatnonzero(fallback):
        m = lengths[r]
        mine = zip(
            tc[r, :m].tolist(),
            direction[r, :m].tolist(),
            left[r, :m].tolist(),
            right[r, :m].tolist(),
            strict=True,
        )
        finish_sequentially(gens, lengths, errors, r=int(r), rows=list(mine), order=order[r])


def finish_sequentially(gens, lengths, errors, *, r: int, rows: list, order) -> None:
    """Rollout r's word by :func:`_sequential` into ``gens`` (or its error into
    ``errors``, with length 0)."""
    try:
        word = _sequential(len(order), rows, r, order)
    except InconsistentCrossingError as exc:
        errors[r] = exc
        lengths[r] = 0
        return
    gens[r, : len(word)] = word


def _sequential(n: int, rows: list, r: int, order: np.ndarray) -> list[int]:
    """braidlab's running permutation, with its swap for simultaneous crossings;
    ``rows``: (time, sign, left label, right label) of rollout r's crossings."""
    perm = list(range(n))  # position -> label
    word: list[int] = []
    for i in range(len(rows)):
        while True:
            t, sgn, a, b = rows[i]
            ia = perm.index(a)
            if ia + 1 < n and perm[ia + 1] == b:
                perm[ia], perm[ia + 1] = b, a
                word.append((ia + 1) * sgn)
                break
            good = None
            for j in range(i + 1, len(rows)):
                if rows[j][0] == t:
                    ja = perm.index(rows[j][2])
                    if ja + 1 < n and perm[ja + 1] == rows[j][3]:
                        good = j
                        break
            if good is None:
                sa, sb = int(order[a]), int(order[b])
                raise InconsistentCrossingError(
                    f"crossing of strands {sa} and {sb} at time {t - 1:.6g} (in sample "
                    "units) joins strands that are not adjacent and no simultaneous "
                    "crossing resolves it",
                    strands=(sa, sb),
                    sample=int(t - 1),
                    rollout=r,
                )
            rows[i], rows[good] = rows[good], rows[i]
    return word


def _collect_errors(errors, bad, order, xp, *, y_all, amb_at, tol) -> None:
    """Fill ``errors`` for the rollouts flagged ``bad`` (expanded arrays)."""
    yp = y_all()  # (n, R, T), only on this rare path

    for r in np.flatnonzero(bad):
        r = int(r)

        def near_info(a: int, b: int, r: int = r):
            near = np.abs(xp[a, r] - xp[b, r]) < tol
            if not near.any():
                return None
            samples = np.flatnonzero(near)
            same = np.abs(yp[a, r, samples] - yp[b, r, samples]) < tol
            if same.any():
                return True, int(samples[np.flatnonzero(same)[0]])
            return False, int(samples[0])

        errors[r] = first_error(r, order[r], near_info, amb_at.get(r, {}))


def first_error(r: int, order: np.ndarray, near_info, amb_info: dict) -> BraidError:
    """braidlab's error for a rollout: pairs are checked in label order, and for a
    pair a coincidence (at a sample) before an ambiguous crossing.

    ``near_info(a, b)`` (array indices a < b) returns None or (particles, sample);
    ``amb_info`` maps (a, b) to the sample before its first ambiguous crossing.
    """
    n = len(order)
    for I in range(n):
        for J in range(I + 1, n):
            a, b = int(order[I]), int(order[J])
            key = (min(a, b), max(a, b))
            hit = near_info(*key)
            if hit is not None:
                particles, k = hit
                if particles:
                    return CoincidentParticlesError(
                        f"strands {a} and {b} are at the same point at sample {k}",
                        strands=(a, b),
                        sample=k,
                        rollout=r,
                    )
                return CoincidentProjectionError(
                    f"strands {a} and {b} have coincident projections at sample {k} "
                    "(try another projection angle)",
                    strands=(a, b),
                    sample=k,
                    rollout=r,
                )
            k = amb_info.get(key)
            if k is not None:
                return AmbiguousCrossingError(
                    f"strands {a} and {b} cross with equal y' between samples {k} and {k + 1}: "
                    "the sign of the generator is undefined (the trajectories meet in the plane)",
                    strands=(a, b),
                    sample=k,
                    rollout=r,
                )
    raise AssertionError("rollout flagged bad without a cause")  # pragma: no cover


def braid_from_trajectories(xy: np.ndarray, angle: float = 0.0, tol: float = 1e-10) -> Braid:
    """The braid of one trajectory set ``xy`` of shape (T, n, 2) (m), samples at
    equally spaced times, projected on the axis at ``angle`` (rad).

    Raises :class:`CoincidentProjectionError` / :class:`CoincidentParticlesError`
    (both :class:`BraidError`, a ``ValueError``) naming the strands and sample,
    and ``ValueError`` for NaN/inf, a wrong shape or T < 1.
    """
    arr = _as_batch(xy, batched=False)
    res = _crossing_words(arr, float(angle), float(tol))
    err = res.errors[0]
    if err is not None:
        err.rollout = None
        raise err
    return Braid.unchecked(res.word(0), res.n)


def braids_from_trajectories(
    xy: np.ndarray, angle: float = 0.0, tol: float = 1e-10, *, on_error: str = "raise"
) -> list[Braid | None]:
    """Batched :func:`braid_from_trajectories` for ``xy`` of shape (R, T, n, 2).

    ``on_error="raise"`` raises the first rollout's error (as the single form
    would); ``"none"`` puts ``None`` in that rollout's place instead.
    """
    if on_error not in ("raise", "none"):
        raise ValueError(f"on_error must be 'raise' or 'none', got {on_error!r}")
    res = crossing_words(xy, angle, tol)
    for r, err in enumerate(res.errors):
        if err is not None and on_error == "raise":
            raise type(err)(
                f"rollout {r}: {err}", strands=err.strands, sample=err.sample, rollout=r
            )
    n, gens, lengths = res.n, res.gens, res.lengths
    # Braids are immutable: rollouts with the same word share one object, so its
    # normal form and hash are computed once per distinct word.
    first, group = res.distinct()
    braids = [Braid.unchecked(tuple(gens[r, : lengths[r]].tolist()), n) for r in first.tolist()]
    out: list[Braid | None] = [braids[g] for g in group.tolist()]
    for r, err in enumerate(res.errors):
        if err is not None:
            out[r] = None
    return out
