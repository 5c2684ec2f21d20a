"""Vehicle footprints and their overlaps, vectorised over all pairs.

A footprint is the ``length`` x ``width`` rectangle behind the front bumper along
the heading (SUMO's vehicle position is the front-bumper centre). Two footprints
overlap when no separating axis exists among the four edge normals (separating
axis theorem); touching without interior overlap is not a collision.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: Every collision is logged when it happens (at INFO: `-v` shows them; they are
#: counted over the whole run, warm-up included, in every summary and verdict,
#: and the paper's inattentive conditions collide by the thousand).
log = logging.getLogger(__name__)


def footprints(
    front: np.ndarray, heading: np.ndarray, length: np.ndarray, width: np.ndarray
) -> np.ndarray:
    """Corners (n, 4, 2) of the footprints: ``front`` (n, 2) m, ``heading`` (n,) rad
    CCW from east, ``length`` / ``width`` (n,) m."""
    u = np.stack([np.cos(heading), np.sin(heading)], axis=-1)  # forward
    v = np.stack([-u[:, 1], u[:, 0]], axis=-1)  # left
    half_w = (0.5 * width)[:, None]
    back = front - length[:, None] * u
    return np.stack(
        [front + half_w * v, front - half_w * v, back - half_w * v, back + half_w * v], axis=1
    )


# Process-local, keyed by the vehicle count: the pair indices of n vehicles never
# change, and callers only read them.
_PAIRS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    p = _PAIRS.get(n)
    if p is None:
        p = _PAIRS[n] = np.triu_indices(n, 1)
    return p


def overlapping_pairs(
    front: np.ndarray, heading: np.ndarray, length: np.ndarray, width: np.ndarray, eps: float = 1e-9
) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays (i, j), i < j, of the footprints that overlap (by more than
    ``eps`` m on every axis). Called every step: a cheap circle test on the
    footprint centres rejects far pairs before the separating-axis test."""
    n = len(front)
    i, j = _pairs(n)
    if len(i) == 0:
        return i, i
    cos_h, sin_h = np.cos(heading), np.sin(heading)
    half = 0.5 * length
    cx = front[:, 0] - half * cos_h
    cy = front[:, 1] - half * sin_h
    radius = 0.5 * np.hypot(length, width)
    close = np.hypot(cx[i] - cx[j], cy[i] - cy[j]) < radius[i] + radius[j]
    if not close.any():
        return i[:0], j[:0]
    i, j = i[close], j[close]
    corners = footprints(front, heading, length, width)
    ci, cj = corners[i], corners[j]  # (P, 4, 2)
    # Axes: the two edge directions of each rectangle (P, 4, 2).
    axes = np.concatenate([ci[:, 1:3] - ci[:, 0:2], cj[:, 1:3] - cj[:, 0:2]], axis=1)
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    pi = np.einsum("pak,pck->pac", axes, ci)  # (P, axes, corners)
    pj = np.einsum("pak,pck->pac", axes, cj)
    gap = np.maximum(pi.min(-1) - pj.max(-1), pj.min(-1) - pi.max(-1))  # > 0: separated
    hit = np.all(gap < -eps, axis=1)
    return i[hit], j[hit]


#: Kinds of collision: in the junction (or between different approach lanes),
#: one behind the other on an approach lane or exit, or at a vehicle's insertion.
KINDS = ("junction", "rear_end", "insertion")


@dataclass(frozen=True)
class Collision:
    """A pair of vehicles whose footprints first overlapped at ``time`` (s) around
    ``x``, ``y`` (m, midpoint of their front bumpers); ``kind`` one of
    :data:`KINDS`."""

    a: str
    b: str
    time: float
    x: float
    y: float
    kind: str = "junction"


class CollisionLog:
    """Collisions of one run, each pair counted once at its onset: ours (the
    footprint test) and SUMO's own report beside it as a cross-check."""

    def __init__(self) -> None:
        self.ours: list[Collision] = []
        self.sumo: list[Collision] = []
        self._ours_seen: set[frozenset[str]] = set()
        self._sumo_seen: set[frozenset[str]] = set()

    def add_overlaps(
        self,
        ii: np.ndarray,
        jj: np.ndarray,
        ids: Sequence[str],
        pos: np.ndarray,
        t: float,
        kind: Callable[[int, int], str],
    ) -> None:
        """Overlapping pairs (index arrays into ``ids``) at run time ``t`` (s);
        ``kind(i, j)`` classifies a pair."""
        for i, j in zip(ii.tolist(), jj.tolist(), strict=True):
            key = frozenset((ids[i], ids[j]))
            if key not in self._ours_seen:
                self._ours_seen.add(key)
                mid = 0.5 * (pos[i] + pos[j])
                a, b = sorted(key)
                self.ours.append(Collision(a, b, t, float(mid[0]), float(mid[1]), kind(i, j)))
                log.info("t = %.1f s: %s and %s collided (%s)", t, a, b, self.ours[-1].kind)

    def add_sumo(
        self,
        records: Sequence[tuple[str, str]],
        ids: Sequence[str],
        pos: np.ndarray,
        t: float,
        kind: Callable[[int, int], str],
    ) -> None:
        """SUMO's (collider, victim) records: it repeats one every step an overlap
        lasts, so the first per pair is kept."""
        for collider, victim in records:
            key = frozenset((collider, victim))
            if key not in self._sumo_seen:
                self._sumo_seen.add(key)
                a, b = sorted(key)
                if a in ids and b in ids:
                    i, j = ids.index(a), ids.index(b)
                    mid = 0.5 * (pos[i] + pos[j])
                    x, y, k = float(mid[0]), float(mid[1]), kind(i, j)
                else:
                    x = y = math.nan
                    k = "junction"
                self.sumo.append(Collision(a, b, t, x, y, k))
                log.info("t = %.1f s: SUMO reports %s and %s colliding (%s)", t, a, b, k)
