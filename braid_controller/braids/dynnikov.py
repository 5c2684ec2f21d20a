"""Braid equality for many words at once, through Dynnikov coordinates.

Why not the Garside normal form in the decision: it is exact, but a pure-Python
loop per word (about 1 ms for a 10-strand word), and a decision with a dozen
vehicles has over a thousand distinct words. The action of a braid on a loop
system of the punctured disk, written in Dynnikov coordinates, is a handful of
integer max/min formulas per letter; applied to every word at once (one numpy
pass per letter position) it costs a few milliseconds for all of them.

Faithfulness: B_n acts faithfully on the isotopy classes of the loops that
generate the fundamental group of a disk with punctures, provided one puncture
that the braid never moves stands for the boundary (otherwise the full twist,
which is central, acts trivially). We add two fixed punctures: one left of the
n strands and one right of them (the boundary). Strand generator sigma_i then
acts as sigma_(i+1) on the n + 2 punctures, so only the update rule of an
interior generator is needed (the two boundary generators never occur). The
embedding B_n -> B_(n+1) that adds an untouched first strand is injective, so
two words get the same coordinates iff they are the same braid; the tests check
this against the Garside normal form and Dehornoy's handle reduction.

Coordinates: (a_1..a_(N-2), b_1..b_(N-2)) for N punctures, the generating loop
system is a = 0, b = -1 (each loop encircles two neighbouring punctures). The
update rule of sigma_j (1 < j < N-1) on (a_(j-1), b_(j-1), a_j, b_j), with
x+ = max(x, 0) and x- = min(x, 0) (Dynnikov 2002; Thiffeault 2010, as braidlab
applies them)::

    c = a_(j-1) - a_j - b_j+ + b_(j-1)-
    a'_(j-1) = a_(j-1) - b_(j-1)+ - (b_j+ + c)+      b'_(j-1) = b_j + c-
    a'_j     = a_j - b_j- - (b_(j-1)- - c)-          b'_j     = b_(j-1) - c-

and of its inverse::

    d = a_(j-1) - a_j + b_j+ - b_(j-1)-
    a'_(j-1) = a_(j-1) + b_(j-1)+ + (b_j+ - d)+      b'_(j-1) = b_j - d+
    a'_j     = a_j + b_j- + (b_(j-1)- + d)-          b'_j     = b_(j-1) + d+

The coordinates grow at most geometrically with the word length; int64 holds
them for the words of a 10 s horizon by a wide margin, and a word whose
coordinates come near the limit is reported (``overflow``) so that the caller
uses the normal form for it instead.
"""

from __future__ import annotations

import numpy as np

from .. import kernel
from . import compiled

#: Checked every 8 letters; a letter at most quadruples the largest coordinate,
#: so below this nothing can have wrapped around int64 in between.
LIMIT = 1 << 40


def loop_coordinates(
    gens: np.ndarray, lengths: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Dynnikov coordinates of the generating loops after each word.

    ``gens`` (W, L) int: the words' generators (+-i for sigma_i^+-1, 1 <= i < n),
    zero-padded after ``lengths`` (W,); ``n`` strands. Returns ``coords`` (W, 2n)
    int64 -- equal rows iff equal braids -- and ``overflow`` (W,) bool: words whose
    coordinates grew too large to trust (compare those by normal form)."""
    if kernel.compiled():
        return compiled.loop_coordinates(gens, lengths, n, LIMIT)
    W = len(gens)
    a = np.zeros(W * n, dtype=np.int64)  # flat (W, n): one gather per column pair
    b = np.full(W * n, -1, dtype=np.int64)
    overflow = np.zeros(W, dtype=bool)
    base = np.arange(W, dtype=np.int64) * n
    L = int(lengths.max()) if W else 0
    for t in range(L):
        g = gens[:, t]
        live = np.flatnonzero(g)
        if not len(live):
            continue
        gi = g[live]
        # 0-based coordinate columns k-1 and k (puncture shift by one), flat
        i1 = base[live] + (np.abs(gi) - 1)
        i2 = i1 + 1
        a1, a2, b1, b2 = a[i1], a[i2], b[i1], b[i2]
        # the two rules of the module docstring in one, so that both are not
        # computed and selected: with s = +1 for sigma_j and -1 for its inverse,
        # sc = s (a_(j-1) - a_j) + b_(j-1)- - b_j+ is c for sigma_j and -d for the
        # inverse, and a' = a - s (...), b' = b +- min(sc, 0) (integers: exact)
        s = np.sign(gi).astype(np.int64)
        b1p, b1n = np.maximum(b1, 0), np.minimum(b1, 0)
        b2p, b2n = np.maximum(b2, 0), np.minimum(b2, 0)
        sc = s * (a1 - a2) + (b1n - b2p)
        scn = np.minimum(sc, 0)
        a[i1] = a1 - s * (b1p + np.maximum(b2p + sc, 0))
        b[i1] = b2 + scn
        a[i2] = a2 - s * (b2n + np.minimum(b1n - sc, 0))
        b[i2] = b1 - scn
        if t % 8 == 7 or t == L - 1:
            r = live
            a2d, b2d = a.reshape(W, n), b.reshape(W, n)
            big = (np.abs(a2d[r]).max(axis=1) > LIMIT) | (np.abs(b2d[r]).max(axis=1) > LIMIT)
            if big.any():
                overflow[r[big]] = True
                a2d[r[big]] = 0  # stop their growth; the caller does not use them
                b2d[r[big]] = -1
    a, b = a.reshape(W, n), b.reshape(W, n)
    return np.concatenate((a, b), axis=1), overflow
