"""Synthetic junction paths and observations shared by the controller tests."""

from __future__ import annotations

import math

import numpy as np

from braid_controller.geometry import Polyline
from braid_controller.observation import NEGOTIATION, Observation, Scene
from braid_controller.rollouts import option_tables


def two_strands(t_cross: float, T: int = 21):
    """Strand 0 fixed at x = 0 with y = 0; strand 1 moves left to right at y = 1,
    passing x = 0 at time t_cross (in samples)."""
    t = np.arange(T, dtype=float)
    x1 = (t - t_cross) * 0.5
    xp = np.stack([np.full(T, 0.0), x1])[:, None, :]
    yp = np.stack([np.zeros(T), np.ones(T)])[:, None, :]
    return xp, yp


class Line:
    """A straight path for tests: from ``start`` along ``direction``, ``length`` m,
    entering the junction at ``entry`` m (a PathGeometry)."""

    def __init__(self, index, start, direction, length=100.0, entry=45.0, lane="L"):
        self.index = index
        start = np.asarray(start, float)
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        self.polyline = Polyline(np.array([start, start + length * d]))
        self.entry_s = entry
        self.exit_s = entry + 10.0
        self.from_lane = lane
        self.lateral_axis = np.array([d[1], -d[0]])
        self.limits = ()  # no speed limits known

    @property
    def length(self):
        return self.polyline.length

    @property
    def projection_angle(self):
        return math.atan2(self.lateral_axis[1], self.lateral_axis[0])

    def point_at(self, s):
        return self.polyline.point_at(s)


def obs_for(ego, s, speed, zone, movements, approach, known, true=None, ids=None):
    n = len(s)
    scene = Scene(
        time=0.0,
        ids=tuple(ids or [f"v{k}" for k in range(n)]),
        position=np.zeros((n, 2)),
        heading=np.zeros(n),
        speed=np.asarray(speed, float),
        s=np.asarray(s, float),
        zone=np.asarray(zone),
        approach=tuple(approach),
        known_movement=np.asarray([k if j != ego else -1 for j, k in enumerate(known)]),
        movements=tuple(movements),
    )
    own = known[ego] if known[ego] >= 0 else 0
    return Observation(scene=scene, ego=ego, own_movement=own, true_movement=true)


def five_cars():
    """Five negotiating cars, two of them on the ego's cross street: 2 x 6^4 =
    2,592 option combinations."""
    mv = [
        Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S"),
        Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E"),
        Line(2, (60, 1.8), (0, 1), length=120, entry=57, lane="E"),
        Line(3, (60, 1.8), (0, -1), length=120, entry=57, lane="E"),
        Line(4, (-1.8, 60), (0, -1), length=120, entry=57, lane="N"),
        Line(5, (-1.8, 60), (1, 0), length=120, entry=57, lane="N"),
        Line(6, (-1.8, 60), (-1, 0), length=120, entry=57, lane="N"),
    ]
    o = obs_for(
        0,
        [30.0, 28.0, 20.0, 33.0, 25.0],
        [8, 8, 7, 8, 9],
        [NEGOTIATION] * 5,
        mv,
        ["S", "E", "E", "N", "N"],
        [0, -1, -1, -1, -1],
    )
    return mv, o


def tables(o, ctl):
    """(agents, ego index, option tables) of observation ``o`` as ``ctl`` models it."""
    agents, k = ctl.agents(o)
    angle = o.movements[o.own_movement].projection_angle + ctl.config.tilt
    return agents, k, option_tables(agents, k, angle, horizon=10.0, dt=0.2)
