"""The safe following speed: a command filter that never lets a vehicle drive
faster than it can stop behind the nearest body ahead on its own path.

Units: m, s, m/s, rad.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from .config import BraidConfig
from .decision import Decision
from .observation import Observation
from .rollouts import FOLLOW_GAP
from .step_work import step_work

#: Braking (m/s^2) of the safe following speed (its margin: FOLLOW_GAP).
FOLLOW_DECEL = 4.5
#: A point of another car's body this close (m) to the own path, laterally, is on
#: it: two half widths (1.8 m cars) so that a body that would touch the ego counts.
ON_PATH = 1.8
#: Where along a car's length (fractions, front to rear) its body is checked.
BODY_POINTS = np.array([0.0, 0.5, 1.0])


def follow_speed(
    obs: Observation, length: float, horizon: float = 60.0, *, step_ahead: bool = False
) -> float:
    """The highest speed (m/s) from which the ego can still stop behind the
    nearest part of another car's body ahead of it on its own path, if that car
    braked at the same rate: gap g from the ego's front to that point, the car's
    speed along the path v_l, ``sqrt(v_l^2 + 2 b (g - margin - v_l dt))`` (inf
    when nothing is ahead within ``horizon`` m). With ``step_ahead`` the ego
    drives one step at the speed v it is given before it brakes (Krauss's safe
    speed with a reaction time of one step, ``-b dt + sqrt(b^2 dt^2 + v_l^2 +
    2 b (g - margin))``): the form that stays safe when a car's braking is
    bounded (:class:`~braid_controller.dynamics.Dynamics`), where the first
    form, which counts the step at the leader's speed, lets a faster car close
    in further than it can then brake for. Everything comes from the
    observation: front, middle and rear of every car (from its heading and the
    vehicle ``length``) projected on the ego's own path.

    A car crossing the path ahead counts too (an obstacle to stop behind, with
    its speed along the path, about 0): with its front alone a crossing car
    stopped counting once its front had passed, while its rear still blocked
    the path, and the ego drove into its side. Requiring cars to head along the
    path removed C6's timeouts but raised its collisions everywhere
    (EXPERIMENTS.md); the price is that two cars can block each other."""
    found = body_ahead(obs, length, horizon)
    if found is None:
        return math.inf
    gap, vl = found
    if step_ahead:
        return safe_speed(gap - FOLLOW_GAP, vl, obs.step_length)
    b, dt = FOLLOW_DECEL, obs.step_length
    room = gap - FOLLOW_GAP - vl * dt
    return math.sqrt(max(vl * vl + 2.0 * b * room, 0.0)) if room > 0 else 0.0


def body_ahead(
    obs: Observation, length: float, horizon: float = 60.0
) -> tuple[float, float] | None:
    """The nearest part of another car's body ahead of the ego on its own path
    (cars of ``length`` m, front, middle and rear projected on the path): the
    gap (m) from the ego's front to it and that car's speed along the path
    (m/s, at least 0); None when nothing is ahead within ``horizon`` m."""
    me = obs.ego
    # every car's body on this path is the same for every ego on the path: once a step
    bodies = step_work(obs.scene).memo(
        ("bodies on path", obs.own_movement, length),
        lambda: _Bodies(obs, obs.movements[obs.own_movement].polyline, length),
    )
    # the ego's front is its first body point (BODY_POINTS[0] = 0): its projection
    # is in the memo already (a second projection per call was 4 % of a C8 run)
    s_me = bodies.front[me]
    if s_me != s_me:  # NaN (no position): nothing is ahead, as s > NaN never holds
        return None
    # the nearest point on the path strictly ahead that is not the ego's own, ties
    # to the first car and point (what argmin over the (car, point) table gives)
    order = bodies.order
    i = bisect.bisect_right(order, (s_me, math.inf))
    while i < len(order) and order[i][1] // len(BODY_POINTS) == me:
        i += 1
    if i == len(order) or order[i][0] - s_me >= horizon:
        return None
    s_jk, flat, path_heading = order[i]
    j = flat // len(BODY_POINTS)
    heading, speed = step_work(obs.scene).memo("heading and speed lists", lambda: _lists(obs))
    along = math.cos(heading[j] - path_heading)
    return s_jk - s_me, max(speed[j] * along, 0.0)


def safe_speed(room: float, v_lead: float, dt: float) -> float:
    """Krauss's safe speed (m/s) with a reaction time of one step ``dt`` (s):
    the highest v from which driving ``dt`` at v and then braking at
    FOLLOW_DECEL stops within ``room`` m plus the leader's stopping distance
    from ``v_lead`` m/s at the same rate (0 when there is no room)."""
    if room <= 0:
        return 0.0
    b = FOLLOW_DECEL
    return -b * dt + math.sqrt(b * b * dt * dt + v_lead * v_lead + 2.0 * b * room)


def _bodies_on(obs: Observation, path, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Front, middle and rear of every car (from its position, heading and
    ``length``) projected on ``path``: arc lengths (n, 3) and whether each point
    is on the path (within ON_PATH, or past its end on its last direction)."""
    # the body points are the same for every path: once a step
    body = step_work(obs.scene).memo(("body points", length), lambda: _body_points(obs, length))
    s = path.project(body)  # (n, 3) arc length on the path
    near = np.hypot(*np.moveaxis(body - path.point_at(s), -1, 0)) < ON_PATH
    _beyond_the_end(path, body, s, near)
    return s, near


