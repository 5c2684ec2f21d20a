"""People as strands of the braid inference (braid_controller.people_strands):
hypotheses read from how a person moves, walks at walking speed, and their
pair factors in a decision's belief. Pure, no SUMO. A car drives north along
x = 1.8 m; a crossing runs along x at y = 50 m (3 m wide)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import Line

from braid_controller import kernel
from braid_controller.budget import Budget
from braid_controller.config import BraidConfig
from braid_controller.crosswalks import CrossingMap, Crosswalks, People
from braid_controller.inference import infer
from braid_controller.people_strands import (
    P_CROSS_PASSING,
    P_CROSS_STANDING,
    P_CROSS_TOWARDS,
    P_STOP,
    PersonStrands,
    hypotheses_at,
    person_strands,
    walked,
)
from braid_controller.rollouts import AgentOptions

PATH = Line(0, (1.8, 0.0), (0.0, 1.0), length=100.0)
ZEBRA = CrossingMap("c", (-3.6, 50.0), (3.6, 50.0), 3.0, True)
WALKS = Crosswalks((ZEBRA,))


def _people(pos, vel) -> People:
    return People(
        np.asarray(pos, float).reshape(-1, 2), np.asarray(vel, float).reshape(-1, 2), WALKS
    )


def test_a_walk_goes_through_its_points_at_its_speed_and_on_past_the_last():
    pts = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    out = walked(pts, 1.0, np.array([0.0, 2.0, 5.0, 8.0]))
    assert np.allclose(out, [[0, 0], [2, 0], [3, 2], [3, 5]])
    assert np.allclose(walked(pts[:1], 1.3, np.arange(3.0)), 0.0)  # standing


def test_hypotheses_follow_how_a_person_moves():
    # walking along the zebra in +x: walks on to the far end, or stops
    on = hypotheses_at(np.array([-1.0, 50.2]), np.array([1.2, 0.0]), ZEBRA)
    assert [h.p for h in on] == [1.0 - P_STOP, P_STOP]
    assert on[0].points[1, 0] == pytest.approx(3.6) and on[0].speed == pytest.approx(1.2)
    # standing at the kerb: steps on (to the other end) or keeps standing
    kerb = hypotheses_at(np.array([-4.5, 50.0]), np.zeros(2), ZEBRA)
    assert [h.p for h in kerb] == [P_CROSS_STANDING, 1.0 - P_CROSS_STANDING]
    assert kerb[0].points[2, 0] == pytest.approx(3.6) and len(kerb[1].points) == 1
    # walking at the end: straight for it, or round the corner past it
    towards = hypotheses_at(np.array([-7.0, 50.0]), np.array([1.3, 0.0]), ZEBRA)
    assert towards[0].p == P_CROSS_TOWARDS
    passing = hypotheses_at(np.array([-5.0, 50.0]), np.array([0.0, 1.3]), ZEBRA)
    assert passing[0].p == P_CROSS_PASSING
    # walking away, or far: not near the crossing
    assert hypotheses_at(np.array([-5.0, 50.0]), np.array([-1.3, 0.0]), ZEBRA) is None
    assert hypotheses_at(np.array([-20.0, 50.0]), np.zeros(2), ZEBRA) is None


def test_people_are_strands_only_near_a_crossing_the_car_has_not_passed():
    times = np.arange(0.0, 6.0, 0.5)
    people = _people([[-4.5, 50.0], [-30.0, 10.0]], [[0, 0], [0, 0]])
    got = person_strands(people, PATH, 20.0, 4.7, times, 0.0)
    assert got is not None and got.sizes == (2,)  # the far person is no strand
    assert got.X.shape == (2, len(times)) and np.allclose(got.weights[0].sum(), 1.0)
    assert person_strands(people, PATH, 60.0, 4.7, times, 0.0) is None  # body past it


def _ego(s0=30.0, v=10.0):
    return AgentOptions(((PATH, 1.0),), ((0.85 * v, 0.5), (v, 0.5)), s0, v0=v)


def _standing_in_the_way(times, angle):
    """One person standing on the car's path on the zebra, sure to stay."""
    pos = np.repeat(np.array([[1.8, 50.0]]), len(times), axis=0)
    pts = pos[None]
    c, s = math.cos(angle), math.sin(angle)
    X = c * pts[..., 0] + s * pts[..., 1]
    Y = -s * pts[..., 0] + c * pts[..., 1]
    return PersonStrands(X, Y, pts[..., 0] + 1j * pts[..., 1], (1,), (np.ones(1),))


@pytest.mark.parametrize("which", ["numba", "numpy"])
def test_a_person_enters_the_belief_through_the_pair_with_the_ego(which, monkeypatch):
    monkeypatch.setattr(kernel, "compiled", lambda: which == "numba")
    cfg, budget = BraidConfig(), Budget()
    alone = infer([_ego()], 0, 0.0, config=cfg, budget=budget)
    assert alone.entropy == (0.0, 0.0) and np.all(alone.mass == 1.0)
    got = infer([_ego()], 0, 0.0, config=cfg, budget=budget, people=_standing_in_the_way)
    # two ego options against one hypothesis: two more option pairs
    assert got.rollouts == alone.rollouts + 2
    # both options drive into the person: every future collides
    assert np.all(got.mass < 0.05)
    # a person who may step onto the zebra splits the future of the car's options
    kerb = _people([[-4.5, 50.0]], [[0.0, 0.0]])
    view = lambda times, angle: person_strands(kerb, PATH, 30.0, 4.7, times, angle)  # noqa: E731
    split = infer([_ego()], 0, 0.0, config=cfg, budget=budget, people=view)
    assert split.rollouts == alone.rollouts + 4
    assert max(split.entropy) > 0.0 and np.all(split.mass <= 1.0)
