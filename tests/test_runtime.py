"""The co-simulation runtime on the paper's net, with real SUMO (short runs)."""

from __future__ import annotations

import math

import libsumo
import numpy as np
import pandas as pd
import pytest

from braid_controller.observation import ConstantSpeed
from sumo_net import build_four_way, load_junction
from sumo_net.runtime import RunConfig, SumoNative, VehicleSpec, run


def pair(ctrl_a, ctrl_b, va, vb, **kw):
    return [
        VehicleSpec("a", ("S2C", "C2N"), ctrl_a, va, **kw),
        VehicleSpec("b", ("E2C", "C2W"), ctrl_b, vb, **kw),
    ]


def test_equal_speeds_equal_distances_collide_once(paper_junction):
    r = run(paper_junction, pair(ConstantSpeed(8), ConstantSpeed(8), 8.0, 8.0))
    assert len(r.collisions) == 1 and len(r.sumo_collisions) == 1
    assert r.sumo_agrees
    c = r.collisions[0]
    assert (c.a, c.b) == ("a", "b")
    assert 6.0 < c.time < 7.5  # the fronts reach the box after 50 m / 8 m/s = 6.25 s
    assert abs(c.x) < 3.6 and abs(c.y) < 3.6  # inside the junction box
    assert not r.timeout
    assert r.arrival_time == {"a": pytest.approx(13.4), "b": pytest.approx(13.4)}
    assert r.max_time_to_destination == pytest.approx(13.4)  # 107.2 m at 8 m/s


def test_speeds_that_clear_do_not_collide(paper_junction):
    r = run(paper_junction, pair(ConstantSpeed(10), ConstantSpeed(6), 10.0, 6.0))
    assert r.collisions == [] and r.sumo_collisions == [] and r.sumo_agrees
    assert r.max_time_to_destination == pytest.approx(107.2 / 6, abs=0.11)


def test_trajectory_table(paper_junction):
    r = run(paper_junction, pair(ConstantSpeed(9), ConstantSpeed(5), 9.0, 5.0))
    t = r.trajectories
    assert list(t.columns) == [
        "time",
        "vehicle",
        "x",
        "y",
        "heading",
        "speed",
        "s",
        "zone",
        "command",
    ]
    a = t[t.vehicle == "a"]
    assert a.time.iloc[0] == 0.0 and a.s.iloc[0] == pytest.approx(0.0)
    assert np.allclose(np.diff(a.s), 0.9)  # exact speed commands: 9 m/s * 0.1 s
    assert set(a.zone) == {0, 1}
    assert a[a.s >= 50.0].zone.eq(1).all() and a[a.s < 50.0].zone.eq(0).all()
    assert np.allclose(a.heading, np.pi / 2)


@pytest.mark.parametrize("jtype", ["allway_stop", "priority"])
@pytest.mark.parametrize("va, vb", [(8.0, 8.0), (10.0, 7.0)])
def test_sumo_native_never_collides(tmp_path_factory, jtype, va, vb):
    j = load_junction(build_four_way(junction_type=jtype))
    r = run(j, pair(SumoNative(va), SumoNative(vb), va, vb))
    assert r.collisions == [] and r.sumo_collisions == []
    assert not r.timeout and len(r.arrival_time) == 2


def test_same_seed_same_result(paper_junction):
    specs = pair(ConstantSpeed(7), ConstantSpeed(7.5), 7.0, 7.5)
    r1, r2 = run(paper_junction, specs), run(paper_junction, specs)
    pd.testing.assert_frame_equal(r1.trajectories, r2.trajectories)
    assert r1 == r2


class Boom:
    name = "boom"
    sees_true_paths = False

    def decide(self, obs):
        if obs.time > 1.0:
            raise RuntimeError("controller failure")
        return 8.0


def test_raising_controller_leaves_no_sumo(paper_junction):
    with pytest.raises(RuntimeError, match="controller failure"):
        run(paper_junction, pair(Boom(), ConstantSpeed(8), 8.0, 8.0))
    assert not libsumo.simulation.isLoaded()
    r = run(paper_junction, pair(ConstantSpeed(8), ConstantSpeed(6), 8.0, 6.0))  # usable again
    assert not r.timeout


class Bad:
    name = "bad"
    sees_true_paths = False

    def __init__(self, value):
        self.value = value

    def decide(self, obs):
        return self.value if obs.time > 0.5 else 8.0


