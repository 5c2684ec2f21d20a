"""The braid group B_n: immutable braids with equality decided in the group."""

from __future__ import annotations

import numbers
from collections.abc import Iterable

from .garside import NormalForm, normal_form


def _check_n(n: object) -> int:
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or int(n) < 1:
        raise ValueError(f"number of strands n must be an integer >= 1, got {n!r}")
    return int(n)


def _check_word(word: Iterable[object], n: int) -> tuple[int, ...]:
    out = []
    for pos, g in enumerate(word):
        if isinstance(g, bool) or not isinstance(g, numbers.Integral):
            raise ValueError(
                f"braid letter {g!r} at position {pos} is not an integer "
                f"(allowed: nonzero integers i with 1 <= |i| < n = {n})"
            )
        gi = int(g)
        if gi == 0 or abs(gi) >= n:
            raise ValueError(
                f"braid letter {gi} at position {pos} is out of range "
                f"(allowed: nonzero integers i with 1 <= |i| < n = {n})"
            )
        out.append(gi)
    return tuple(out)


class Braid:
    """An element of the braid group B_n, given by a word.

    ``word`` is a sequence of nonzero ints: ``+i`` is sigma_i and ``-i`` is
    sigma_i^-1 (1 <= |i| < n), read left to right in time ("a then b"). sigma_i
    exchanges the strands at positions i and i+1 (1-based), the left one passing
    over in braidlab's sense (larger y' at the crossing; docs/design.md).

    Equality and hashing are those of the group (Garside left normal form), so a
    ``dict`` keyed by braids groups equal braids written with different words.
    Braids on different numbers of strands are never equal.
    """

    __slots__ = ("_word", "_n", "_nf", "_hash")

    def __init__(self, word: Iterable[int] = (), n: int | None = None) -> None:
        if n is None:
            raise ValueError("Braid(word, n): the number of strands n is required")
        n = _check_n(n)
        self._word = _check_word(word, n)
        self._n = n
        self._nf: NormalForm | None = None
        self._hash: int | None = None

    @classmethod
    def unchecked(cls, word: tuple[int, ...], n: int) -> Braid:
        """A braid from a word already known to be valid (letters nonzero with
        |letter| < n), without checking it: for hot paths that produce words."""
        b = object.__new__(cls)
        b._word = word
        b._n = n
        b._nf = None
        b._hash = None
        return b

    @classmethod
    def identity(cls, n: int) -> Braid:
        """The trivial braid on n strands."""
        return cls((), n)

    @classmethod
    def half_twist(cls, n: int) -> Braid:
        """Garside's Delta: the positive half twist of all n strands."""
        n = _check_n(n)
        word = [i for k in range(n - 1) for i in range(1, n - k)]
        return cls.unchecked(tuple(word), n)

    @property
    def word(self) -> tuple[int, ...]:
        """The word this braid was written with (tuple of ints)."""
        return self._word

    @property
    def n(self) -> int:
        """The number of strands."""
        return self._n

    def __len__(self) -> int:
        return len(self._word)

    def _check_same(self, other: Braid) -> None:
        if self._n != other._n:
            raise ValueError(f"cannot multiply braids on {self._n} and {other._n} strands")

    def __mul__(self, other: object) -> Braid:
        if not isinstance(other, Braid):
            return NotImplemented
        self._check_same(other)
        return Braid.unchecked(self._word + other._word, self._n)

    def inverse(self) -> Braid:
        """The inverse braid (reversed word, every letter negated)."""
        return Braid.unchecked(tuple(-g for g in reversed(self._word)), self._n)

    def __invert__(self) -> Braid:
        return self.inverse()

    def __pow__(self, k: int) -> Braid:
        if isinstance(k, bool) or not isinstance(k, numbers.Integral):
            return NotImplemented
        k = int(k)
        base = self if k >= 0 else self.inverse()
        return Braid.unchecked(base._word * abs(k), self._n)

    def permutation(self) -> tuple[int, ...]:
        """Where each starting position ends: ``p[k]`` is the 0-based end position
        of the strand that starts at position k. (braidlab's ``perm`` is the
        inverse map, 1-based.)"""
        arrangement = list(range(self._n))  # arrangement[pos] = strand there
        for g in self._word:
            i = abs(g) - 1
            arrangement[i], arrangement[i + 1] = arrangement[i + 1], arrangement[i]
        out = [0] * self._n
        for pos, strand in enumerate(arrangement):
            out[strand] = pos
        return tuple(out)

    def normal_form(self) -> NormalForm:
        """Garside left normal form (hashable): ``Delta**p`` and simple factors."""
        nf = self._nf
        if nf is None:
            nf = self._nf = normal_form(self._word, self._n)
        return nf

    def canonical_word(self) -> tuple[int, ...]:
        """A word that depends only on the group element (from the normal form)."""
        return self.normal_form().word(self._n)

    def is_identity(self) -> bool:
        """True iff this braid is the trivial element of B_n."""
        nf = self.normal_form()
        return nf.delta_power == 0 and not nf.factors

    def writhe(self) -> int:
        """Sum of the exponents of the word (a group invariant)."""
        return sum(1 if g > 0 else -1 for g in self._word)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Braid):
            return NotImplemented
        if self._n != other._n:
            return False
        if self._word == other._word:
            return True
        return self.normal_form() == other.normal_form()

    def __hash__(self) -> int:
        h = self._hash
        if h is None:
            h = self._hash = hash((self._n, self.normal_form()))
        return h

    def __repr__(self) -> str:
        return f"Braid({list(self._word)}, n={self._n})"

    def __str__(self) -> str:
        if not self._word:
            return "e"
        return " ".join(f"s{g}" if g > 0 else f"s{-g}^-1" for g in self._word)
