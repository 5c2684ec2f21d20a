"""Real traffic in scenario files: demand flows, a user's own SUMO files, mixed
traffic, real networks done right, the measures, and bad input (real SUMO, short
runs)."""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sumo_net import load_junction
from sumo_net.session import merge_options
from sumo_net.study import cli
from sumo_net.study.networks import check_network
from sumo_net.study.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]

FLOWS = """
name = "flows"
[network]
kind = "four_way"
[[flows]]
id = "S"
from = "S2C"
turns = { straight = 0.6, left = 0.2, right = 0.2 }
rate = 600.0
speed = [7.0, 10.0]
[[flows]]
id = "E"
from = "E2C"
turns = { straight = 0.6, left = 0.2, right = 0.2 }
rate = 600.0
[controller]
condition = "C1"
[run]
seed = 3
warmup = 10.0
duration = 50.0
"""


def _scenario(tmp_path: Path, text: str, name: str = "sc.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _run(args: list[str]) -> int:
    return cli.main(args)


@pytest.mark.slow
@pytest.mark.parametrize(
    "condition", ["C1", "SUMO-priority", "SUMO-right_before_left", "SUMO-allway_stop"]
)
def test_flows_insert_without_insertion_collisions(tmp_path, condition):
    sc = _scenario(tmp_path, FLOWS)
    out = tmp_path / "out"
    assert _run(["run", str(sc), "--condition", condition, "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    assert m["collisions_per_1000.insertion"] == 0 and m["sumo_collisions_per_1000.insertion"] == 0
    assert m["vehicles_entered"] > 5 and m["demand_veh_h"] == pytest.approx(1200)
    assert m["window_start_s"] == 10 and m["window_end_s"] == 60
    trips = pd.read_csv(out / "tripinfo.csv")
    assert set(trips.controller) == (
        {"braid:C1"} if condition == "C1" else {f"sumo:{condition[5:]}"}
    )
    if condition.startswith("SUMO"):
        assert m["collisions_per_1000.junction"] == 0 and m["braid_vehicles"] == 0
        assert m["los"] in "ABCDEF" and m["throughput_veh_h"] > 0


def test_flows_are_reproducible_and_follow_the_shares(tmp_path, paper_junction):
    from sumo_net.demand import Flow, draw_flow, flow_movements

    moves = flow_movements(
        paper_junction, "S2C", None, [("straight", 6), ("left", 2), ("right", 2)]
    )
    assert sorted(m.turn for m, _ in moves) == ["left", "right", "straight"]
    assert dict((m.turn, p) for m, p in moves)["straight"] == pytest.approx(0.6)
    f = Flow("S", moves, rate=3600.0, begin=0.0, end=1000.0)
    a, b = draw_flow(f, 7), draw_flow(f, 7)
    assert [(v.depart, v.movement.id) for v in a] == [(v.depart, v.movement.id) for v in b]
    assert 900 < len(a) < 1100  # Poisson, 1 veh/s for 1000 s
    share = sum(v.movement.turn == "straight" for v in a) / len(a)
    assert 0.55 < share < 0.65
    u = draw_flow(Flow("S", moves, 360.0, 0.0, 100.0, arrivals="uniform"), 1)
    gaps = {round(y.depart - x.depart, 6) for x, y in zip(u, u[1:], strict=False)}
    assert gaps == {10.0} and len(u) == 10


@pytest.mark.slow
def test_penetration_share_mixes_braid_and_sumo_vehicles(tmp_path):
    text = FLOWS.replace('condition = "C1"', 'condition = "C1"\nshare = 0.5')
    out = tmp_path / "out"
    assert _run(["run", str(_scenario(tmp_path, text)), "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    assert m["braid_vehicles"] > 0 and m["sumo_vehicles"] > 0


@pytest.mark.slow
def test_a_users_route_file_with_its_own_car_type(tmp_path):
    (tmp_path / "mine.rou.xml").write_text(
        '<routes><vType id="car" length="4.5" width="1.8"/>'
        '<route id="we" edges="W2C C2E"/>'
        '<flow id="bg" type="car" route="we" begin="0" end="40" period="5" departSpeed="max"/>'
        "</routes>"
    )
    text = """
name = "mine"
[network]
kind = "four_way"
routes = ["mine.rou.xml"]
[controller]
condition = "C1"
vtypes = ["car"]
[run]
duration = 40.0
"""
    out = tmp_path / "out"
    assert _run(["run", str(_scenario(tmp_path, text)), "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    assert m["braid_vehicles"] == 8  # its "car" vType is the one the controller drives


def test_rilsa1_has_exactly_its_twelve_vehicle_movements():
    import sumo

    net = Path(sumo.__file__).parent / "tools/sumolib/scenario/scenarios/RiLSA1/rilsa1.net.xml"
    if not net.is_file():
        pytest.skip("eclipse-sumo does not ship RiLSA1")
    j = load_junction(net, "0")
    assert len(j.movements) == 12
    assert len({(m.from_edge, m.to_edge) for m in j.movements}) == 12
    assert not any(m.from_lane.startswith(":") or m.to_lane.startswith(":") for m in j.movements)
    assert j.signalized and sorted(j.approach_edges) == ["em", "nm", "sm", "wm"]


@pytest.mark.slow
def test_hiking_every_car_on_a_lane_that_allows_it(tmp_path):
    """SUMO's hiking example has sidewalks and bike lanes on every edge: cars
    are inserted on (and keep to) lanes that allow passenger cars."""
    import xml.etree.ElementTree as ET

    import sumo
    import sumolib

    path = "tools/game/hiking/hiking.net.xml"
    if not (Path(sumo.__file__).parent / path).is_file():
        pytest.skip("eclipse-sumo does not ship the hiking example")
    text = f"""
name = "hiking"
[network]
kind = "file"
path = "sumo:{path}"
junction = "C"
unsignalize = true
[[flows]]
id = "S"
from = "SC"
turns = {{ straight = 0.5, left = 0.25, right = 0.25 }}
rate = 900.0
[[vehicles]]
from = "EC"
to = "CW"
speed = 8.0
[controller]
condition = "SUMO-priority"
[outputs]
fcd = true
[run]
duration = 30.0
"""
    out = tmp_path / "out"
    assert _run(["run", str(_scenario(tmp_path, text)), "--out", str(out)]) == 0
    net = sumolib.net.readNet(str(Path(sumo.__file__).parent / path))
    lanes = {e.get("lane") for e in ET.parse(out / "fcd.xml").getroot().iter("vehicle")}
    normal = {x for x in lanes if x and not x.startswith(":")}
    assert len(pd.read_csv(out / "tripinfo.csv")) > 3 and normal
    assert all(net.getLane(x).allows("passenger") for x in normal), normal


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (
            "\n[sweep]\n'vehicles.v1.speed' = [true, 8.0]\n",
            "sweep.'vehicles.v1.speed'[0]: value True",
        ),
        ("\n[sweep]\n'vehicles.v1.speed' = [nan, 8.0]\n", "must be a number"),
        ("\n[sweep]\n'vehicles.v1.speed' = [8.0, inf]\n", "[1]: value inf"),
        ("\n[sweep]\n'controller.params.w' = [0.5, 3.0]\n", "[1]: value 3.0: controller.params"),
        ("\n[controller.params]\nw = 'high'\n", "controller.params.w: must be a number"),
        ("\n[controller]\nshare = 1.5\n", "controller.share: 1.5 is out of range"),
    ],
)
def test_bad_values_are_refused_before_anything_runs(tmp_path, capsys, extra, fragment):
    text = '[[vehicles]]\nfrom = "S2C"\nto = "C2N"\n' + extra
    p = _scenario(tmp_path, text)
    with pytest.raises(ScenarioError, match=re.escape(fragment)):
        load_scenario(p)
    out = tmp_path / "out"
    assert _run(["sweep", str(p), "--out", str(out), "--quiet"]) == 2
    assert str(p) in capsys.readouterr().err and not out.exists()


def test_a_speed_above_the_lane_limit_is_refused(tmp_path):
    text = '[[vehicles]]\nfrom = "S2C"\nto = "C2N"\n[sweep]\n"vehicles.v1.speed" = [8.0, 20.0]\n'
    with pytest.raises(
        ScenarioError, match=r"vehicles\[0\]\.speed: 20 m/s is above the speed limit"
    ):
        check_network(load_scenario(_scenario(tmp_path, text)))


def test_a_signalized_junction_is_refused_without_unsignalize(tmp_path, sumo_cross_net, capsys):
    text = f"""
[network]
kind = "file"
path = "{sumo_cross_net}"
junction = "0"
[[vehicles]]
from = "1si"
to = "2o"
"""
    p = _scenario(tmp_path, text)
    assert _run(["run", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "network.unsignalize" in err and "'0'" in err and "traffic light" in err
    assert not (tmp_path / "o").exists()


def test_sumo_paths_name_files_of_the_installed_sumo(tmp_path):
    text = """
[network]
kind = "file"
path = "sumo:tools/game/cross/cross.net.xml"
junction = "0"
unsignalize = true
[[vehicles]]
from = "1si"
to = "2o"
"""
    sc = load_scenario(_scenario(tmp_path, text))
    assert (
        sc.network.path.endswith("tools/game/cross/cross.net.xml")
        and Path(sc.network.path).is_file()
    )
    bad = text.replace("cross.net.xml", "nope.net.xml")
    with pytest.raises(ScenarioError, match="relative to the installed SUMO"):
        load_scenario(_scenario(tmp_path, bad, "bad.toml"))


def test_user_options_override_ours():
    ours = ["-n", "a.net.xml", "--insertion-checks", "none", "-r", "ours.rou.xml", "--seed", "1"]
    got = merge_options(
        ours, ["--insertion-checks", "all", "-r", "theirs.xml", "--time-to-teleport", "-1"]
    )
    assert (
        got.count("--insertion-checks") == 1 and got[got.index("--insertion-checks") + 1] == "all"
    )
    assert got[got.index("--route-files") + 1] == "ours.rou.xml,theirs.xml"
    assert got[-2:] == ["--time-to-teleport", "-1"] and got[got.index("--seed") + 1] == "1"


def test_gui_without_a_display_is_refused_at_once(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    t0 = time.perf_counter()
    smoke = ROOT / "scenarios" / "smoke.toml"
    assert _run(["run", str(smoke), "--gui", "--out", str(tmp_path / "o")]) == 2
    assert time.perf_counter() - t0 < 5 and "needs a display" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.leaves_tmp("bj-run-stale0000")  # planted below: not this run's to remove
def test_sigterm_closes_sumo_and_leaves_no_cut_output(tmp_path, private_tmpdir):
    # a leftover of an earlier, SIGKILLed run in the same temporary folder
    stale = private_tmpdir / "bj-run-stale0000"
    stale.mkdir()
    (stale / "fcd.xml").write_text("<fcd-export>\n<timestep time=")
    text = FLOWS.replace("duration = 50.0", "duration = 30000.0").replace(
        "[run]", "[outputs]\nfcd = true\ntripinfo = true\n[run]"
    )
    p = _scenario(tmp_path, text)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sumo_net.study.cli", "run", str(p), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(4)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    assert "terminated" in err and "--resume" not in err
    # outputs are complete or absent: here absent, none cut mid-element
    assert not (out / "fcd.xml").exists() and not (out / "measures.json").exists()
    # the run removed its own temporary folder, and only its own
    assert [p.name for p in private_tmpdir.iterdir()] == [stale.name]


@pytest.mark.slow
def test_demand_sweep_report_and_parquet_tables(tmp_path):
    """A sweep over the demand level: the report has a table per condition and
    demand level and the figures against demand; run writes Parquet when asked."""
    text = FLOWS.replace("[run]", '[sweep]\n"flows.*.rate" = [150.0, 450.0]\n\n[run]\nrepeats = 2')
    p = _scenario(tmp_path, text)
    out = tmp_path / "sweep"
    args = ["sweep", str(p), "--conditions", "C1,SUMO-priority", "--jobs", "2", "--quiet"]
    assert _run([*args, "--out", str(out)]) == 0
    df = pd.read_csv(out / "results.csv")
    for col in (
        "demand_veh_h",
        "throughput_veh_h",
        "delay_mean_s",
        "delay_p95_s",
        "los",
        "queue_max.S2C",
        "in_network_end",
        "collisions_per_1000.junction",
        "sumo_collisions_per_1000.rear_end",
        "ssm_ttc_per_1000",
        "ssm_pet_per_1000",
        "braid_vehicles",
        "sumo_vehicles",
        "decisions_per_s",
        "decision_time_ms.p99",
        "queue_p95.S2C",
        "turn.straight.control_delay_mean_s",
        "locks",
        "stand_max_s",
        "starved",
        "speeding_share_braid",
        "speeding_share_sumo",
        "unobserved",
    ):
        assert col in df.columns, col
    assert (df["queue_p95.S2C"] <= df["queue_max.S2C"]).all()
    assert sorted(df["flows.*.rate"].unique()) == [150.0, 450.0]
    assert _run(["report", str(out)]) == 0
    table = pd.read_csv(out / "demand.csv")
    assert len(table) == 4 and set(table.demand_veh_h_per_approach) == {150.0, 450.0}
    demand_md = (out / "demand.md").read_text()
    assert "| flows | SUMO-priority | 450 | 2 |" in demand_md and " ± " in demand_md
    for fig in ("demand_flows.png", "approaches_flows.png", "movements_flows.png"):
        assert (out / fig).stat().st_size > 1000, fig
    # the paper's one-shot bars and claims belong to the paper's scenarios only
    assert not (out / "claims.md").exists() and not list(out.glob("bars_*.png"))
    assert table["throughput_veh_h.ci95"].notna().all()
    pq = tmp_path / "pq"
    p2 = _scenario(
        tmp_path, FLOWS.replace("[run]", "[outputs]\nparquet = true\n\n[run]"), "pq.toml"
    )
    assert _run(["run", str(p2), "--condition", "SUMO-priority", "--out", str(pq)]) == 0
    trips = pd.read_parquet(pq / "tripinfo.parquet")
    assert len(trips) > 3 and set(trips.controller) == {"sumo:priority"}
    assert (pq / "trajectories.parquet").is_file()
    queues = pd.read_parquet(pq / "queues.parquet")
    assert queues.columns[0] == "time" and {"E2C", "S2C"} <= set(queues.columns)
    assert (queues.drop(columns="time") >= 0).all().all() and queues.time.is_monotonic_increasing
    assert _run(["report", str(pq)]) == 0 and (pq / "queue.png").stat().st_size > 1000


@pytest.mark.slow
def test_a_users_sumo_configuration(tmp_path, paper_net):
    """A .sumocfg of the user's: its network and route files are used as they are,
    the braid controller drives the vType the scenario names."""
    import shutil

    shutil.copy(paper_net, tmp_path / "j.net.xml")
    (tmp_path / "d.rou.xml").write_text(
        '<routes><vType id="mine" length="4.7" width="1.7"/>'
        '<route id="sn" edges="S2C C2N"/><route id="ew" edges="E2C C2W"/>'
        '<flow id="a" type="mine" route="sn" begin="0" end="30" period="6" departSpeed="max"/>'
        '<flow id="b" route="ew" begin="0" end="30" period="6" departSpeed="max"/>'
        "</routes>"
    )
    (tmp_path / "my.sumocfg").write_text(
        '<configuration><input><net-file value="j.net.xml"/>'
        '<route-files value="d.rou.xml"/></input></configuration>'
    )
    text = """
name = "cfg"
[network]
kind = "file"
sumocfg = "my.sumocfg"
[controller]
condition = "C1"
vtypes = ["mine"]
[run]
duration = 40.0
"""
    sc = load_scenario(_scenario(tmp_path, text))
    assert sc.network.path.endswith("j.net.xml")
    out = tmp_path / "out"
    assert _run(["run", str(_scenario(tmp_path, text)), "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    assert m["braid_vehicles"] == 5 and m["sumo_vehicles"] == 5
    trips = pd.read_csv(out / "tripinfo.csv")
    assert set(trips[trips.id.str.startswith("a")].controller) == {"braid:C1"}


def test_a_lane_picks_the_approach_lane_or_is_refused(tmp_path, paper_junction):
    m = paper_junction.movement("S2C", "C2N", lane=0)
    assert m.from_lane == "S2C_0"
    with pytest.raises(ValueError, match="lanes of S2C that have: 0"):
        paper_junction.movement("S2C", "C2N", lane=3)
    text = '[[vehicles]]\nfrom = "S2C"\nto = "C2N"\nlane = 3\n'
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.lane: lane S2C_3 has no movement"):
        check_network(load_scenario(_scenario(tmp_path, text)))


def test_scenario_parameters_survive_the_condition_that_sets_them():
    from sumo_net.study.conditions import VehicleContext, condition

    ctx = VehicleContext(8.0, False, 0, 1, {"stop_risk": 0.9})
    assert condition("C6").make(ctx).recipe.filters[0].stop_risk == 0.9
    plain = VehicleContext(8.0, False, 0, 1)  # not set by the scenario: C6's value
    assert condition("C6").make(plain).recipe.filters[0].stop_risk == 0.6


def test_the_ssm_device_is_on_with_demand_unless_turned_off(tmp_path):
    from sumo_net.study.scenario import load_scenario

    on = load_scenario(_scenario(tmp_path, FLOWS)).experiment(0).setup
    off = load_scenario(_scenario(tmp_path, FLOWS + "[outputs]\nssm = false\n", "off.toml"))
    assert on.outputs["ssm"] and not off.experiment(0).setup.outputs["ssm"]
    plain = load_scenario(ROOT / "scenarios" / "s1.toml").experiment(0).setup
    assert not plain.outputs["ssm"]  # no demand: off unless asked for


@pytest.mark.slow
def test_a_route_file_sumo_rejects_exits_2_with_sumos_reason(tmp_path, capsys):
    (tmp_path / "bad.rou.xml").write_text(
        '<routes><flow id="bg" from="W2C" to="C2E" begin="0" end="40" vehsPerHour="abc"/>'
        "</routes>"
    )
    text = """
name = "bad"
[network]
kind = "four_way"
routes = ["bad.rou.xml"]
[run]
duration = 40.0
"""
    out = tmp_path / "out"
    assert _run(["run", str(_scenario(tmp_path, text)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.rou.xml" in err and "vehsPerHour" in err and "abc" in err
    assert not out.exists()


def test_measures_json_is_strict_json():
    from sumo_net.study.experiment import Outcome, measures_json

    o = Outcome({}, measures={"a": math.nan, "b": np.float64(2.5), "c": [math.inf, 1]})
    text = measures_json(o)
    assert json.loads(text) == {"a": None, "b": 2.5, "c": [None, 1]}
    assert "NaN" not in text and "Infinity" not in text