@pytest.mark.parametrize("value", [math.nan, -1.0, 1e6, "fast"])
def test_bad_controller_output_is_a_fault_and_speed_is_held(paper_junction, value):
    r = run(paper_junction, pair(Bad(value), ConstantSpeed(5), 8.0, 5.0))
    assert r.faults and r.faults[0]["vehicle"] == "a"
    a = r.trajectories[r.trajectories.vehicle == "a"]
    assert np.allclose(a.speed, 8.0)
    assert not libsumo.simulation.isLoaded()


@pytest.mark.parametrize(
    "spec, fragment",
    [
        (VehicleSpec("a", ("S2C", "C2X"), ConstantSpeed(5), 5.0), "no movement S2C->C2X"),
        (VehicleSpec("a", ("S2C", "C2N"), ConstantSpeed(5), 5.0, depart_pos=60.0), "depart_pos"),
        (VehicleSpec("a", ("S2C", "C2N"), ConstantSpeed(5), 30.0), "above the speed limit"),
        (VehicleSpec("a", ("S2C", "C2N"), ConstantSpeed(5), -2.0), "depart_speed"),
        (VehicleSpec("a", ("S2C", "C2N"), None, 5.0), "controller"),
    ],
)
def test_bad_vehicle_specs(paper_junction, spec, fragment):
    with pytest.raises(ValueError, match=fragment):
        run(paper_junction, [spec])
    assert not libsumo.simulation.isLoaded()


def test_late_departure_and_timeout(paper_junction):
    specs = [
        VehicleSpec("a", ("S2C", "C2N"), ConstantSpeed(8), 8.0),
        VehicleSpec("late", ("W2C", "C2E"), ConstantSpeed(2), 2.0, depart=1.0),
    ]
    r = run(paper_junction, specs, RunConfig(time_limit=5.0))
    assert r.depart_time == {"a": 0.0, "late": pytest.approx(1.0)}
    assert r.timeout and "late" not in r.arrival_time
    assert math.isnan(r.max_time_to_destination)
    assert r.end_time == pytest.approx(5.0)


def test_observation_reveals_paths_only_in_execution(paper_junction):
    seen = []

    class Spy:
        name = "spy"
        sees_true_paths = False

        def decide(self, obs):
            seen.append(
                (
                    obs.time,
                    obs.zone.copy(),
                    obs.known_movement.copy(),
                    obs.own_movement,
                    obs.true_movement,
                )
            )
            return 9.0

    run(paper_junction, pair(Spy(), ConstantSpeed(4), 9.0, 4.0), RunConfig(time_limit=8.0))
    first = seen[0]
    assert first[2].tolist() == [-1, -1] and first[4] is None
    assert paper_junction.movements[first[3]].id == "S2C_0>C2N_0"
    in_exec = [k for k in seen if k[1][0] == 1]
    assert in_exec and all(k[2][0] == k[3] for k in in_exec)
    assert all(k[2][1] == -1 for k in seen if k[1][1] == 0)


def test_sumo_driven_traffic_from_a_route_file(paper_junction, tmp_path):
    """The general case: a user's route file adds SUMO-driven cars; a factory
    gives controllers by vehicle type; the loop needs no other change."""
    from sumo_net.session import SessionOptions

    routes = tmp_path / "bg.rou.xml"
    routes.write_text(
        '<routes><vType id="bg" length="4.5" width="1.8"/>'
        '<route id="we" edges="W2C C2E"/>'
        '<vehicle id="bg0" type="bg" route="we" depart="0.5" departSpeed="5"/>'
        '<vehicle id="ctl0" type="bg" route="we" depart="3" departSpeed="5"/></routes>'
    )
    made = []

    def factory(vid, type_id, desired_speed):
        if vid.startswith("ctl"):
            made.append(vid)
            return ConstantSpeed(6.0)
        return None  # stays SUMO-driven

    cfg = RunConfig(time_limit=40.0, options=SessionOptions(extra_args=["-r", str(routes)]))
    r = run(
        paper_junction,
        [VehicleSpec("a", ("S2C", "C2N"), ConstantSpeed(9), 9.0)],
        cfg,
        controller_factory=factory,
    )
    assert made == ["ctl0"]
    assert set(r.arrival_time) == {"a", "bg0", "ctl0"} and not r.timeout
    ctl = r.trajectories[r.trajectories.vehicle == "ctl0"]
    assert np.allclose(ctl.speed.iloc[2:], 6.0)  # its controller drives it
    assert (r.trajectories[r.trajectories.vehicle == "bg0"].s.notna()).all()


