"""Belief over the braid of the joint future and its entropy (paper Sec. V).

For each ego option u: ``bel_u(b) = sum of P(T) P(U_-ego) P(no collision)`` over
the rollouts with ego speed u whose braid is b (equality in B_n, through Garside
normal forms). ``H_u`` is the entropy of that belief, normalised over its
non-collision mass (default) or the paper's literal unnormalised
``-sum bel log bel``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import kernel
from .braids import CrossingWords, crossing_words_projected
from .braids.dynnikov import loop_coordinates
from .braids.garside import normal_form
from .braids.product import stacked_crossing_words
from .braids.rows import row_groups


def collision_probability(d_min: np.ndarray, a: float, delta: float) -> np.ndarray:
    """The paper's sigmoid P(c | d_min) = 1 / (1 + exp(a (d_min - delta)))."""
    z = np.clip(a * (np.asarray(d_min, dtype=float) - delta), -700.0, 700.0)
    return 1.0 / (1.0 + np.exp(z))


@dataclass
class Classes:
    """Outcome class of every rollout: ``ids`` (R,) into 0..count-1; rollouts whose
    braid could not be computed (coincident projections, meeting trajectories)
    are each their own class and counted in ``unclassified``."""

    ids: np.ndarray
    count: int
    unclassified: int
    #: builds :attr:`words` on demand (a decision never needs them)
    _words: Callable[[], list] = field(repr=False, default=list)

    @property
    def words(self) -> list[tuple[int, ...] | None]:
        """A representative braid word per class (None: an unclassified rollout)."""
        return self._words()


def braid_classes(xp: np.ndarray, yp: np.ndarray, clustering: bool = True) -> Classes:
    """Group rollouts (projected coordinates (n, R, T)) by braid, or, without
    clustering (conditions C4, C5), make every rollout its own outcome."""
    return classes_of(crossing_words_projected(xp, yp), clustering)


def rollout_classes(ro, clustering: bool = True) -> Classes:
    """:func:`braid_classes` of a :class:`~braid_controller.rollouts.Rollouts`,
    computed on its per-vehicle option tables."""
    return classes_of(stacked_crossing_words(ro.X, ro.Y, ro.sizes, ro.option), clustering)


def classes_of(cw: CrossingWords, clustering: bool = True) -> Classes:
    """Outcome classes from the braid words of R rollouts."""
    n, R = cw.n, len(cw.errors)
    bad = cw.failed
    unclassified = int(bad.sum())
    if not clustering:
        return Classes(np.arange(R), R, unclassified, lambda: [None] * R)
    first, group = cw.distinct()
    word_class = _braid_of_words(cw.gens[first], cw.lengths[first], n)
    ids = word_class[group]
    count = int(ids.max()) + 1 if R else 0

    def words() -> list:
        # the class's representative: the first distinct word that has it
        _, rep = np.unique(word_class, return_index=True)
        out: list = [tuple(cw.gens[first[u], : cw.lengths[first[u]]].tolist()) for u in rep]
        return out + [None] * unclassified

    if unclassified:
        ids = ids.copy()
        ids[bad] = count + np.arange(unclassified)
        count += unclassified
    return Classes(ids, count, unclassified, words)


# Process-local memo: strand count -> {word as int8 bytes -> braid id}, where equal
# ids mean equal braids (ids index _BRAIDS: Dynnikov coordinates, or a Garside
# normal form where they would overflow). A pure function of the key, never
# mutated; small scenes repeat the same few words from decision to decision, and
# a dict lookup is cheaper than a numpy pass per letter.
_WORD_ID: dict[int, dict[bytes, int]] = {}
_BRAIDS: dict[tuple, int] = {}
#: The memo is cleared beyond this many braids: a braid's key is its Dynnikov
#: coordinates (a tuple of 2n ints, ~0.4 KB with its word), and at 200,000 the
#: memo alone took ~90 MB in a C2 flow at 600 veh/h per approach, what made an
#: hour's run take 25 % more memory than ten minutes'. Small scenes repeat a few
#: hundred words; flows rarely repeat a word across decisions.
_MEMO_MAX = 20_000
#: Up to this many distinct words a decision uses the memo (A/B against 64 on
#: tools/bench_scale.py and bench_decision.py: 512 was as fast or faster at every k).
SMALL = 512
#: The same bound under the compiled kernel, whose coordinates and grouping of
#: a few hundred words cost less than their dict lookups (words of a C2 flow at
#: 600 veh/h per approach: 0.3x the memo's time; the paper's three-car scenes,
#: 10 words a decision: the memo as fast or faster up to about 32).
SMALL_COMPILED = 32


