"""Delay of every vehicle due in the window, per approach, saturation
(sumo_net.study.delays), checked against SUMO's own statistics."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from sumo_net.demand import draw_flow, write_routes
from sumo_net.runtime import RunConfig, run
from sumo_net.session import SessionOptions
from sumo_net.study.delays import backlog_growth, delay_measures, is_saturated
from sumo_net.study.experiment import experiment_junction, flows_of, run_experiment
from sumo_net.study.measures import RunRecord, measures, read_tripinfo
from sumo_net.study.scenario import load_scenario
from sumo_net.study.window import Window

ROOT = Path(__file__).resolve().parents[1]
SATURATED = ROOT / "scenarios" / "demand" / "saturated_700.toml"


def _trips(due, arrival, delay, status=None, approach="E"):
    n = len(due)
    return pd.DataFrame(
        {
            "vehicle": [f"v{i}" for i in range(n)],
            "approach": approach,
            "status": status or ["arrived"] * n,
            "due": due,
            "arrival": arrival,
            "time_loss": delay,
            "wait": [0.0] * n,
            "delay": delay,
        }
    )


def test_a_growing_backlog_is_saturation_and_a_steady_one_is_not():
    w = Window(0.0, 300.0)
    due = [float(t) for t in range(0, 300, 2)]  # one vehicle due every 2 s
    steady = _trips(due, [t + 20.0 for t in due], [5.0] * len(due))
    growth, mean = backlog_growth(steady, w)
    assert abs(growth) < 2.0 and not is_saturated(growth, mean)
    # served at half the rate: the backlog grows by about 75 vehicles in 300 s
    served = [t + 20.0 + t for t in due]
    jam = _trips(due, [a if a <= 300 else math.inf for a in served], [5.0] * len(due))
    growth, mean = backlog_growth(jam, w)
    assert 60 < growth < 90 and is_saturated(growth, mean)
    m = delay_measures(jam, w)
    assert m["saturated"] and m["los_control"] == "F"  # F whatever the delay (5 s)
    assert delay_measures(steady, w)["los_control"] == "A"


def test_delay_covers_every_vehicle_due_in_the_window_and_p95_the_same_ones():
    w = Window(100.0, 200.0)
    trips = _trips(
        [50.0, 120.0, 150.0, 190.0],
        [130.0, 160.0, math.inf, math.inf],
        [3.0, 7.0, 40.0, 10.0],
        status=["arrived", "arrived", "in_network", "waiting"],
    )
    m = delay_measures(trips, w)
    assert m["vehicles_due"] == 3 and m["vehicles_due_unfinished"] == 2  # due at 50: not
    assert m["control_delay_mean_s"] == pytest.approx((7.0 + 40.0 + 10.0) / 3)
    assert m["control_delay_p95_s"] <= 40.0


@pytest.mark.slow
def test_our_delay_of_the_arrived_equals_sumos_statistics(tmp_path):
    """Our mean delay (SUMO's timeLoss) and wait to enter over the vehicles
    that arrived equal SUMO's own trip statistics (--statistic-output), and the
    trips we count to the end are SUMO's running and waiting vehicles."""
    sc = load_scenario(SATURATED)
    exp = sc.experiment(0)
    exp = replace(exp, setup=replace(exp.setup, warmup=0.0, duration=150.0))
    j = experiment_junction(exp, "SUMO-priority")
    ours = [v for f in flows_of(exp.setup, j) for v in draw_flow(f, exp.seed)]
    routes = write_routes(tmp_path / "flows.rou.xml", ours)
    stats = tmp_path / "stats.xml"
    opts = SessionOptions(
        seed=exp.seed,
        out_dir=tmp_path,
        tripinfo_output=True,
        insertion_checks=True,
        route_files=[routes],
        extra_args=["--statistic-output", str(stats)],
    )
    res = run(j, [], RunConfig(time_limit=150.0, options=opts, end_time=150.0))
    tripinfo = read_tripinfo(tmp_path / "tripinfo.xml")
    window = Window(0.0, res.end_time)
    rec = RunRecord(
        result=res,
        junction=j,
        window=window,
        tripinfo=tripinfo,
        ssm=None,
        drivers={},
        demand_veh_h=0.0,
        approaches=4,
    )
    m = measures(rec)
    trip = ET.parse(stats).getroot().find("vehicleTripStatistics")
    assert int(trip.get("count")) == m["vehicles_arrived"] > 50
    assert m["delay_mean_s"] == pytest.approx(float(trip.get("timeLoss")), abs=0.006)
    assert m["depart_delay_mean_s"] == pytest.approx(float(trip.get("departDelay")), abs=0.006)
    # the trips counted to the end are the ones SUMO has running and waiting
    vehicles = ET.parse(stats).getroot().find("vehicles")
    assert len(res.unfinished) == int(vehicles.get("running")) > 0
    assert len(res.waiting) == int(vehicles.get("waiting")) > 0  # the east approach jammed
    end = res.end_time + 0.1  # SUMO's clock after the last step
    for due, wait, _ in res.waiting.values():
        assert wait == pytest.approx(end - due, abs=1e-6)


@pytest.mark.slow
def test_a_jammed_approach_shows_in_the_control_delay_los_and_flag():
    """The published saturation layout under SUMO-priority: the east approach
    jams and cars queue back off the network; delay of the arrived alone says
    LOS A, the control delay of every car due says otherwise."""
    sc = load_scenario(SATURATED)
    exp = sc.experiment(0)
    exp = replace(exp, setup=replace(exp.setup, warmup=50.0, duration=200.0))
    out = run_experiment(exp, "SUMO-priority")
    m = out.measures
    assert not out.failed
    assert m["waiting_to_enter_end"] > 10 and m["saturated"]
    assert m["approach.E2C.saturated"] and m["approach.E2C.los_control"] in ("E", "F")
    assert m["los_control_worst"] in ("E", "F") and m["worst_approach"] == "E2C"
    assert m["control_delay_mean_s"] > 3 * m["delay_mean_s"]
    # the cars still waiting are in the control delay: at least their wait each
    assert m["vehicles_due_unfinished"] >= m["waiting_to_enter_end"]
    assert not m["approach.N2C.saturated"] and m["approach.N2C.los_control"] == "A"


def test_delay_per_movement_class_covers_the_vehicles_of_each_class():
    from sumo_net.study.delays import turn_measures

    w = Window(0.0, 100.0)
    trips = _trips([10.0, 20.0, 30.0, 40.0], [50.0, 60.0, 70.0, 80.0], [2.0, 4.0, 30.0, 0.0])
    trips["turn"] = ["straight", "straight", "left", ""]
    m = turn_measures(trips, w)
    assert m["turn.straight.vehicles_due"] == 2 and m["turn.straight.control_delay_mean_s"] == 3.0
    assert m["turn.left.control_delay_mean_s"] == 30.0 and m["turn.left.los_control"] == "D"
    assert "turn.right.vehicles_due" not in m  # no right turner due: no columns
