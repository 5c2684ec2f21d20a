"""Garside left normal form of braid words in B_n.

Written here rather than taken from a package (docs/design.md, "Braid
conventions"): we found no Python braid package that is both correct (hash
consistent with equality, the empty word, every n) and fast enough for the
per-step decision; libbraiding computes the same normal forms but is GPL with an
internal API, so it could serve only as an outside oracle.

Conventions
-----------
A *simple* braid (a positive permutation braid: every pair of strands crosses at most
once, positively) is identified with its permutation, a tuple ``p`` of length n where
``p[k]`` is the end position (0-based) of the strand that starts at position ``k``.
``sigma_i`` (1-based ``i``) swaps positions ``i-1`` and ``i``. The product ``a b``
means "a then b", so ``perm(a b) = perm(b) o perm(a)``.

The left normal form of a braid is the unique ``Delta^p A_1 ... A_r`` with every
``A_k`` simple, neither the identity nor ``Delta``, and every pair ``(A_k, A_k+1)``
left-weighted (no generator can move from ``A_k+1`` to the end of ``A_k``).
"""

from __future__ import annotations

from typing import NamedTuple

Perm = tuple[int, ...]


class NormalForm(NamedTuple):
    """Garside left normal form ``Delta**delta_power * A_1 * ... * A_r``.

    ``factors`` holds the simple factors as permutations (see module docstring).
    Two braids on the same number of strands are equal iff their normal forms are.
    """

    delta_power: int
    factors: tuple[Perm, ...]

    def word(self, n: int) -> tuple[int, ...]:
        """A canonical braid word for this normal form (same element of B_n)."""
        delta = _simple_word(_delta(n))
        out: list[int] = []
        if self.delta_power >= 0:
            out.extend(delta * self.delta_power)
        else:
            inv = tuple(-g for g in reversed(delta))
            out.extend(inv * (-self.delta_power))
        for f in self.factors:
            out.extend(_simple_word(f))
        return tuple(out)


# Process-local memo tables, keyed by the strand count n (and generator or
# permutation): every entry is a pure function of its key and never mutated, so
# they are safe to share; _NF_CACHE is bounded by _NF_CACHE_MAX.
_IDENTITY: dict[int, Perm] = {}
_DELTA: dict[int, Perm] = {}
_GEN: dict[tuple[int, int], Perm] = {}
_NEG: dict[tuple[int, int], Perm] = {}
_TAU: dict[Perm, Perm] = {}
_NF_CACHE: dict[tuple[int, tuple[int, ...]], NormalForm] = {}
_NF_CACHE_MAX = 200_000


def _identity(n: int) -> Perm:
    p = _IDENTITY.get(n)
    if p is None:
        p = _IDENTITY[n] = tuple(range(n))
    return p


def _delta(n: int) -> Perm:
    p = _DELTA.get(n)
    if p is None:
        p = _DELTA[n] = tuple(range(n - 1, -1, -1))
    return p


def _gen(n: int, i: int) -> Perm:
    """Permutation of sigma_i (1 <= i < n)."""
    key = (n, i)
    p = _GEN.get(key)
    if p is None:
        q = list(range(n))
        q[i - 1], q[i] = q[i], q[i - 1]
        p = _GEN[key] = tuple(q)
    return p


def _neg(n: int, i: int) -> Perm:
    """Permutation of the simple braid ``Delta sigma_i^-1`` (so that
    ``sigma_i^-1 = Delta^-1 (Delta sigma_i^-1)``): ``s_i o rev``."""
    key = (n, i)
    p = _NEG.get(key)
    if p is None:
        s = _gen(n, i)
        p = _NEG[key] = tuple(s[r] for r in _delta(n))
    return p


def _tau(p: Perm) -> Perm:
    """The Garside automorphism ``Delta p Delta^-1`` (sigma_i -> sigma_(n-i))."""
    t = _TAU.get(p)
    if t is None:
        n = len(p)
        t = _TAU[p] = tuple(n - 1 - p[n - 1 - k] for k in range(n))
    return t


def _simple_word(p: Perm) -> tuple[int, ...]:
    """A positive word for the simple braid ``p``.

    Bubble-sorts the strands into their end positions ``p``: each inverted pair is
    swapped exactly once, which is the positive permutation braid.
    """
    cur = list(range(len(p)))
    word: list[int] = []
    changed = True
    while changed:
        changed = False
        for j in range(len(p) - 1):
            if p[cur[j]] > p[cur[j + 1]]:
                cur[j], cur[j + 1] = cur[j + 1], cur[j]
                word.append(j + 1)
                changed = True
    return tuple(word)


