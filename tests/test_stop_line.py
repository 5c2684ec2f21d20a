"""The stop line state machine (braid_controller.history.stop_line)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scenes import Line, obs_for

from braid_controller.observation import NEGOTIATION
from braid_controller.policy import BraidController
from braid_controller.recipes import PAPER


def test_stop_line_holds_a_car_whose_options_are_both_risky_then_patience_releases_it():
    from braid_controller.history.stop_line import STOP_MARGIN, StopLine

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")

    def obs(t, speeds):
        o = obs_for(0, [50.0, 50.0], speeds, [NEGOTIATION] * 2, [north, west], ["S", "E"], [0, -1])
        o.scene.time = t
        o.scene.position = np.array([north.point_at(50.0), west.point_at(50.0)])
        o.scene.heading = np.array([math.pi / 2, math.pi])
        return o

    line = StopLine(stop_risk=0.1, stop_patience=(2.0, 2.0))
    ctl = BraidController(8.0, 0.7, recipe=replace(PAPER, filters=(line,)))
    u = ctl.decide(obs(0.0, [8.0, 8.0]))  # both 7 m from the conflict at 8 m/s
    chosen = 0 if ctl.last.choice == ctl.v_low else 1
    assert 1.0 - ctl.last.belief[chosen].sum() > 0.1  # the chosen option's collision mass
    assert u <= math.sqrt(2 * 4.5 * (57.0 - 50.0 - STOP_MARGIN)) + 1e-9
    assert ctl.decide(obs(0.1, [0.0, 0.0])) < 8.0  # standing: waits (patience 2 s)
    assert ctl.decide(obs(1.0, [0.0, 8.0])) < 8.0  # the other moves: waits
    assert ctl.decide(obs(2.5, [0.0, 0.0])) in (4.0, 8.0)  # waited 2.4 s, nobody moves: goes
    assert ctl.decide(obs(2.6, [0.0, 8.0])) in (4.0, 8.0)  # and does not stop again


def test_movers_are_the_cars_that_keep_the_junction_from_being_quiet():
    from braid_controller.history.stop_line import anyone_moving, movers
    from braid_controller.observation import EXECUTION

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")
    east = Line(2, (-60, -1.8), (1, 0), length=120, entry=57, lane="W")
    # ego v0 at its line; v1 in the box on west; v2 first on W, moving near its entry;
    # v3 behind v2 on W, moving (queued: does not count); v4 on W far back
    o = obs_for(
        0,
        [55.0, 60.0, 50.0, 40.0, 5.0],
        [0.0, 5.0, 6.0, 6.0, 8.0],
        [NEGOTIATION, EXECUTION, NEGOTIATION, NEGOTIATION, NEGOTIATION],
        [north, west, east],
        ["S", "E", "W", "W", "W"],
        [0, 1, -1, -1, -1],
    )
    assert list(movers(o)) == [1, 2] and anyone_moving(o)
    o.scene.zone = np.array([NEGOTIATION] * 5)  # v1 back before its line, first on E
    o.scene.speed = np.array([0.0, 0.0, 0.0, 6.0, 8.0])  # the first cars stand
    assert list(movers(o)) == [] and not anyone_moving(o)


def test_a_released_car_creeps_while_a_back_off_can_still_stop_it():
    from braid_controller.history.stop_line import BACK_OFF_WINDOW, StopLine

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")

    def obs(t, speeds, s_ego=50.0):
        o = obs_for(0, [s_ego, 50.0], speeds, [NEGOTIATION] * 2, [north, west], ["S", "E"], [0, -1])
        o.scene.time = t
        o.scene.position = np.array([north.point_at(s_ego), west.point_at(50.0)])
        o.scene.heading = np.array([math.pi / 2, math.pi])
        return o

    line = StopLine(stop_risk=0.1, stop_patience=(1.0, 1.0), release_speed=1.5)
    ctl = BraidController(8.0, 0.7, recipe=replace(PAPER, filters=(line,)))
    ctl.decide(obs(0.0, [8.0, 8.0]))
    assert ctl.decide(obs(0.1, [0.0, 0.0])) < 8.0  # standing at the line: waits
    assert ctl.decide(obs(1.2, [0.0, 0.0])) == 1.5  # patience out, nobody moves: creeps
    assert ctl.decide(obs(1.3, [1.5, 0.0])) == 1.5
    late = 1.2 + BACK_OFF_WINDOW + 0.1
    assert ctl.decide(obs(late, [1.5, 0.0])) in (4.0, 8.0)  # the window is over: goes
    with pytest.raises(ValueError, match="release_speed"):
        StopLine(release_speed=0.0)
