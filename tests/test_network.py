"""Networks of junctions: loading, routing, the scenario keys, and runs on
SUMO (a corridor, a grid, a town with random trips)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from shapely.geometry import Point

from sumo_net.build import build_grid, run_netconvert
from sumo_net.errors import NetworkError
from sumo_net.network import load_network
from sumo_net.network_demand import NetworkFlow, draw_network_flow, flow_routes
from sumo_net.study import cli
from sumo_net.study.networks import is_network
from sumo_net.study.scenario import ScenarioError, load_scenario

NETWORKS = Path(__file__).parent.parent / "scenarios" / "networks"


@pytest.fixture(scope="module")
def grid():
    return load_network(build_grid(rows=3, columns=3))


def test_a_grid_has_its_nine_junctions_each_with_its_own_movements(grid):
    assert grid.junction_ids == tuple(f"{c}{r}" for c in "ABC" for r in range(3))
    for j in grid.junctions:
        assert {m.junction for m in j.movements} == {j.id}
        assert [m.index for m in j.movements] == list(range(len(j.movements)))
        assert len(j.movements) == 12  # 4 approaches x (left, straight, right)


def test_a_route_through_the_grid_has_one_leg_per_junction(grid):
    route = grid.route("left0A0", "C2top2")
    legs = grid.legs(route)
    assert [m.junction for m in legs] == ["A0", "A1", "B1", "B2", "C2"]
    # consecutive legs meet: the exit edge of one is the approach of the next
    for a, b in zip(legs, legs[1:], strict=False):
        assert a.to_edge == b.from_edge
    assert legs[0].from_edge == "left0A0" and legs[-1].to_edge == "C2top2"


def _turnaround_corridor(tmp_path: Path) -> Path:
    """Two junctions (A0, B0) whose every road may turn back (netgenerate's
    default: turnarounds on)."""
    import subprocess

    from sumo_net.sumo_home import sumo_binary

    net = tmp_path / "uturn.net.xml"
    subprocess.run(
        [str(sumo_binary("netgenerate")), "--grid", "--grid.x-number", "2",
         "--grid.y-number", "1", "--grid.length", "120", "--grid.attach-length", "80",
         "-o", str(net)],
        check=True, capture_output=True,
    )  # fmt: skip
    return net


def test_a_route_that_turns_back_has_its_u_turn_as_a_leg(tmp_path):
    """A U-turn is a movement of its junction (so a car making one is placed and
    seen on it), after every other one, and no observer's guess for a car on
    its approach."""
    n = load_network(_turnaround_corridor(tmp_path))
    a0 = n.junction("A0")
    flags = [m.turnaround for m in a0.movements]
    assert any(flags) and flags == sorted(flags)  # U-turns last: indices kept
    assert all(m.turn == "uturn" for m in a0.movements if m.turnaround)
    legs = n.legs(("left0A0", "A0B0", "B0A0", "A0left0"))
    turns = [(m.junction, m.turn) for m in legs]
    assert turns == [("A0", "straight"), ("B0", "uturn"), ("A0", "straight")]
    uturn = legs[1]
    assert uturn.index not in [m.index for m in n.junction("B0").movements_from(uturn.from_lane)]
    assert uturn.limits[1][1] < uturn.limits[0][1]  # its internal lane's limit is lower


@pytest.mark.slow
def test_braid_cars_that_turn_back_are_placed_and_seen_on_their_u_turn(tmp_path):
    """Braid cars turning back at B0 across a braid cross stream: each is on its
    U-turn path there (the town's unlocated cars all made U-turns, and a car
    nobody had on a path was hit), its crossing is logged, nobody collides."""
    net = _turnaround_corridor(tmp_path)
    (tmp_path / "u.rou.xml").write_text(
        '<routes><vType id="car" length="4.5" width="1.8"/>'
        '<route id="back" edges="left0A0 A0B0 B0A0 A0left0"/>'
        '<flow id="u" type="car" route="back" begin="0" end="80" period="9" departSpeed="max"/>'
        '<flow id="x" type="car" from="bottom1B0" to="B0top1" begin="0" end="80" period="6" '
        'departSpeed="max"/></routes>'
    )
    text = f"""
