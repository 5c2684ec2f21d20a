"""The safe following speed (braid_controller.following)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import Line, obs_for

from braid_controller.catalogue import make_controller
from braid_controller.observation import NEGOTIATION


def test_follow_speed_caps_the_command_behind_a_car_ahead():
    from braid_controller.following import FOLLOW_DECEL, follow_speed
    from braid_controller.rollouts import FOLLOW_GAP

    lane = Line(0, (0, -60), (0, 1), length=120, entry=57, lane="S")
    cross = Line(1, (60, 0), (-1, 0), length=120, entry=57, lane="E")

    def obs(gap_front: float, v_lead: float):
        o = obs_for(
            0,
            [20.0, 20.0 + gap_front, 10.0],
            [8, v_lead, 8],
            [NEGOTIATION] * 3,
            [lane, cross],
            ["S", "S", "E"],
            [0, 0, -1],
        )
        o.scene.position = np.array(
            [lane.point_at(20.0), lane.point_at(20.0 + gap_front), cross.point_at(10.0)]
        )
        o.scene.heading = np.array([math.pi / 2, math.pi / 2, math.pi])
        return o

    stopped = obs(6.0, 0.0)  # 6 m front to front: 1.3 m to its rear, inside the margin
    assert follow_speed(stopped, 4.7) == 0.0
    far = obs(30.0, 5.0)
    room = 30.0 - 4.7 - FOLLOW_GAP - 5.0 * 0.1
    assert follow_speed(far, 4.7) == pytest.approx(math.sqrt(25.0 + 2 * FOLLOW_DECEL * room))
    c6 = make_controller("C6", 8.0, 0.7)
    assert c6.decide(stopped) == 0.0  # whatever it chose, never above the follow speed
    assert c6.decide(far) <= follow_speed(far, 4.7) + 1e-12
    c2 = make_controller("C2", 8.0, 0.7)
    assert c2.decide(stopped) in (4.0, 8.0)  # the paper's method has no such layer
    crossing = obs(6.0, 0.0)
    crossing.scene.heading = np.array([math.pi / 2, 0.0, math.pi])  # it crosses the path
    crossing.scene.work = None  # a scene changed in place is another step's
    # an obstacle on the path ahead all the same, moving at 0 m/s along the path
    assert follow_speed(crossing, 4.7) == pytest.approx(math.sqrt(2 * FOLLOW_DECEL * 3.5))
    # its front has left the path (3 m to the east) but its rear still blocks it
    crossing.scene.position[1] = lane.point_at(26.0) + np.array([3.0, 0.0])
    crossing.scene.work = None  # a scene changed in place is another step's
    assert follow_speed(crossing, 4.7) == pytest.approx(math.sqrt(2 * FOLLOW_DECEL * 3.5))
    crossing.scene.position[1] = lane.point_at(26.0) + np.array([7.0, 0.0])  # cleared
    crossing.scene.work = None  # a scene changed in place is another step's
    assert math.isinf(follow_speed(crossing, 4.7))
    assert math.isinf(
        follow_speed(
            obs_for(0, [20.0, 10.0], [8, 8], [NEGOTIATION] * 2, [lane, cross], ["S", "E"], [0, -1]),
            4.7,
        )
    )


def test_a_body_past_the_paths_end_on_its_line_is_still_ahead():
    """On a network a junction's exit lane can be a few metres long: the car to
    stop behind is on the next road, past the end of the ego's path, on the
    path's last direction extended (as the rollouts drive on)."""
    from braid_controller.following import FOLLOW_DECEL, follow_speed
    from braid_controller.rollouts import FOLLOW_GAP

    lane = Line(0, (0, -60), (0, 1), length=70, entry=57, lane="S")  # ends at y = 10
    o = obs_for(0, [60.0, 0.0], [8, 0], [NEGOTIATION] * 2, [lane], ["S", ""], [0, -1])
    o.scene.position = np.array([lane.point_at(60.0), [0.0, 16.0]])  # 6 m past the end
    o.scene.heading = np.array([math.pi / 2, math.pi / 2])
    o.scene.s = np.array([60.0, np.nan])  # no movement at this junction
    room = (76.0 - 4.7 - 60.0) - FOLLOW_GAP
    assert follow_speed(o, 4.7) == pytest.approx(math.sqrt(2 * FOLLOW_DECEL * room))
    o.scene.position[1] = [3.0, 16.0]  # beside the extended line, 3 m off: not ahead
    o.scene.work = None  # a scene changed in place is another step's
    assert math.isinf(follow_speed(o, 4.7))