class _Bodies:
    """Every car's body on one path in one step, for every ego on that path:
    ``front`` (arc length m of each car's front) and ``order``, the (arc length,
    flat point index car * 3 + point, the path's heading there in rad) of the
    points on the path, sorted (a bisection per ego instead of half a dozen
    numpy passes: the following cap runs for every car every step), as Python
    floats."""

    def __init__(self, obs: Observation, path, length: float) -> None:
        s, near = _bodies_on(obs, path, length)
        self.front: list[float] = s[:, 0].tolist()
        on = np.flatnonzero(near.ravel())
        s_on = s.ravel()[on]
        points = zip(s_on.tolist(), on.tolist(), path.heading_at(s_on).tolist(), strict=True)
        self.order: list[tuple[float, int, float]] = sorted(points)


def _lists(obs: Observation) -> tuple[list[float], list[float]]:
    """Every car's heading (rad) and speed (m/s) as lists, once a step."""
    return obs.heading.tolist(), obs.speed.tolist()


def _body_points(obs: Observation, length: float) -> np.ndarray:
    """Front, middle and rear (m) of every car from its position and heading:
    (n, 3, 2)."""
    h = obs.heading
    back = np.stack((np.cos(h), np.sin(h)), axis=1)[:, None, :] * (BODY_POINTS * length)[:, None]
    return obs.position[:, None, :] - back


def _beyond_the_end(path, body: np.ndarray, s: np.ndarray, near: np.ndarray) -> None:
    """Body points past the path's end, on its last direction extended (as the
    rollouts drive on): on a network a junction's exit can be a few metres long
    and the car to stop behind is on the next road. Updates ``s`` and ``near``."""
    end = path.length
    at_end = s >= end - 1e-9
    if not at_end.any():
        return
    d = path.end_direction
    rel = body[at_end] - path.point_at(end)
    along = rel @ d
    lateral = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0])
    on = (along > 0) & (lateral < ON_PATH)
    s[at_end] = np.where(on, end + along, s[at_end])
    near[at_end] |= on


@dataclass(frozen=True)
class FollowCap:
    """Never command more than :func:`follow_speed` behind the car ahead on the
    own path (stopping distance at FOLLOW_DECEL with FOLLOW_GAP of margin);
    stateless.

    follow_bounded: plan for a car whose braking is bounded
        (:class:`~braid_controller.dynamics.Dynamics`; the default, the
        recommended driver's): the safe speed counts the step the ego drives at
        the commanded speed before it brakes (:func:`follow_speed`'s
        ``step_ahead``), and it also keeps the car able to stop behind the car
        ahead on its route that its own sensor reads (``Observation.ahead``): on
        a network that car can be past a bend beyond the junction's exit, where
        the bodies projected on the path do not reach. Off: the safe speed of a
        car that changes speed at once (the historical C6-C9).
    """

    follow_bounded: bool = True

    def build(self, config: BraidConfig) -> _FollowCapFilter:
        return _FollowCapFilter(config.vehicle_length, self.follow_bounded)


class _FollowCapFilter:
    def __init__(self, length: float, bounded: bool) -> None:
        self.length = length
        self.bounded = bounded

    @property
    def senses_leader(self) -> bool:
        """Whether the runtime reads the car ahead on the route for this filter."""
        return self.bounded

    def __call__(self, obs: Observation, u: float, last: Decision | None) -> float:
        if self.bounded and obs.ahead is not None:
            gap, v_lead = obs.ahead
            u = min(u, safe_speed(gap - FOLLOW_GAP, v_lead, obs.step_length))
        if obs.n < 2:
            return u
        v = follow_speed(obs, self.length, step_ahead=self.bounded)
        return u if v >= u else v
