"""Footprint overlap test (pure numpy, no SUMO)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from sumo_net.collisions import CollisionLog, footprints, overlapping_pairs

L, W = 4.7, 1.7


def _call(front, heading):
    n = len(front)
    return overlapping_pairs(
        np.asarray(front, float), np.asarray(heading, float), np.full(n, L), np.full(n, W)
    )


def test_footprint_is_behind_the_front_bumper():
    c = footprints(np.array([[0.0, 0.0]]), np.array([np.pi / 2]), np.array([L]), np.array([W]))
    poly = Polygon(c[0])
    assert abs(poly.area - L * W) < 1e-9
    minx, miny, maxx, maxy = poly.bounds
    assert np.allclose([minx, miny, maxx, maxy], [-W / 2, -L, W / 2, 0.0])


def test_crossing_cars_overlap_and_far_cars_do_not():
    i, j = _call([[1.8, 1.5], [-1.5, 1.8]], [np.pi / 2, np.pi])
    assert list(zip(i.tolist(), j.tolist(), strict=True)) == [(0, 1)]
    i, _ = _call([[1.8, 0.7], [-0.7, 1.8]], [np.pi / 2, np.pi])
    assert len(i) == 0
    # a follower exactly touching the leader's rear is not a collision
    i, _ = _call([[0.0, 0.0], [0.0, -L]], [np.pi / 2, np.pi / 2])
    assert len(i) == 0
    i, _ = _call([[0.0, 0.0], [0.0, -L + 0.01]], [np.pi / 2, np.pi / 2])
    assert len(i) == 1


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-8, 8), st.floats(-8, 8), st.floats(-np.pi, np.pi)),
        min_size=2,
        max_size=8,
    )
)
@pytest.mark.slow
def test_agrees_with_shapely(cars):
    front = np.array([c[:2] for c in cars])
    heading = np.array([c[2] for c in cars])
    corners = footprints(front, heading, np.full(len(cars), L), np.full(len(cars), W))
    polys = [Polygon(c) for c in corners]
    i, j = _call(front, heading)
    got = set(zip(i.tolist(), j.tolist(), strict=True))
    for a in range(len(cars)):
        for b in range(a + 1, len(cars)):
            inter = polys[a].intersection(polys[b]).area
            if inter > 1e-6:
                assert (a, b) in got
            elif polys[a].distance(polys[b]) > 1e-6:
                assert (a, b) not in got


def test_a_collision_is_logged_once_when_it_happens(caplog):
    log = CollisionLog()
    pos = np.array([[0.0, 0.0], [1.0, 0.0]])
    with caplog.at_level("INFO", logger="sumo_net.collisions"):
        for t in (20.0, 20.1):  # the overlap lasts two steps: one collision, one warning
            log.add_overlaps(
                np.array([0]), np.array([1]), ["b", "a"], pos, t, lambda i, j: "junction"
            )
            log.add_sumo([("b", "a")], ["b", "a"], pos, t, lambda i, j: "junction")
    assert len(log.ours) == len(log.sumo) == 1
    assert caplog.text.count("t = 20.0 s: a and b collided (junction)") == 1
    assert caplog.text.count("SUMO reports a and b colliding") == 1
