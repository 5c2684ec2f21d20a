"""The monitors every run keeps (sumo_net.monitors): each fires on a crafted
case and stays silent on a clean run."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import LineString

from braid_controller.geometry import Polyline
from sumo_net.monitors import Monitors, MonitorSettings, monitor_measures
from sumo_net.runtime import RunConfig, VehicleSpec, run


class _Path:
    """A movement as the lock detector reads it."""

    def __init__(self, a, b, junction="J"):
        self.polyline = Polyline(np.array([a, b], dtype=float))
        self.junction = junction


def _monitors(**kw) -> Monitors:
    return Monitors(0.1, MonitorSettings(**kw), lambda lane: 10.0)


def test_standing_and_speeding_are_counted_per_vehicle_and_kind():
    mon = _monitors(starved_after=2.0)
    ids = ("a", "b")
    for i in range(40):  # 4 s: a stands throughout, b drives 11 m/s on a 10 m/s lane
        mon.step(i * 0.1, ids, np.array([0.0, 11.0]), ["e1_0", "e2_0"], np.array([True, False]))
    m = monitor_measures(mon.finish(4.0))
    assert m["stand_max_s"] == pytest.approx(4.0) and m["starved"] and m["starved_vehicles"] == 1
    assert m["stand_max_s.e1"] == pytest.approx(4.0)
    inside = _monitors()
    for i in range(3):  # a car standing on an internal lane counts at the junction's box
        inside.step(i * 0.1, ("c",), np.zeros(1), [":J_12_0"], np.array([True]))
    assert monitor_measures(inside.finish(0.3))["stand_max_s.:J"] == pytest.approx(0.3)
    assert m["speeding_share_braid"] == 0.0 and m["speeding_vehicles_braid"] == 0
    assert m["speeding_share_sumo"] == 1.0 and m["speeding_worst_sumo_mps"] == pytest.approx(1.0)
    # 0.5 m/s over is within the tolerance
    quiet = _monitors()
    quiet.step(0.0, ("a",), np.array([10.5]), ["e1_0"], np.array([True]))
    assert monitor_measures(quiet.finish(0.1))["speeding_share_braid"] == 0.0


def test_a_lock_is_two_standing_cars_each_with_its_front_on_the_others_path():
    north = _Path((0.0, -50.0), (0.0, 50.0))  # s = 50 at the crossing
    west = _Path((50.0, 0.0), (-50.0, 0.0))
    fronts = np.array([[0.0, -1.0], [1.0, 0.0]])  # each 1 m short of the crossing
    s = np.array([49.0, 49.0])
    mon = _monitors(lock_after=2.0)
    found_at = None
    for i in range(60):
        t = i * 0.1
        mon.step(t, ("a", "b"), np.zeros(2), ["x_0", "y_0"], np.ones(2, bool))
        if mon.due_for_locks(t):
            mon.locks(t, ("a", "b"), fronts, [north, west], s)
            if mon.log.locks and found_at is None:
                found_at = t
    log = mon.finish(6.0)
    (lock,) = log.locks
    assert lock["vehicles"] == ["a", "b"] and lock["junction"] == "J" and lock["unresolved"]
    assert found_at is not None and 2.0 <= found_at <= 3.0 + 1e-9  # within lock_after + 1 s
    # one front on the other's path is a wait, not a lock
    mon = _monitors(lock_after=0.0)
    mon.step(0.0, ("a", "b"), np.zeros(2), ["x_0", "y_0"], np.ones(2, bool))
    mon.step(0.1, ("a", "b"), np.zeros(2), ["x_0", "y_0"], np.ones(2, bool))
    assert mon.due_for_locks(0.1)
    mon.locks(0.1, ("a", "b"), np.array([[0.0, -8.0], [1.0, 0.0]]), [north, west], s - [7, 0])
    assert monitor_measures(mon.finish(0.2))["locks"] == 0


def test_settings_are_checked():
    with pytest.raises(ValueError, match="lock_after"):
        MonitorSettings(lock_after=-1.0)


class _StopAt:
    """Drives at 8 m/s and stops with its front at arc length ``stop`` (m)."""

    name = "stop-at"
    sees_true_paths = False

    def __init__(self, stop: float) -> None:
        self.stop = stop

    def decide(self, obs) -> float:
        return float(min(8.0, max(0.0, (self.stop - float(obs.s[obs.ego])) / 0.2)))


def _crossing_s(j, a: str, b: str) -> float:
    ma, mb = j.movement(*a.split(">")), j.movement(*b.split(">"))
    p = LineString(ma.polyline.points).intersection(LineString(mb.polyline.points))
    return float(ma.polyline.project(np.array([p.x, p.y])))


def test_a_run_reports_a_lock_and_a_starved_car_as_they_happen(paper_junction, caplog):
    j = paper_junction
    sa, sb = _crossing_s(j, "S2C>C2N", "E2C>C2W"), _crossing_s(j, "E2C>C2W", "S2C>C2N")
    cars = [
        VehicleSpec("a", ("S2C", "C2N"), _StopAt(sa - 1.0), 8.0),
        VehicleSpec("b", ("E2C", "C2W"), _StopAt(sb - 1.0), 8.0),
    ]
    cfg = RunConfig(time_limit=20.0, monitors=MonitorSettings(starved_after=8.0, lock_after=3.0))
    with caplog.at_level("WARNING", logger="sumo_net.monitors"):
        r = run(j, cars, cfg)
    assert r.collisions == [] and r.timeout
    m = monitor_measures(r.monitors)
    assert m["locks"] == 1 and m["starved"] and m["starved_vehicles"] == 2
    assert m["lock_report_delay_max_s"] <= 3.0 + 1.0 + 1e-9
    assert "lock at junction" in caplog.text and "starved" in caplog.text


def test_a_clean_run_reports_nothing(paper_junction):
    from braid_controller.catalogue import make_controller

    cars = [
        VehicleSpec("a", ("S2C", "C2N"), make_controller("braid", 8.0, 0.7), 8.0),
        VehicleSpec("b", ("E2C", "C2W"), make_controller("braid", 8.0, 0.7), 8.0),
    ]
    m = monitor_measures(run(paper_junction, cars).monitors)
    assert m["locks"] == 0 and not m["starved"] and m["unobserved"] == m["unlocated"] == 0
    assert m["speeding_share_braid"] == 0.0 and m["speeding_vehicles_braid"] == 0


def test_cars_unseen_in_a_box_are_counted_once_per_junction_and_kind(caplog):
    """The unseen-car monitor's bookkeeping (the loop calls it for a car in a
    box whose scene misses it or cannot place it: in the town, cars making a
    U-turn, which no movement models; EXPERIMENTS.md, "braid-2")."""
    mon = _monitors()
    with caplog.at_level("WARNING", logger="sumo_net.monitors"):
        for t in (1.0, 1.1, 1.2):  # the same car, three steps: one event
            mon.unseen(t, "u", "J", "unlocated")
        mon.unseen(1.3, "u", "K", "unlocated")  # another junction: another event
        mon.unseen(2.0, "w", "J", "unobserved")
    m = monitor_measures(mon.finish(3.0), per_edge=False)
    assert m["unlocated"] == 2 and m["unobserved"] == 1
    assert sum("unlocated there" in r.getMessage() for r in caplog.records) == 2
