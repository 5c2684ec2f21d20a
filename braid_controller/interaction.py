"""Who matters to a decision: the interaction set.

A vehicle is negotiated with only while it can still meet the ego: it is not
behind the ego on the ego's own approach lane (a follower yields to its leader,
not the other way round), and under at least one of its path hypotheses it has
not yet passed the part of its path that comes close to the ego's path (its
conflict zone with the ego). Vehicles that drop out add nothing to the braid of
the ego's future but a fixed crossing and multiply the rollouts by their option
count, which is what made decisions grow as 6^k.

Conflict zones come from the paths alone: for paths a and b, the last arc length
on b (m) where b is within ``reach`` m of a (-inf when b never comes that
close), computed once per junction on a 0.5 m sampling of the paths.

Units: m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .geometry import PathGeometry, shared_for_paths
from .rollouts import AgentOptions

#: Paths closer than this (m) conflict: a car width plus the collision
#: sigmoid's threshold distance (delta = 3 m by default) with margin.
DEFAULT_REACH = 5.0


def distance_to_path(points: np.ndarray, path: PathGeometry) -> np.ndarray:
    """Distance (m) of each point (N, 2) to a polyline path."""
    pl = path.polyline
    a = pl.points[:-1]  # (S, 2)
    rel = points[:, None, :] - a[None]  # (N, S, 2)
    t = np.clip(np.sum(rel * pl.directions[None], axis=-1), 0.0, pl.segment_length[None])
    foot = a[None] + t[..., None] * pl.directions[None]
    return np.sqrt(np.sum((points[:, None, :] - foot) ** 2, axis=-1)).min(axis=1)


class ConflictZones:
    """``first[a, b]`` / ``last[a, b]``: the first / last arc length (m) on path b
    within ``reach`` m of path a (+inf / -inf: never), for every pair of a
    junction's paths (``paths[k].index == k``)."""

    def __init__(self, paths: Sequence[PathGeometry], reach: float = DEFAULT_REACH) -> None:
        n = len(paths)
        self.first = np.full((n, n), np.inf)
        self.last = np.full((n, n), -np.inf)
        samples = []
        for p in paths:
            s = np.arange(0.0, p.length + 0.5, 0.5)
            samples.append((s, p.point_at(s)))
        for a, pa in enumerate(paths):
            for b in range(n):
                s, pts = samples[b]
                close = distance_to_path(pts, pa) < reach
                if close.any():
                    hit = np.flatnonzero(close)
                    self.first[a, b] = float(s[hit[0]])
                    self.last[a, b] = float(s[hit[-1]])


def conflict_zones(paths: Sequence[PathGeometry]) -> ConflictZones:
    """The :class:`ConflictZones` of a junction's movement tuple, built once per
    process (about 15 ms on a four-way junction) and shared by every controller."""
    return shared_for_paths(paths, ConflictZones)


def interaction_set(
    agents: Sequence[AgentOptions],
    ego: int,
    zones: ConflictZones,
    horizon: float = math.inf,
    length: float = 0.0,
) -> tuple[list[AgentOptions], int]:
    """The agents the ego negotiates with (the ego first kept in place) and the
    ego's index among them. A vehicle drops out when

    * it is behind the ego on the ego's approach lane (a follower);
    * it is past its conflict zone with the ego's path under every one of its
      path hypotheses; or
    * under every hypothesis it cannot reach that zone, even at its fastest
      option, before ``horizon`` s or before the ego has passed the zone at the
      ego's slowest option (front past the zone's end plus ``length`` m, the
      vehicle length). Nothing of it then enters the rollouts but a fixed
      ordering, and it multiplies their number by its option count.

    With the defaults (no horizon, zero length) only the first two apply."""
    me = agents[ego]
    (own, _), *_ = me.paths
    v_me = min(v for v, _ in me.speeds)
    kept: list[AgentOptions] = []
    at = 0
    for j, ag in enumerate(agents):
        if j == ego:
            at = len(kept)
            kept.append(ag)
            continue
        same_lane = all(p.from_lane == own.from_lane for p, _ in ag.paths)
        if same_lane and ag.s0 < me.s0:
            continue  # a follower on the ego's approach lane
        if all(ag.s0 > zones.last[own.index, p.index] for p, _ in ag.paths):
            continue  # past every place where it could meet the ego's path
        if math.isfinite(horizon) and not _can_meet(
            ag, me, zones, v_me=v_me, horizon=horizon, length=length
        ):
            continue
        kept.append(ag)
    return kept, at


def _can_meet(ag, me, zones: ConflictZones, *, v_me: float, horizon: float, length: float):
    """Whether ``ag`` can reach its conflict zone with the ego's path (its first)
    within the horizon and before the ego (at ``v_me``) has passed it."""
    (own, _), *_ = me.paths
    v = max(v for v, _ in ag.speeds)
    for p, _ in ag.paths:
        ahead = zones.first[own.index, p.index] - ag.s0  # m to the zone on its path
        if ahead <= 0:
            return True  # already in it
        arrive = ahead / v if v > 0 else math.inf
        passed = (zones.last[p.index, own.index] + length - me.s0) / v_me if v_me > 0 else math.inf
        if arrive <= horizon and arrive <= passed:
            return True
    return False