def _braid_of_words(gens: np.ndarray, lengths: np.ndarray, n: int) -> np.ndarray:
    """Class index of each distinct word (W,): equal iff the braids are equal,
    numbered in order of first appearance. Dynnikov coordinates decide equality
    (memoised per word; the missing words in one vectorised pass); the Garside
    normal form (the exact reference, one word at a time) only for words whose
    coordinates overflow."""
    W = len(gens)
    if W == 0:
        return np.zeros(0, dtype=np.intp)
    if W > (SMALL_COMPILED if kernel.compiled() else SMALL) or n > 127:
        return _braid_of_many_words(gens, lengths, n)
    # a word's letters are +-1..n-1, never 0: its int8 row without the zero
    # padding is the word itself, and one C call makes every row a bytes key
    rows = np.ascontiguousarray(gens, dtype=np.int8)
    width = rows.shape[1]
    raw = rows.view(np.dtype((np.void, width))).ravel().tolist() if width else [b""] * W
    words = [r.rstrip(b"\0") for r in raw]
    if len(_BRAIDS) > _MEMO_MAX:
        _WORD_ID.clear()
        _BRAIDS.clear()
    memo = _WORD_ID.setdefault(n, {})
    ids = [memo.get(w, -1) for w in words]
    miss = [u for u, i in enumerate(ids) if i < 0]
    if miss:
        coords, overflow = loop_coordinates(gens[miss], lengths[miss], n)
        for u, c, bad in zip(miss, coords.tolist(), overflow.tolist(), strict=True):
            if bad:
                word = tuple(gens[u, : lengths[u]].tolist())
                key: tuple = ("nf", n, normal_form(word, n))
            else:
                key = (n, *c)
            ids[u] = memo[words[u]] = _BRAIDS.setdefault(key, len(_BRAIDS))
    seen: dict[int, int] = {}
    return np.array([seen.setdefault(i, len(seen)) for i in ids], dtype=np.intp)


def _braid_of_many_words(gens: np.ndarray, lengths: np.ndarray, n: int) -> np.ndarray:
    """:func:`_braid_of_words` for many words: no per-word Python, no memo (a big
    scene's words rarely repeat across decisions)."""
    coords, overflow = loop_coordinates(gens, lengths, n)
    first, inverse = row_groups(coords)
    if overflow.any():
        keys = [
            ("nf", normal_form(tuple(gens[u, : lengths[u]].tolist()), n))
            if overflow[u]
            else ("dyn", int(inverse[u]))
            for u in range(len(gens))
        ]
        seen: dict = {}
        return np.array([seen.setdefault(k, len(seen)) for k in keys], dtype=np.intp)
    rank = np.empty(len(first), dtype=np.intp)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse]


def entropy(mass: np.ndarray, form: str = "normalized") -> float:
    """Entropy (nats) of class masses. ``normalized``: of mass / mass.sum(), +inf
    when no mass is left (every future collides: never a certain outcome);
    ``unnormalized``: ``-sum m log m`` of the raw masses."""
    m = mass[mass > 0]
    if form == "normalized":
        total = m.sum()
        if total <= 1e-300:
            return float("inf")
        p = m / total
        return float(-(p * np.log(p)).sum())
    if form == "unnormalized":
        return float(-(m * np.log(m)).sum())
    raise ValueError(f"entropy form must be 'normalized' or 'unnormalized', got {form!r}")


def beliefs(
    class_ids: np.ndarray,
    count: int,
    weight: np.ndarray,
    p_no_collision: np.ndarray,
    ego_speed: np.ndarray,
    n_options: int,
) -> np.ndarray:
    """``bel[u, b]``: mass of class b among the rollouts with ego option u."""
    mass = weight * p_no_collision
    flat = ego_speed * count + class_ids
    return np.bincount(flat, weights=mass, minlength=n_options * count).reshape(n_options, count)
