"""Bounded speed changes (braid_controller.dynamics) and the following cap that
plans its stop one step ahead (C10)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import Line, obs_for

from braid_controller.catalogue import make_controller, recipe
from braid_controller.config import BraidConfig
from braid_controller.dynamics import Dynamics
from braid_controller.following import FOLLOW_DECEL, FollowCap, follow_speed
from braid_controller.observation import NEGOTIATION
from braid_controller.rollouts import FOLLOW_GAP

LANE = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")


def _behind(gap_front: float, v_me: float, v_lead: float):
    """The ego 20 m along the lane at v_me, a car gap_front m ahead (front to
    front) at v_lead, both heading along the lane."""
    o = obs_for(
        0, [20.0, 20.0 + gap_front], [v_me, v_lead], [NEGOTIATION] * 2, [LANE], ["S", "S"], [0, 0]
    )
    o.scene.position = np.array([LANE.point_at(20.0), LANE.point_at(20.0 + gap_front)])
    o.scene.heading = np.array([math.pi / 2, math.pi / 2])
    return o


def test_a_command_changes_the_speed_by_no_more_than_the_car_can():
    f = Dynamics(accel_limit=2.0, brake_limit=8.0).build(None)
    alone = obs_for(0, [20.0], [10.0], [NEGOTIATION], [LANE], ["S"], [0])
    assert f(alone, 0.0, None) == pytest.approx(10.0 - 0.8)  # a stop asked: 8 m/s^2 for 0.1 s
    assert f(alone, 30.0, None) == pytest.approx(10.0 + 0.2)  # speeding up: 2 m/s^2
    assert f(alone, 9.5, None) == 9.5  # within both limits: as commanded
    slow = obs_for(0, [20.0], [0.3], [NEGOTIATION], [LANE], ["S"], [0])
    assert f(slow, 0.0, None) == 0.0  # never below 0


@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan])
def test_the_limits_must_be_finite_and_positive(bad):
    with pytest.raises(ValueError, match="accel_limit"):
        Dynamics(accel_limit=bad)
    with pytest.raises(ValueError, match="brake_limit"):
        Dynamics(brake_limit=bad)


def test_the_step_ahead_follow_speed_is_krauss_safe_speed():
    o = _behind(30.0, 12.0, 5.0)
    b, dt = FOLLOW_DECEL, 0.1
    room = 30.0 - 4.7 - FOLLOW_GAP
    v = follow_speed(o, 4.7, step_ahead=True)
    assert v == pytest.approx(-b * dt + math.sqrt((b * dt) ** 2 + 25.0 + 2 * b * room))
    # one step at v, then braking at b, stops within the room the leader leaves
    # braking at b from its speed: v dt + v^2 / 2b = room + v_l^2 / 2b
    assert v * dt + v * v / (2 * b) == pytest.approx(room + 25.0 / (2 * b))
    # stricter than the first form, which counts the step at the leader's speed
    assert v < follow_speed(o, 4.7)
    assert follow_speed(_behind(6.0, 8.0, 0.0), 4.7, step_ahead=True) == 0.0


def test_a_bounded_car_brakes_behind_a_leader_that_stops_without_touching_it():
    """Closing in at 13.9 m/s on a car at 5 m/s that then brakes at 4.5 m/s^2
    to a stop: under C10's filters the ego never reaches its rear, and its
    speed never changes faster than the limits allow."""
    cfg, rec = recipe("C10").configured()
    follow, dyn = (
        [f.build(cfg) for f in rec.filters if isinstance(f, kind)] for kind in (FollowCap, Dynamics)
    )
    s_me, v_me, s_l, v_l, dt = 0.0, 13.9, 60.0, 5.0, 0.1
    closest = math.inf
    for step in range(300):
        o = _behind(s_l - s_me, v_me, v_l)
        u = dyn[0](o, follow[0](o, 13.9, None), None)
        assert -9.0 * dt - 1e-9 <= u - v_me <= 2.6 * dt + 1e-9
        v_me = u
        if step >= 30:
            v_l = max(v_l - FOLLOW_DECEL * dt, 0.0)
        s_me += v_me * dt
        s_l += v_l * dt
        closest = min(closest, s_l - 4.7 - s_me)
    assert v_me == pytest.approx(0.0, abs=1e-6)
    assert closest > 0.0


def test_the_bounded_follow_cap_stops_behind_the_car_ahead_on_the_route():
    """A queue past a bend beyond the exit is not on the path's bodies; the
    car's sensor reading of the car ahead on its route (``Observation.ahead``)
    caps it all the same under C10, and is ignored by the unbounded cap."""
    from dataclasses import replace

    from braid_controller.following import safe_speed

    alone = obs_for(0, [20.0], [13.9], [NEGOTIATION], [LANE], ["S"], [0])
    seen = replace(alone, ahead=(12.0, 0.0))
    bounded = FollowCap(follow_bounded=True).build(BraidConfig())
    assert bounded(seen, 13.9, None) == pytest.approx(safe_speed(12.0 - FOLLOW_GAP, 0.0, 0.1))
    assert bounded(seen, 13.9, None) < 10.0
    assert bounded(alone, 13.9, None) == 13.9  # nothing read: nothing to stop for
    unbounded = FollowCap(follow_bounded=False).build(BraidConfig())
    assert bounded.senses_leader and not unbounded.senses_leader
    assert unbounded(seen, 13.9, None) == 13.9
    assert make_controller("C10", 13.9, 0.7).senses_leader
    assert not make_controller("C9", 13.9, 0.7).senses_leader
