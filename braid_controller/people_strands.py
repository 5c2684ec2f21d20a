"""People as strands of a car's braid inference.

A person near a crossing that the ego's path meets is one more strand of the
joint future the ego reasons about, with hypotheses of where they walk, each
a rollout at walking speed read from how they move now (no message, no
intent):

- on the crossing, walking along it: they walk on to its far end (and beyond
  onto the walking area), or they stop where they are (:data:`P_STOP`);
  standing on it: they walk to either end, or go on standing;
- off the crossing, within :data:`NEAR` m of one of its ends (the kerb, the
  corner's walking area, the sidewalk that leads there), standing or walking
  towards that end: they step onto it and cross to the other end, or they go
  on as they are (standing, or walking straight on: along the sidewalk, round
  the corner); how likely they are to cross depends on how they move
  (:data:`P_CROSS_STANDING`, :data:`P_CROSS_TOWARDS`, :data:`P_CROSS_PASSING`).

Each person enters the decision through its pair with the ego (the factored
approximation of :mod:`braid_controller.factored`: the (ego, person) braid is a
2-strand braid, its class the exponent sum of the pair's crossings on the
projection axis), so a person costs K_ego x (their hypotheses) option pairs,
not a factor on the enumeration. The nearest :data:`MAX_PEOPLE` count.

Conventions: m, s, m/s; positions in the network's plane, a person's strand
is the centre of their disc; a crossing's axis as in
:mod:`braid_controller.crosswalks`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from .crosswalks import STANDING, CrossingMap, People, people_seen
from .factored import pair_beliefs
from .geometry import PathGeometry
from .observation import Observation
from .rollouts import OptionTables

#: A person off a crossing within this (m) of one of its ends may step onto it.
NEAR = 6.0
#: Walking speed (m/s) of a hypothesis for a person standing now (SUMO's
#: pedestrians walk 1.07-1.5 m/s by default), and the range (m/s) a walking
#: person's own speed is held within.
WALK = 1.3
WALK_RANGE = (0.8, 2.0)
#: P(a person walking along a crossing stops on it); P(a person standing at or
#: near a kerb steps on); P(one walking towards the crossing's end steps on);
#: P(one walking near the end but not towards it turns onto it).
P_STOP = 0.1
P_CROSS_STANDING = 0.5
P_CROSS_TOWARDS = 0.7
P_CROSS_PASSING = 0.3
#: At most this many people (the nearest to the crossings ahead) per decision.
MAX_PEOPLE = 6


@dataclass(frozen=True)
class Hypothesis:
    """One way a person may walk: through ``points`` (k, 2) m at ``speed``
    m/s from the first (on straight past the last; a single point: standing),
    with probability ``p``."""

    points: np.ndarray
    speed: float
    p: float


@dataclass(frozen=True)
class PersonStrands:
    """The people of one decision as option rows, like
    :class:`~braid_controller.rollouts.OptionTables`' (one row per hypothesis,
    person after person): ``X``, ``Y`` (rows, T) projected coordinates, ``C``
    (rows, T) complex centres (m), ``sizes`` (hypotheses per person),
    ``weights`` (per person, (K,) the hypotheses' probabilities)."""

    X: np.ndarray
    Y: np.ndarray
    C: np.ndarray
    sizes: tuple[int, ...]
    weights: tuple[np.ndarray, ...]


def walked(points: np.ndarray, speed: float, times: np.ndarray) -> np.ndarray:
    """Positions (T, 2) m of a walk through ``points`` (k, 2) at ``speed`` m/s
    at ``times`` (T,) s, on straight along the last leg past the last point."""
    if len(points) == 1 or speed <= 0.0:
        return np.repeat(points[:1], len(times), axis=0)
    legs = np.diff(points, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    keep = lengths > 1e-9
    if not keep.any():
        return np.repeat(points[:1], len(times), axis=0)
    pts = np.vstack([points[:1], points[1:][keep]])
    cum = np.concatenate(([0.0], np.cumsum(lengths[keep])))
    d = speed * times
    out = np.column_stack([np.interp(d, cum, pts[:, 0]), np.interp(d, cum, pts[:, 1])])
    last = legs[keep][-1] / lengths[keep][-1]
    beyond = np.maximum(d - cum[-1], 0.0)
    return out + beyond[:, None] * last[None, :]


def hypotheses_at(
    position: np.ndarray, velocity: np.ndarray, c: CrossingMap
) -> list[Hypothesis] | None:
    """Where a person at ``position`` (2,) m moving at ``velocity`` (2,) m/s
    may walk with respect to crossing ``c`` (the module's rules); None when
    they are neither on it nor near one of its ends."""
    a, u, n, length = c.axes
    d = position - a
    t, w = float(d @ u), float(d @ n)
    vt, vw = float(velocity @ u), float(velocity @ n)
    speed = math.hypot(vt, vw)
    half = 0.5 * c.width
    pace = min(max(speed, WALK_RANGE[0]), WALK_RANGE[1]) if speed >= STANDING else WALK
    here = position[None, :]
    lane = min(max(w, -half), half)  # where across the strip they walk
    ends = (a + lane * n, a + length * u + lane * n)  # t = 0 and t = length
    if 0.0 <= t <= length and abs(w) <= half + 0.5:
        if speed >= STANDING and abs(vt) >= STANDING:
            far = ends[1] if vt > 0 else ends[0]
            on = np.vstack([here, far[None], (far + math.copysign(1.0, vt) * u)[None]])
            return [Hypothesis(on, pace, 1.0 - P_STOP), Hypothesis(here, 0.0, P_STOP)]
        both = [
            np.vstack([here, e[None], (e + s * u)[None]])
            for e, s in zip(ends, (-1, 1), strict=True)
        ]
        rest = 0.5 * (1.0 - P_STOP)
        return [
            Hypothesis(both[0], WALK, rest),
            Hypothesis(both[1], WALK, rest),
            Hypothesis(here, 0.0, P_STOP),
        ]
    # off the crossing: the nearer end is where they would step on
    near_end, far_end, sign = (
        (ends[0], ends[1], 1.0) if t < 0.5 * length else (ends[1], ends[0], -1.0)
    )
    gap = position - near_end
    dist = math.hypot(*gap)
    if dist > NEAR:
        return None
    cross = np.vstack([here, near_end[None], far_end[None], (far_end + sign * u)[None]])
    if speed < STANDING:
        p = P_CROSS_STANDING
        stay = Hypothesis(here, 0.0, 1.0 - p)
    else:
        towards = -(gap @ velocity) / max(dist * speed, 1e-9)  # cos of the angle to the end
        if towards < -0.2:
            return None  # walking away from the crossing
        p = P_CROSS_TOWARDS if towards > 0.7 else P_CROSS_PASSING
        ahead = here + velocity[None, :] / speed
        stay = Hypothesis(np.vstack([here, ahead]), pace, 1.0 - p)
    return [Hypothesis(cross, pace, p), stay]


def person_strands(
    people: People,
    path: PathGeometry,
    s_me: float,
    length: float,
    times: np.ndarray,
    angle: float,
) -> PersonStrands | None:
    """The strands of the people near the crossings that the ego (front at arc
    length ``s_me`` m on ``path``, body ``length`` m) has not yet passed,
    sampled at ``times`` (s) and projected on the axis at ``angle`` (rad);
    None when nobody is near one."""
    walks = people.walks
    zones = [z for z in walks.zones(path) if s_me - length <= z.s_out]
    if not zones or not len(people.position):
        return None
    crossings = [(walks.crossings[z.crossing], z) for z in zones]
    mids = [np.asarray(c.a) + 0.5 * (z.t_lo + z.t_hi) * c.axes[1] for c, z in crossings]
    found: list[tuple[float, list[Hypothesis]]] = []
    for pos, vel in zip(people.position, people.velocity, strict=True):
        # one strand per person: the nearest crossing ahead they may be on or step onto
        best = None
        for (c, _), mid in zip(crossings, mids, strict=True):
            far = math.hypot(*(pos - mid))
            if far > c.axes[3] + 2.0 * NEAR or (best is not None and far >= best[0]):
                continue  # a cheap bound before the rules
            hyps = hypotheses_at(pos, vel, c)
            if hyps:
                best = (far, hyps)
        if best is not None:
            found.append(best)
    if not found:
        return None
    found.sort(key=lambda f: f[0])
    chosen = [h for _, h in found[:MAX_PEOPLE]]
    rows = [walked(h.points, h.speed, times) for hyps in chosen for h in hyps]
    pts = np.stack(rows)  # (rows, T, 2)
    cs, sn = math.cos(angle), math.sin(angle)
    X = cs * pts[..., 0] + sn * pts[..., 1]
    Y = -sn * pts[..., 0] + cs * pts[..., 1]
    C = pts[..., 0] + 1j * pts[..., 1]
    weights = tuple(np.array([h.p for h in hyps]) for hyps in chosen)
    return PersonStrands(X, Y, C, tuple(len(h) for h in chosen), weights)


def people_factors(
    tab: OptionTables, strands: PersonStrands, a: float, delta: float, clustering: bool
) -> tuple[list[np.ndarray], int, int, int]:
    """Per person, ``bel[u, c]``: the mass of the (ego, person) braid class c
    among the (ego option u, hypothesis) pairs (weighted by the hypothesis's
    probability and the pair's P(no collision), the sigmoid's ``a`` 1/m and
    ``delta`` m on the distance between the car's footprint centre and the
    person), as :func:`~braid_controller.factored.pair_beliefs` forms a car's
    pair factor; with the class count, the unclassifiable pairs and the pairs."""
    e = tab.rows(tab.ego)
    k = e.stop - e.start
    both = OptionTables(
        np.vstack([tab.X[e], strands.X]),
        np.vstack([tab.Y[e], strands.Y]),
        np.vstack([tab.C[e], strands.C]),
        (k, *strands.sizes),
        [np.ones(k), *strands.weights],
        tab.times,
        0,
        tab.ego_speeds,
    )
    return pair_beliefs(both, range(1, 1 + len(strands.sizes)), a, delta, clustering)


def people_view(obs: Observation, length: float) -> Callable | None:
    """What a decision needs to make the people's strands (called with the
    rollouts' ``times`` s and the projection ``angle`` rad), or None when
    the scene has nobody in it; ``length``: the car's body (m)."""
    seen = people_seen(obs)
    if seen is None:
        return None
    people, path, s_me = seen
    return partial(person_strands, people, path, s_me, length)
