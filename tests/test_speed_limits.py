"""The road's speed limits in the braid driver (no SUMO): the path's profile,
the command cap with braking for a lower limit ahead, and rollouts that drive
each lane at its scaled speed."""

import math

import numpy as np
import pytest
from scenes import Line, obs_for

from braid_controller.catalogue import make_controller
from braid_controller.rollouts import AgentOptions, option_tables
from braid_controller.speed_limits import LIMIT_DECEL, limit_speed, limited_arcs, profile


def _turn_line(index=0, limits=((0.0, 13.9), (50.0, 8.7), (60.0, 13.9))):
    """A 100 m path: approach at 13.9 m/s, a 10 m turn at 8.7 m/s from 50 m."""
    p = Line(index, (0.0, -50.0), (0.0, 1.0), length=100.0, entry=50.0)
    p.limits = limits
    return p


def test_profile_scales_each_lane_to_the_approach_limit():
    prof = profile(_turn_line())
    assert list(prof.ratios) == pytest.approx([1.0, 8.7 / 13.9, 1.0])
    assert not prof.uniform
    # 10 m at ratio r take 10 / r stretched metres
    assert prof.stretched(np.array([60.0]))[0] == pytest.approx(50.0 + 10.0 * 13.9 / 8.7)
    s = np.array([0.0, 20.0, 55.0, 70.0, 120.0])
    assert prof.unstretched(prof.stretched(s)) == pytest.approx(s)
    assert profile(Line(1, (0, 0), (1, 0))).uniform  # no limits known: nothing changes


def test_limit_speed_brakes_in_time_for_the_turn_and_keeps_the_car_factor():
    prof = profile(_turn_line())
    # far before the turn: the approach's limit (a car at its limit, factor 1)
    assert limit_speed(prof, 0.0, 13.9, 13.9, 0.1) == pytest.approx(13.9)
    # 20 m before it, driving 13.9: able to slow to 8.7 at LIMIT_DECEL by 50 m
    room = 20.0 - 13.9 * 0.1
    want = math.sqrt(8.7**2 + 2 * LIMIT_DECEL * room)
    assert limit_speed(prof, 30.0, 13.9, 13.9, 0.1) == pytest.approx(want)
    assert limit_speed(prof, 52.0, 8.7, 13.9, 0.1) == pytest.approx(8.7)  # on the turn
    assert limit_speed(prof, 65.0, 8.7, 13.9, 0.1) == pytest.approx(13.9)  # past it
    # a car with factor 0.5 (7 m/s on a 13.9 approach) drives the turn at half its limit
    assert limit_speed(prof, 55.0, 4.0, 6.95, 0.1) == pytest.approx(4.35)
    # a factor above 1 never takes the car above the limit
    assert limit_speed(prof, 0.0, 13.9, 16.0, 0.1) == pytest.approx(13.9)


def _worst_excess(condition: str) -> float:
    """Driven step by step on the observation alone through the turn: the most
    (m/s) the car was above its lane's limit."""
    path = _turn_line()
    ctl = make_controller(condition, 13.9, 0.7)
    s, v, dt = 0.0, 13.9, 0.1
    worst = 0.0
    while s < 90.0:
        o = obs_for(0, [s], [v], [0], [path], ["L"], [0])
        v = ctl.decide(o)
        s += v * dt
        lane_limit = 8.7 if 50.0 <= s < 60.0 else 13.9
        worst = max(worst, v - lane_limit)
    return worst


def test_the_braid_driver_slows_for_a_turn_by_its_start():
    """A car approaching a turn at its limit enters it no faster than the
    monitors' 0.5 m/s above the limit; braid-1 (the historical C12) took it at
    the approach's speed."""
    assert _worst_excess("braid") <= 0.5
    assert _worst_excess("C12") == pytest.approx(13.9 - 8.7)


def test_rollouts_drive_a_limited_turn_at_its_speed():
    path = _turn_line()
    free = AgentOptions(paths=((path, 1.0),), speeds=((13.9, 1.0),), s0=40.0)
    kept = AgentOptions(paths=((path, 1.0),), speeds=((13.9, 1.0),), s0=40.0, limited=True)
    tab_free = option_tables([free], 0, 0.0, horizon=3.0, dt=0.1)
    tab_kept = option_tables([kept], 0, 0.0, horizon=3.0, dt=0.1)
    y_free, y_kept = tab_free.Y[0], tab_kept.Y[0]  # path goes north: Y is the arc
    assert y_kept[0] == pytest.approx(y_free[0])
    # after 2 s at 13.9 a free car is 27.8 m on; the limited one lost time on the turn
    t = 20
    lost = (10.0 / 8.7 - 10.0 / 13.9) * 13.9  # metres behind once past the turn
    assert y_free[t] - y_kept[t] == pytest.approx(lost, abs=1e-6)
    arcs = limited_arcs([path], np.array([40.0]), np.array([[40.0, 50.0, 60.0]]))
    assert arcs[0] == pytest.approx([40.0, 50.0, 50.0 + 10.0 * 8.7 / 13.9])


@pytest.mark.slow
def test_on_a_network_with_turn_speed_limits_braid_cars_keep_every_limit():
    """SUMO's turn speed limits (internal lanes of turns at 6.5 and 8.7 m/s on a
    50 km/h road, a 40 km/h minor road): the speeding monitor reads 0 for the
    recommended driver and fires for braid-1 (the historical C12), which took
    the turns at the approach's speed."""
    from pathlib import Path

    from sumo_net.study.experiment import run_experiment
    from sumo_net.study.scenario import load_scenario

    here = Path(__file__).resolve().parents[1] / "scenarios/investigate/user_fourway.toml"
    sc = load_scenario(here, run={"warmup": 0.0, "duration": 90.0})
    rows = {c: run_experiment(sc.experiment(0), c).row for c in ("braid", "C12")}
    assert rows["braid"]["error"] == "" and rows["braid"]["braid_vehicles"] > 10
    assert rows["braid"]["speeding_share_braid"] == 0.0
    assert rows["braid"]["speeding_worst_braid_mps"] <= 0.5
    assert rows["C12"]["speeding_worst_braid_mps"] > 2.0