name = "uturn"
[network]
kind = "file"
path = "{net}"
routes = ["u.rou.xml"]
[controller]
condition = "braid"
[run]
duration = 120.0
"""
    m = _run(tmp_path, text)
    assert m["unlocated"] == 0 and m["unobserved"] == 0
    assert m["collisions_per_1000.junction"] == 0 and m["sumo_collisions_per_1000.junction"] == 0
    crossings = pd.read_csv(tmp_path / "out" / "crossings.csv")
    back = crossings[crossings.vehicle.str.startswith("u") & (crossings.junction == "B0")]
    assert len(back) >= 5 and set(back.turn) == {"uturn"}
    assert m["speeding_share_braid"] <= 0.001  # the U-turn's own low limit kept


def _plain_net(tmp_path: Path, name: str, nod: str, edg: str, *options: str) -> Path:
    """``name``.net.xml built by netconvert from plain node and edge XML."""
    (tmp_path / f"{name}.nod.xml").write_text(f"<nodes>{nod}</nodes>")
    (tmp_path / f"{name}.edg.xml").write_text(f"<edges>{edg}</edges>")
    net = tmp_path / f"{name}.net.xml"
    run_netconvert(
        ["-n", f"{name}.nod.xml", "-e", f"{name}.edg.xml", *options, "-o", net.name], cwd=tmp_path
    )
    return net


def _close_pair(tmp_path: Path) -> Path:
    """Two priority junctions A and B on a main road, their boxes 1.6 m apart
    (a town's short link), each with its own one-lane cross street."""
    nodes = {"A": (0, 0), "B": (16, 0), "w": (-100, 0), "e": (116, 0),
             "an": (0, 100), "as": (0, -100), "bn": (16, 100), "bs": (16, -100)}  # fmt: skip
    roads = [("w", "A"), ("A", "B"), ("B", "e"), ("an", "A"), ("A", "as"), ("bn", "B"),
             ("B", "bs")]  # fmt: skip
    nod = "".join(
        f'<node id="{n}" x="{x}" y="{y}"' + (' type="priority"/>' if n in "AB" else "/>")
        for n, (x, y) in nodes.items()
    )
    edg = "".join(
        f'<edge id="{a}{b}" from="{a}" to="{b}" numLanes="1" speed="13.89"/>'
        f'<edge id="{b}{a}" from="{b}" to="{a}" numLanes="1" speed="13.89"/>'
        for a, b in roads
    )
    return _plain_net(tmp_path, "pair", nod, edg, "--no-turnarounds", "true")


def test_junctions_a_car_length_apart_are_one_unit_with_paths_through_both(tmp_path):
    """Boxes closer than a car length are one coordination unit: its movements
    run from a road entering it to a road leaving it through the link between
    (a car cannot stop on a 1.6 m link), so a car in either box is on a path of
    the unit where it stands, and a route's leg there is one movement."""
    n = load_network(_close_pair(tmp_path))
    assert n.junction_ids == ("A+B",)
    unit = n.junction("A+B")
    assert unit.node_ids == ("A", "B")
    assert n.unit_of == {"A": "A+B", "B": "A+B"}
    through = n.legs(("wA", "AB", "Be"))
    assert len(through) == 1 and through[0].edges == ("wA", "AB", "Be")
    m = through[0]
    assert m.via_lanes[1] == "AB_0" and m.turn == "straight" and m.entry_s < m.exit_s
    # where it stands in B's box, it is on the unit's path
    lane = next(v for v in m.via_lanes if v.startswith(":B_"))
    xy = m.point_at(m.arc_length(lane, 1.0))
    assert unit.shape.buffer(0.1).contains(Point(*xy))
    assert n.junctions_on_lane(lane) == ("A+B",) and n.junctions_on_lane(":A_0_0") == ("A+B",)
    # every way in to every way out of the unit, each movement on its own lanes
    ins = {"wA", "eB", "anA", "asA", "bnB", "bsB"}
    # (and from each link, for a car whose trip starts there)
    assert {x.from_edge for x in unit.movements} == ins | {"AB", "BA"}
    assert all(x.to_edge not in ("AB", "BA") for x in unit.movements)
    assert [x.edges for x in n.legs(("AB", "Be"))] == [("AB", "Be")]
    assert len(n.legs(("bnB", "BA", "Aw"))) == 1  # a left across both boxes
    # a trip that ends on the link: on a movement along it until it arrives
    (end,) = n.legs(("wA", "AB"))
    assert end.edges[:2] == ("wA", "AB") and "AB_0" in end.lane_scale
    assert n.legs(("wA", "AB", "Be"))[0].edges == ("wA", "AB", "Be")
    assert np.allclose(unit.centre(n.net), np.mean([n.net.getNode(x).getCoord() for x in "AB"], 0))
    far = load_network(build_grid(rows=1, columns=2))  # 150 m apart: two junctions
    assert far.junction_ids == ("A0", "B0")


@pytest.mark.slow
def test_braid_cars_cross_two_junctions_a_car_length_apart(tmp_path):
    """Through, crossing and turning braid streams at the close pair: no
    collision, no speeding, every car in a box placed on a path there. (Two
    junctions of their own, a car through A entered B without negotiating
    there, where a cross car came at full speed: a collision in this run, and
    5 m/s over the limit when SUMO took it on the 1.6 m link.)"""
    net = _close_pair(tmp_path)
    flows = [("wA", "Be", 500), ("eB", "Aw", 400), ("anA", "Aas", 400), ("bnB", "Bbs", 400),
             ("wA", "Bbn", 200), ("asA", "Be", 200)]  # fmt: skip
    text = f'name = "pair"\n[network]\nkind = "file"\npath = "{net}"\n'
    for a, b, rate in flows:
        text += f'[[flows]]\nfrom = "{a}"\nto = "{b}"\nrate = {rate}.0\n'
    text += '[controller]\ncondition = "braid"\n[run]\nduration = 150.0\n'
    m = _run(tmp_path, text)
    assert m["braid_vehicles"] > 50
    assert m["unlocated"] == 0 and m["unobserved"] == 0
    hits = {k: v for k, v in m.items() if "collisions_per_1000." in k and v}
    assert not hits, hits
    assert m["speeding_share_braid"] <= 0.001
    crossings = pd.read_csv(tmp_path / "out" / "crossings.csv")
    assert set(crossings.junction) == {"A+B"}  # one crossing through both boxes
    assert crossings.groupby("vehicle").size().max() == 1
    # SUMO's drivers run on the same unit (both nodes retyped), measured alike
    prio = _run(tmp_path, text, "SUMO-priority", "prio")
    assert set(prio["junctions"]) == {"A+B"}


def _merge_behind_split(tmp_path: Path, lanes: int = 1) -> Path:
    """One-way roads: a road from w (``lanes`` lanes) splits at S (to x) 6 m
    before the merge M, where a cross road from n joins; M's approach from S is
    a few metres long."""
    nodes = {"w": (-150, 0), "S": (-10, 0), "M": (0, 0), "x": (-10, -100), "n": (0, 150),
             "e": (150, 0)}  # fmt: skip
    nod = "".join(
        f'<node id="{n}" x="{x}" y="{y}"' + (' type="priority"/>' if n in "SM" else "/>")
        for n, (x, y) in nodes.items()
    )
    edg = "".join(
        f'<edge id="{a}{b}" from="{a}" to="{b}" numLanes="{lanes if a == "w" else 1}"'
        ' speed="13.89"' + (' priority="2"/>' if a == "n" or b == "e" else ' priority="1"/>')
        for a, b in [("w", "S"), ("S", "M"), ("S", "x"), ("n", "M"), ("M", "e")]
    )
    return _plain_net(tmp_path, f"merge{lanes}", nod, edg)


def test_a_short_approach_reaches_back_across_a_split(tmp_path):
    """A movement whose approach is a few metres long starts on the road before
    the split (nothing crosses at a split): a car there is on the merge's path
    model and in its scene; its route's leg is the same movement."""
    n = load_network(_merge_behind_split(tmp_path))
    assert n.junction_ids == ("M",)
    m = n.legs(("wS", "SM", "Me"))[0]
    assert m.edges == ("SM", "Me") and m.from_lane == "SM_0"
    assert m.lanes[0].lane_id == "wS_0" and m.lead_spans == 2  # the road, the split's lane
    assert m.approach_span.lane_id == "SM_0" and m.entry_s > 100.0
    assert m.arc_length("wS_0", 0.0) == 0.0
    assert n.junctions_on_lane("wS_0") == ("M",)
    assert n.legs(("SM", "Me")) == (m,)  # a trip that starts after the split
    assert n.legs(("wS", "Sx")) == ()
    cross = n.legs(("nM", "Me"))[0]
    assert cross.lead_spans == 0 and cross.lanes[0].lane_id == "nM_0"


@pytest.mark.slow
def test_braid_cars_merge_behind_a_split(tmp_path):
    """Braid streams merging where one comes off a split a few metres before
    the merge: no collision, every car located. (Without a lead-in the car came
    onto M's path model at full speed a few metres before the box, and the
    cross stream had not seen it.)"""
    net = _merge_behind_split(tmp_path)
    text = f'name = "merge"\n[network]\nkind = "file"\npath = "{net}"\n'
    text += "[demand]\ntrips_per_hour = 1400.0\n"  # random trips: w, n to e, x
    text += '[controller]\ncondition = "braid"\n[run]\nduration = 200.0\n'
    m = _run(tmp_path, text)
    assert m["braid_vehicles"] > 50
    assert m["unlocated"] == 0 and m["unobserved"] == 0
    hits = {k: v for k, v in m.items() if "collisions_per_1000." in k and v}
    assert not hits, hits
    assert m["speeding_share_braid"] <= 0.001
    # a car from w through M is on M's path model long before the split
    t = pd.read_csv(tmp_path / "out" / "trajectories.csv")
    cx, cy = load_network(net).centres[0]
    through = t.groupby("vehicle").x.max() > cx + 50.0
    west = t[t.vehicle.map(through) & (t.x < cx - 30.0) & ((t.y - cy).abs() < 5.0)]
    assert len(west) > 500 and west.s.notna().all()


def test_every_lane_of_a_lead_in_is_on_its_way_to_the_junction(tmp_path):
    """A two-lane road before the split: the path runs on one of its lanes, and
    a car on the other (its route through M) was driven by SUMO, without a place
    on M's paths, until it reached M's approach a few metres before the box."""
    n = load_network(_merge_behind_split(tmp_path, lanes=2))
    m = n.legs(("wS", "SM", "Me"))[0]
    assert m.lead_edges == ("wS",) and m.edges == ("SM", "Me")
    assert n.junctions_on_lane("wS_0") == n.junctions_on_lane("wS_1") == ("M",)


@pytest.mark.slow
def test_a_car_on_a_lead_ins_other_lane_is_located(tmp_path):
    net = _merge_behind_split(tmp_path, lanes=2)
    cars = "".join(  # through M, departing on either lane of the two-lane road
        f'<vehicle id="c{k}" depart="{2.5 * k}" departLane="{k % 2}" departSpeed="max">'
        '<route edges="wS SM Me"/></vehicle>'
        for k in range(24)
    )
    (tmp_path / "cars.rou.xml").write_text(f"<routes>{cars}</routes>")
    text = f'name = "merge2"\n[network]\nkind = "file"\npath = "{net}"\n'
    text += 'routes = ["cars.rou.xml"]\n[demand]\ntrips_per_hour = 600.0\n'
    text += '[controller]\ncondition = "braid"\n[run]\nduration = 120.0\n'
    m = _run(tmp_path, text)
    assert m["unlocated"] == 0 and m["unobserved"] == 0
    hits = {k: v for k, v in m.items() if "collisions_per_1000." in k and v}
    assert not hits, hits
    t = pd.read_csv(tmp_path / "out" / "trajectories.csv")
    cx, _ = load_network(net).centres[0]
    through = t.groupby("vehicle").x.max() > cx + 50.0
    west = t[t.vehicle.map(through) & (t.x < cx - 30.0)]  # on wS
    assert west.y.max() - west.y.min() > 2.5  # both of its lanes carry cars through M
    assert len(west) > 300 and west.s.notna().all()


def test_a_link_is_both_its_junctions_lanes(grid):
    assert grid.junctions_on_lane("A0B0_0") == ("A0", "B0")
    assert grid.junctions_on_lane("left0A0_0") == ("A0",)
    internal = grid.junction("B1").movements[0].via_lanes[0]
    assert grid.junctions_on_lane(internal) == ("B1",)
    assert grid.junctions_on_lane("nowhere_0") == ()


def test_routing_errors_name_the_edge(grid):
    with pytest.raises(NetworkError, match="no edge 'nowhere'"):
        flow_routes(grid, "left0A0", "nowhere", ())
    with pytest.raises(NetworkError, match="no edge 'nowhere'"):
        flow_routes(grid, "nowhere", "C2top2", ())
    with pytest.raises(NetworkError, match="no route from C0right0 to A0left0"):
        grid.route("C0right0", "A0left0")  # leaves the network at its first edge
    with pytest.raises(NetworkError, match="'Z9'"):
        load_network(grid.source_path, ["A0", "Z9"])


def test_turn_classes_and_shares_become_routes(grid):
    routes = flow_routes(grid, "left1A1", None, [("straight", 3), ("C2top2", 1)])
    assert sum(p for _, p in routes) == pytest.approx(1.0)
    assert routes[0][0] == ("left1A1", "A1B1") and routes[0][1] == pytest.approx(0.75)
    assert routes[1][0][-1] == "C2top2"
    via = flow_routes(grid, "left0A0", "C0right0", (), via=["A0A1", "A1B1"])[0][0]
    assert via[:3] == ("left0A0", "A0A1", "A1B1") and via[-1] == "C0right0"
    f = NetworkFlow("f", routes, 1800.0, 0.0, 200.0)
    a, b = draw_network_flow(f, grid, 5), draw_network_flow(f, grid, 5)
    assert [(v.depart, v.route) for v in a] == [(v.depart, v.route) for v in b] and len(a) > 50


def _write(tmp_path: Path, text: str, name: str = "n.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _run(tmp_path: Path, text: str, condition: str | None = None, name: str = "out") -> dict:
    """Run scenario ``text`` (written to n.toml) into ``tmp_path / name``; its measures."""
    out = tmp_path / name
    args = ["run", str(_write(tmp_path, text)), "--out", str(out)]
    assert cli.main(args + (["--condition", condition] if condition else [])) == 0
    return json.loads((out / "measures.json").read_text())


def test_network_keys_are_checked(tmp_path):
    bad = {
        '[network]\nkind = "grid"\njunctions = ["A0"]\n': "network.junctions",
        '[network]\nkind = "four_way"\nrows = 2\n': "network.rows",
        '[network]\nkind = "grid"\nrows = 1\ncolumns = 1\n': "network.columns",
        '[network]\nkind = "grid"\nlanes = 9\n': "network.lanes",
        '[network]\nkind = "file"\npath = "sumo:tools/game/grid6/grid6.net.xml"\nlanes = 2\n': (
            "network.lanes"
        ),
    }
    for net, key in bad.items():
        text = f'name = "x"\n{net}[demand]\ntrips_per_hour = 60.0\n[run]\nduration = 10.0\n'
        with pytest.raises(ScenarioError) as e:
            load_scenario(_write(tmp_path, text))
        assert e.value.key == key, (net, str(e.value))
    text = 'name = "x"\n[network]\nkind = "grid"\n[demand]\nperiod = 1.0\ntrips_per_hour = 5.0\n'
    with pytest.raises(ScenarioError, match="either 'trips_per_hour' or 'period'"):
        load_scenario(_write(tmp_path, text + "[run]\nduration = 10.0\n"))


def test_single_junction_scenarios_stay_single():
    root = Path(__file__).parent.parent / "scenarios"
    for p in [root / "s3.toml", root / "demand" / "turning_300.toml", root / "turning" / "t2.toml"]:
        assert not is_network(load_scenario(p)), p
    for name in ("corridor", "grid", "town"):
        assert is_network(load_scenario(NETWORKS / f"{name}.toml")), name


def _short(tmp_path: Path, name: str, duration: float, warmup: float = 0.0) -> Path:
    text = (NETWORKS / f"{name}.toml").read_text()
    text = text.replace("duration = 1800.0", f"duration = {duration}")
    text = text.replace("warmup = 120.0", f"warmup = {warmup}")
    return _write(tmp_path, text, f"{name}.toml")


@pytest.mark.slow
@pytest.mark.parametrize("condition", ["C8", "SUMO-priority"])
def test_a_corridor_runs_with_measures_per_junction(tmp_path, condition):
    out = tmp_path / "out"
    args = ["run", str(_short(tmp_path, "corridor", 60.0, 10.0)), "--condition", condition]
    assert cli.main([*args, "--out", str(out)]) == 0
    text = (out / "measures.json").read_text()
    m = json.loads(text)  # strict JSON: no NaN
    assert "NaN" not in text
    assert set(m["junctions"]) == {"A0", "B0"}
    assert all(m["junctions"][j]["crossings"] > 0 for j in ("A0", "B0"))
    assert m["collisions_per_1000.junction"] == 0 and m["collisions_per_1000.rear_end"] == 0
    assert m["sumo_collisions_per_1000.junction"] == 0
    assert m["vehicles_entered"] > 10 and m["vehicle_km"] > 1
    assert m["trips_completed"] + m["trips_not_completed"] >= m["vehicles_entered"] - 5
    assert (m["braid_vehicles"] > 0) == (condition == "C8")
    crossings = pd.read_csv(out / "crossings.csv")
    # through traffic on the main road crosses both junctions, in order
    both = crossings.groupby("vehicle").junction.agg(list)
    assert any(js == ["A0", "B0"] for js in both) and any(js == ["B0", "A0"] for js in both)
    assert (crossings.cleared > crossings.reached).all()
    assert set(pd.read_csv(out / "junctions.csv").junction) == {"A0", "B0"}
    assert len(pd.read_csv(out / "unfinished.csv")) == m["trips_not_completed"]
    assert pd.read_csv(out / "collisions.csv").empty  # written with its header
    assert (out / "map.png").stat().st_size > 10_000
    if condition == "C8":
        decisions = pd.read_csv(out / "decisions.csv")
        assert len(decisions) > 100
        assert cli.main(["animate", str(out), "--end", "3", "--every", "1"]) == 0
        from PIL import Image

        t = pd.read_csv(out / "trajectories.csv", usecols=["time"]).time
        times = sorted(set(t[t <= 3]))
        with Image.open(out / "animation.gif") as gif:
            assert gif.n_frames == len(times[::10]) >= 2  # a frame a second


@pytest.mark.slow
def test_a_grid_and_a_town_run_without_collisions(tmp_path):
    # the town's first 120 s had a braid car run into a car without a movement
    # at the junction ahead (before such cars were in that junction's scene)
    for name, duration in (("grid", 30.0), ("town", 120.0)):
        out = tmp_path / f"out-{name}"
        assert cli.main(["run", str(_short(tmp_path, name, duration)), "--out", str(out)]) == 0
        m = json.loads((out / "measures.json").read_text())
        assert m["braid_vehicles"] > 5, name
        hits = [k for k, v in m.items() if k.startswith("collisions_per_1000.") and v]
        assert not hits, (name, hits)
        assert m["junctions_controlled"] == len(m["junctions"]) > 1
        assert not math.isnan(m["vehicle_km"])


@pytest.mark.slow
def test_a_flow_that_cannot_be_routed_exits_2_and_writes_nothing(tmp_path, capsys):
    text = (NETWORKS / "corridor.toml").read_text().replace(
        'turns = { B0right0 = 0.6', 'turns = { nowhere = 0.1, B0right0 = 0.5', 1
    )
    out = tmp_path / "out"
    assert cli.main(["run", str(_write(tmp_path, text)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "flows[0]" in err and "'nowhere'" in err
    assert not out.exists()


def _through_both(junctions: str) -> str:
    """A scenario on a corridor of two junctions (A0, B0) with a flow through
    both, its junctions named by the ``[network]`` line ``junctions``."""
    net = build_grid(rows=1, columns=2)
    return f"""
name = "corridor"
[network]
kind = "file"
path = "{net}"
{junctions}
[[flows]]
from = "left0A0"
to = "B0right0"
rate = 100.0
[run]
duration = 10.0
"""


@pytest.mark.slow
def test_a_junction_that_does_not_exist_exits_2(tmp_path, capsys):
    text = _through_both('junctions = ["A0", "Q7"]')
    assert cli.main(["run", str(_write(tmp_path, text)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "'Q7'" in err and "A0" in err and "network" in err


@pytest.mark.slow
def test_a_network_sweep_has_its_table_in_the_report(tmp_path):
    sc = _short(tmp_path, "corridor", 30.0, 10.0)
    out = tmp_path / "sweep"
    args = ["sweep", str(sc), "--conditions", "SUMO-priority", "--jobs", "1", "--quiet"]
    assert cli.main([*args, "--out", str(out)]) == 0
    assert cli.main(["report", str(out)]) == 0
    table = pd.read_csv(out / "networks.csv")
    assert list(table.condition) == ["SUMO-priority"] and table.runs[0] == 3
    assert table.junctions_controlled[0] == 2 and table.throughput_veh_h[0] > 0
    assert "| corridor | SUMO-priority | 3 | 2 |" in (out / "networks.md").read_text()
    assert not (out / "demand.csv").exists()  # the single-junction demand table is not for networks


@pytest.mark.slow
def test_a_users_route_file_and_a_braid_share_on_a_network(tmp_path):
    """SUMO routes the user's own flows (from / to edges); half of them are braid
    cars, which negotiate at both junctions, the rest keep SUMO's driver."""
    (tmp_path / "mine.rou.xml").write_text(
        '<routes><vType id="car" length="4.5" width="1.8"/>'
        '<flow id="we" type="car" from="left0A0" to="B0right0" begin="0" end="60" '
        'vehsPerHour="600" departSpeed="max"/>'
        '<flow id="ns" type="car" from="top1B0" to="B0bottom1" begin="0" end="60" '
        'vehsPerHour="600" departSpeed="max"/>'
        "</routes>"
    )
    text = """
name = "mine"
[network]
kind = "grid"
rows = 1
columns = 2
routes = ["mine.rou.xml"]
[controller]
condition = "C7"
share = 0.5
[run]
duration = 60.0
"""
    out = tmp_path / "out"
    assert cli.main(["run", str(_write(tmp_path, text)), "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    assert m["braid_vehicles"] > 3 and m["sumo_vehicles"] > 3
    assert m["collisions_per_1000.junction"] == 0
    crossings = pd.read_csv(out / "crossings.csv")
    trips = pd.read_csv(out / "tripinfo.csv")
    braid = set(trips.id[trips.controller.str.startswith("braid")])
    west_east = crossings[crossings.vehicle.isin(braid) & crossings.vehicle.str.startswith("we")]
    assert set(west_east.junction) == {"A0", "B0"}


@pytest.mark.slow
def test_braid_cars_obey_a_signal_the_network_leaves_to_sumo(tmp_path):
    """A corridor of three junctions whose middle one has a traffic light: the
    braid cars negotiate at the two others and SUMO drives them through the
    signal, so none enters its box on red (no collision, and the cross traffic
    waits)."""
    import subprocess

    import sumo

    net = tmp_path / "tls.net.xml"
    exe = Path(sumo.__file__).parent / "bin" / "netgenerate"
    subprocess.run(
        [str(exe), "--grid", "--grid.x-number", "3", "--grid.y-number", "1",
         "--grid.length", "150", "--grid.attach-length", "50", "--tls.set", "B0",
         "--no-turnarounds", "true", "-o", str(net)],
        check=True, capture_output=True,
    )  # fmt: skip
    with pytest.raises(NetworkError, match="B0 are controlled by traffic lights"):
        load_network(net, ["A0", "B0"])  # listed, it must be unsignalized
    assert load_network(net, ["A0", "B0"], unsignalize=True).junction_ids == ("A0", "B0")
    text = f"""
name = "tls"
[network]
kind = "file"
path = "{net}"
[[flows]]
from = "left0A0"
to = "C0right0"
rate = 900.0
[[flows]]
from = "bottom1B0"
to = "B0top1"
rate = 900.0
[controller]
condition = "C7"
[run]
duration = 90.0
"""
    m = _run(tmp_path, text)
    out = tmp_path / "out"
    assert set(m["junctions"]) == {"A0", "C0"} and m["braid_vehicles"] > 20
    assert m["collisions_per_1000.junction"] == 0 and m["sumo_collisions_per_1000.junction"] == 0
    t = pd.read_csv(out / "trajectories.csv")
    # the cross street's cars stopped at the signal at some time (red for them)
    cross = t[t.vehicle.str.startswith("f2") & (t.speed < 0.1)]
    assert len(cross) > 10


def test_random_trips_run_on_the_network_loop_even_at_one_junction(tmp_path):
    text = 'name = "x"\n[network]\nkind = "four_way"\n[demand]\nperiod = 10.0\n'
    text += "[run]\nduration = 10.0\n"
    sc = load_scenario(_write(tmp_path, text))
    assert is_network(sc) and sc.base.random_trips.trips_per_hour == pytest.approx(360.0)


def test_roads_that_cross_without_a_node_never_meet():
    """A10KW has a primary road over a motorway: cars there overlap in x, y."""
    import sumo

    p = Path(sumo.__file__).parent / "tools/game/A10KW/osm.net.xml"
    if not p.is_file():
        pytest.skip("eclipse-sumo does not ship A10KW")
    n = load_network(p)
    assert not n.may_meet("256366925_1", "240042212_0")  # the bridge
    assert n.may_meet("256366925_1", "256366925_0")  # one road
    lane = n.junctions[0].movements[0]
    assert n.may_meet(lane.from_lane, lane.to_lane)  # through one junction
    assert n.may_meet(lane.via_lanes[0], lane.from_lane)


def test_a_junction_sees_the_cars_within_its_reach(grid):
    a0 = grid.centres[grid.junction_ids.index("A0")]
    pos = np.array([a0, a0 + [0.0, 60.0], a0 + [75.0, 0.0], [1e6, 1e6]])
    near = dict(zip(grid.junction_ids, grid.near_junctions(pos), strict=True))
    assert list(near["A0"]) == [0, 1, 2] and list(near["B0"]) == [2]
    assert all(3 not in v for v in near.values())


def test_one_junction_named_with_a_flow_beyond_it_says_how_to_route(tmp_path):
    from sumo_net.study.networks import check_network

    text = _through_both('junction = "A0"')
    sc = load_scenario(_write(tmp_path, text))
    assert not is_network(sc)
    with pytest.raises(ScenarioError, match=r"network.junctions = \['A0', \.\.\.\]"):
        check_network(sc)
    routed = text.replace('junction = "A0"', 'junctions = ["A0"]')
    n = check_network(load_scenario(_write(tmp_path, routed, "routed.toml")))
    assert n.junction_ids == ("A0",)


def test_a_network_flow_that_reaches_no_junction_is_refused(tmp_path, capsys):
    """from = to: a one-edge trip never reaches a junction, yet it counted in
    throughput and travel time (issue 35)."""
    text = _through_both("").replace('to = "B0right0"', 'to = "left0A0"')
    out = tmp_path / "o"
    assert cli.main(["run", str(_write(tmp_path, text)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "flows[0]" in err and "reaches no junction" in err
    assert not out.exists()