def test_a_controller_that_senses_its_leader_reads_the_car_ahead_on_its_route(paper_junction):
    """``senses_leader``: the observation carries the gap (front bumper to the
    leader's rear, m) and the speed of the car ahead on the route; others get
    None."""
    seen = []

    class Follower:
        name = "follower"
        sees_true_paths = False
        senses_leader = True

        def decide(self, obs):
            seen.append((obs.time, obs.ahead, float(obs.s[obs.ego]), float(obs.s[1 - obs.ego])))
            return 5.0

    blind = []

    class Blind(ConstantSpeed):
        def decide(self, obs):
            blind.append(obs.ahead)
            return super().decide(obs)

    specs = [
        VehicleSpec("lead", ("S2C", "C2N"), Blind(4.0), 4.0),
        VehicleSpec("f", ("S2C", "C2N"), Follower(), 5.0, depart=2.0),
    ]
    run(paper_junction, specs, RunConfig(time_limit=6.0))
    assert seen and all(b is None for b in blind)
    t, ahead, s_f, s_lead = seen[-1]
    assert ahead is not None
    gap, v = ahead
    assert v == pytest.approx(4.0)
    assert gap == pytest.approx(s_lead - s_f - 4.7, abs=0.05)  # the paper's 4.7 m car


def test_a_car_stuck_past_sumos_time_to_teleport_is_counted_as_a_teleport(paper_junction):
    # a car that stands at its line (commanded 0 m/s) with a car queued behind it
    # is what SUMO teleports once it has waited time-to-teleport: the run keeps the
    # teleport (a jam it did not resolve) instead of counting the car as arrived
    from sumo_net.session import SessionOptions

    specs = [
        VehicleSpec("stuck", ("S2C", "C2N"), ConstantSpeed(0), 0.0, depart_pos=45.0),
        VehicleSpec("behind", ("S2C", "C2N"), ConstantSpeed(8), 8.0, depart_pos=5.0),
    ]
    opts = SessionOptions(extra_args=["--time-to-teleport", "3"])
    r = run(paper_junction, specs, RunConfig(time_limit=20.0, options=opts))
    assert [v for _, v in r.teleports][:1] == ["stuck"]
    t, _ = r.teleports[0]
    assert 3.0 <= t <= 6.0  # it stood from the start, so after about 3 s of waiting
    calm = run(paper_junction, specs[1:], RunConfig(time_limit=20.0, options=opts))
    assert calm.teleports == []



def test_a_car_on_the_left_lane_of_two_is_on_that_lanes_path(tmp_path_factory, tmp_path):
    """A route names edges, not lanes: on an approach of two lanes a car that
    departs on the left one decides on the left lane's movement, and the others
    see it there once it is in the box (taken for the rightmost lane's, the
    others saw it on a path 3.6 m beside the one it drove, and hit it)."""
    from sumo_net.session import SessionOptions

    j = load_junction(build_four_way(tmp_path_factory.mktemp("two"), lanes=2))
    routes = tmp_path / "left.rou.xml"
    routes.write_text(
        '<routes><vType id="car" length="4.7" width="1.8"/>'
        '<route id="sn" edges="S2C C2N"/>'
        '<vehicle id="left" type="car" route="sn" depart="0" departLane="1" '
        'arrivalLane="1" departSpeed="8"/></routes>'
    )
    seen = []

    class Spy(ConstantSpeed):
        def decide(self, obs):
            known = dict(zip(obs.ids, obs.known_movement.tolist(), strict=True))
            seen.append((obs.ego_id, obs.own_movement, known.get("left", -1)))
            return super().decide(obs)

    def factory(vid, type_id, desired_speed):
        return Spy(8.0) if vid == "left" else None

    cfg = RunConfig(time_limit=30.0, options=SessionOptions(extra_args=["-r", str(routes)]))
    r = run(j, [VehicleSpec("a", ("E2C", "C2W"), Spy(3.0), 3.0)], cfg, controller_factory=factory)
    assert "left" in r.arrival_time
    left_lane = j.movement("S2C", "C2N", lane=1).index
    own = [m for ego, m, _ in seen if ego == "left"]
    assert own and set(own) == {left_lane}
    shown = [k for ego, _, k in seen if ego == "a" and k >= 0]  # "left" in the box
    assert shown and set(shown) == {left_lane}
