"""The road's speed limits: a command filter that keeps a car at or below the
legal speed of its lane and of every lane ahead on its path, braking in time
for a lower one (a turn), and the same speed profile for the rollouts.

A path's limits are read from the observation (``PathGeometry.limits``: per
SUMO lane of the path, where it starts and its speed limit; the road signs a
driver sees). A car's desired speed on each lane follows its speed factor as
SUMO's drivers' does: ``f = v_high / (the approach's limit)``, desired
``min(f, 1) x limit`` on every lane (a factor above 1 never takes a braid car
over the limit). The rollouts scale every vehicle's speed on a lane by
``min(1, limit / approach limit)``: the same profile for the others, whose
factors are unknown, and the turns they will really drive.

Units: m, s, m/s, m/s^2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .config import BraidConfig
from .decision import Decision
from .geometry import PathGeometry
from .observation import Observation

#: Deceleration (m/s^2) planned to reach a lower limit ahead: comfortable, below
#: SUMO's default decel (4.5), so that the bounded speed changes never bind.
LIMIT_DECEL = 3.0


@dataclass(frozen=True)
class Profile:
    """One path's limits: ``starts`` (k,) m where each lane begins along the
    path (the first at 0), ``limits`` (k,) m/s, ``ratios`` (k,) each lane's
    limit over the approach's, at most 1, and ``sigma`` (k,) the path's
    stretched arc length at each start (``integral ds / ratio``: a rollout
    that drives a free distance D from s0 is where sigma(s) = sigma(s0) + D);
    ``bounded``: some lane has a known limit (the filter has work to do)."""

    starts: np.ndarray
    limits: np.ndarray
    ratios: np.ndarray
    sigma: np.ndarray
    bounded: bool

    @property
    def uniform(self) -> bool:
        """No lane is slower than the approach (rollouts need no stretching)."""
        return bool((self.ratios >= 1.0).all())

    def stretched(self, s: np.ndarray) -> np.ndarray:
        """sigma at arc lengths ``s`` (m): below the path, at the approach's rate."""
        k = np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, None)
        return self.sigma[k] + (s - self.starts[k]) / self.ratios[k]

    def unstretched(self, sigma: np.ndarray) -> np.ndarray:
        """The arc lengths (m) at stretched lengths ``sigma`` (inverse of
        :meth:`stretched`; past the last lane at its rate)."""
        k = np.clip(np.searchsorted(self.sigma, sigma, side="right") - 1, 0, None)
        return self.starts[k] + (sigma - self.sigma[k]) * self.ratios[k]


_PROFILES: dict[int, tuple[PathGeometry, Profile]] = {}


def profile(path: PathGeometry) -> Profile:
    """The :class:`Profile` of ``path`` (made once per path object). A path
    without limits (``limits`` empty or absent) has one unlimited lane."""
    hit = _PROFILES.get(id(path))
    if hit is not None and hit[0] is path:
        return hit[1]
    spans = tuple(getattr(path, "limits", ()) or ((0.0, math.inf),))
    starts = np.array([max(s, 0.0) if k else 0.0 for k, (s, _) in enumerate(spans)])
    limits = np.array([v for _, v in spans], dtype=float)
    first = float(limits[0])
    ratios = np.ones(len(limits))
    if math.isfinite(first) and first > 0:  # an unknown approach limit scales nothing
        known = np.isfinite(limits) & (limits > 0)
        ratios[known] = np.minimum(limits[known] / first, 1.0)
    sigma = np.concatenate(([0.0], np.cumsum(np.diff(starts) / ratios[:-1])))
    out = Profile(starts, limits, ratios, sigma, bool(np.isfinite(limits).any()))
    if len(_PROFILES) > 4096:  # a town has thousands of paths; keep the memory bounded
        _PROFILES.clear()
    _PROFILES[id(path)] = (path, out)
    return out


def limited_arcs(paths: Sequence[PathGeometry], s0: np.ndarray, arc: np.ndarray) -> np.ndarray:
    """Arc lengths ``arc`` (rows, T) m of option rows on ``paths`` (one per row)
    from ``s0`` (rows,), with each row's speed scaled on every lane by the
    lane's ratio (:class:`Profile`); rows on uniform paths are unchanged."""
    out = arc
    by_path: dict[int, list[int]] = {}
    for r, p in enumerate(paths):
        by_path.setdefault(id(p), []).append(r)
    for rows in by_path.values():
        prof = profile(paths[rows[0]])
        if prof.uniform:
            continue
        if out is arc:
            out = arc.copy()
        idx = np.array(rows)
        free = arc[idx] - s0[idx, None]  # the distance driven at the free speed
        out[idx] = prof.unstretched(prof.stretched(s0[idx])[:, None] + free)
    return out


def limit_speed(prof: Profile, s: float, v_now: float, v_high: float, dt: float) -> float:
    """The highest speed (m/s) a car at arc length ``s`` (m, its front) with
    speed ``v_now`` may be commanded: at most ``min(f, 1)`` times the limit of
    its lane (``f = v_high`` over the approach's limit) and able to slow to
    that of every lane ahead at :data:`LIMIT_DECEL` by the lane's start,
    counting the step it drives at ``v_now`` first."""
    first = prof.limits[0]
    if math.isfinite(first) and first > 0:
        # min(f, 1) x limit, as v x (limit / first): bit for bit v on a lane as
        # fast as the approach (no rounding where nothing changes)
        caps = min(v_high, first) * (prof.limits / first)
    else:
        caps = prof.limits
    k = int(np.searchsorted(prof.starts, s, side="right")) - 1
    cap = float(caps[max(k, 0)])
    for j in range(max(k, 0) + 1, len(caps)):
        if caps[j] < cap:
            room = max(prof.starts[j] - s - v_now * dt, 0.0)
            cap = min(cap, math.sqrt(caps[j] ** 2 + 2.0 * LIMIT_DECEL * room))
    return cap


@dataclass(frozen=True)
class SpeedLimits:
    """Never command more than the road allows (:func:`limit_speed`): the
    lane's limit (scaled by the car's speed factor, never above the limit)
    and a lower limit ahead on the path braked for in time. The car's
    ``v_high`` is given by the controller (:meth:`_SpeedLimitsFilter.drives_at`)."""

    def build(self, config: BraidConfig) -> _SpeedLimitsFilter:
        return _SpeedLimitsFilter()


class _SpeedLimitsFilter:
    def __init__(self) -> None:
        self.v_high = math.inf

    def drives_at(self, v_high: float) -> None:
        """The car's desired speed (m/s) on the approach it is on."""
        self.v_high = v_high

    def __call__(self, obs: Observation, u: float, last: Decision | None) -> float:
        s = float(obs.s[obs.ego])
        if not math.isfinite(s):
            return u
        prof = profile(obs.movements[obs.own_movement])
        if not prof.bounded:
            return u
        v = float(obs.speed[obs.ego])
        return min(u, limit_speed(prof, s, v, self.v_high, obs.step_length))