class _Tables:
    """Per-n tables on integer ids of simple braids, filled lazily (the hot loop of
    the normal form then works on small ints and tuple-of-int dict keys)."""

    __slots__ = ("n", "perms", "ids", "ident", "delta", "gen", "neg", "tau", "lw")

    def __init__(self, n: int) -> None:
        self.n = n
        self.perms: list[Perm] = []
        self.ids: dict[Perm, int] = {}
        self.ident = self.id_of(_identity(n))
        self.delta = self.id_of(_delta(n))
        self.gen = [0] + [self.id_of(_gen(n, i)) for i in range(1, n)]
        self.neg = [0] + [self.id_of(_neg(n, i)) for i in range(1, n)]
        self.tau: dict[int, int] = {}
        self.lw: dict[tuple[int, int], tuple[int, int]] = {}

    def id_of(self, p: Perm) -> int:
        i = self.ids.get(p)
        if i is None:
            i = self.ids[p] = len(self.perms)
            self.perms.append(p)
        return i

    def tau_of(self, a: int) -> int:
        t = self.tau.get(a)
        if t is None:
            t = self.tau[a] = self.id_of(_tau(self.perms[a]))
        return t

    def left_weight(self, a: int, b: int) -> tuple[int, int]:
        res = self.lw.get((a, b))
        if res is None:
            a2, b2 = _left_weight(self.perms[a], self.perms[b])
            res = self.lw[(a, b)] = (self.id_of(a2), self.id_of(b2))
        return res


# Process-local, keyed by n: a _Tables only grows by memoising pure results.
_TABLES: dict[int, _Tables] = {}


def _tables(n: int) -> _Tables:
    t = _TABLES.get(n)
    if t is None:
        t = _TABLES[n] = _Tables(n)
    return t


def _left_weight(a: Perm, b: Perm) -> tuple[Perm, Perm]:
    """Left-weighted pair ``(a', b')`` with ``a' b' = a b``.

    Moves generators that start ``b`` and can extend ``a`` (``a sigma_k`` still
    simple) one by one; the greedy result is ``a (d(a) ^ b)``, the maximal one.
    """
    n = len(a)
    a_l = list(a)
    b_l = list(b)
    while True:
        inv_a = [0] * n
        for k, e in enumerate(a_l):
            inv_a[e] = k
        moved = False
        for k in range(n - 1):
            # sigma_k+1 left-divides b iff the strands starting at k, k+1 cross in b;
            # it right-divides a iff the strands ending at k, k+1 cross in a.
            if b_l[k] > b_l[k + 1] and not inv_a[k] > inv_a[k + 1]:
                # a <- a sigma: swap end positions k, k+1 in a's image
                for j in range(n):
                    if a_l[j] == k:
                        a_l[j] = k + 1
                    elif a_l[j] == k + 1:
                        a_l[j] = k
                # b <- sigma^-1 b: swap the entries of b at k, k+1
                b_l[k], b_l[k + 1] = b_l[k + 1], b_l[k]
                moved = True
                break
        if not moved:
            break
    return tuple(a_l), tuple(b_l)


def clear_normal_form_cache() -> None:
    """Forget memoised normal forms (for benchmarks that time the computation)."""
    _NF_CACHE.clear()


def normal_form(word: tuple[int, ...], n: int) -> NormalForm:
    """Left normal form of a (validated) braid word on n strands (memoised)."""
    key = (n, word)
    nf = _NF_CACHE.get(key)
    if nf is not None:
        return nf
    nf = _compute_normal_form(word, n)
    if len(_NF_CACHE) >= _NF_CACHE_MAX:
        _NF_CACHE.clear()
    _NF_CACHE[key] = nf
    return nf


def _compute_normal_form(word: tuple[int, ...], n: int) -> NormalForm:
    if n < 2 or not word:
        return NormalForm(0, ())
    tb = _tables(n)
    ident, delta, gen, neg = tb.ident, tb.delta, tb.gen, tb.neg
    tau_of = tb.tau_of
    lw_get = tb.lw.get
    # Write sigma_i^-1 = Delta^-1 (Delta sigma_i^-1) and push every Delta^-1 to the
    # front: a simple S left of k Delta^-1 letters becomes tau^k(S).
    simples: list[int] = []
    negatives = 0
    for g in reversed(word):
        s = gen[g] if g > 0 else neg[-g]
        if negatives & 1:
            s = tau_of(s)
        simples.append(s)
        if g < 0:
            negatives += 1
    simples.reverse()
    factors: list[int] = []
    for s in simples:
        if s == ident:
            continue
        factors.append(s)
        j = len(factors) - 1
        # One right-to-left sliding pass restores left-weightedness; an unchanged
        # pair means everything to its left is unchanged too.
        while j > 0:
            a = factors[j - 1]
            b = factors[j]
            res = lw_get((a, b))
            if res is None:
                res = tb.left_weight(a, b)
            a2, b2 = res
            if a2 == a:
                break
            factors[j - 1] = a2
            factors[j] = b2
            j -= 1
    lead = 0
    while lead < len(factors) and factors[lead] == delta:
        lead += 1
    end = len(factors)
    while end > lead and factors[end - 1] == ident:
        end -= 1
    perms = tb.perms
    return NormalForm(lead - negatives, tuple(perms[f] for f in factors[lead:end]))
