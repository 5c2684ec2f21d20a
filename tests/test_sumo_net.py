"""sumo_net: building junctions with netconvert and reading movements."""

from __future__ import annotations

import math
import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import sumolib

from sumo_net import (
    Arm,
    NetworkError,
    build_four_way,
    build_junction,
    load_junction,
)
from sumo_net import build as build_mod


def test_paper_net_geometry(paper_net, paper_junction):
    net = sumolib.net.readNet(str(paper_net))
    for eid in ("N2C", "E2C", "S2C", "W2C"):
        lane = net.getEdge(eid).getLanes()[0]
        assert lane.getLength() == pytest.approx(50.0, abs=1e-3)
        assert lane.getWidth() == pytest.approx(3.6)
        assert lane.getSpeed() > 10.0
    j = paper_junction
    assert j.id == "C" and j.type == "priority"
    assert len(j.movements) == 12
    assert Counter(m.turn for m in j.movements) == {"straight": 4, "left": 4, "right": 4}
    for m in j.movements:
        assert m.entry_s == pytest.approx(50.0, abs=1e-3)
        assert m.length - m.exit_s == pytest.approx(50.0, abs=1e-3)
        # lateral axis: unit, perpendicular to the approach, to the driver's right
        h = np.array([math.cos(m.heading), math.sin(m.heading)])
        assert np.linalg.norm(m.lateral_axis) == pytest.approx(1.0)
        assert float(h @ m.lateral_axis) == pytest.approx(0.0, abs=1e-12)
        assert h[0] * m.lateral_axis[1] - h[1] * m.lateral_axis[0] == pytest.approx(-1.0)
        if m.turn == "straight":
            assert m.length == pytest.approx(107.2, abs=1e-3)
    # the box is 7.2 m x 7.2 m at the origin
    minx, miny, maxx, maxy = j.shape.bounds
    assert (minx, miny, maxx, maxy) == pytest.approx((-3.6, -3.6, 3.6, 3.6), abs=1e-3)
    sn = j.movement("S2C", "C2N")
    assert np.allclose(sn.lateral_axis, [1.0, 0.0])  # car driving north projects on +x
    assert sn.turn == "straight" and j.movement("S2C", "C2W").turn == "left"
    assert j.movement("S2C", "C2E").turn == "right"


def test_left_turn_follows_split_internal_lanes(paper_junction):
    m = paper_junction.movement("S2C", "C2W")
    assert len(m.via_lanes) == 2  # netconvert splits it at an internal junction
    assert m.max_gap < 1e-6
    pts = np.asarray(m.path.coords)
    assert np.max(np.hypot(*np.diff(pts, axis=0).T)) < 50.0 + 1e-6


def test_arc_length_queries_vectorised(paper_junction):
    m = paper_junction.movement("W2C", "C2E")
    s = np.array([[0.0, 10.0], [50.0, 200.0]])
    p = m.point_at(s)
    assert p.shape == (2, 2, 2)
    assert np.allclose(p[0, 0], [-53.6, -1.8]) and np.allclose(p[0, 1], [-43.6, -1.8])
    assert np.allclose(p[1, 0], [-3.6, -1.8]) and np.allclose(p[1, 1], [53.6, -1.8])  # clamped
    assert np.allclose(m.heading_at(s), 0.0)
    left = paper_junction.movement("S2C", "C2W")
    ss = np.linspace(0, left.length, 500)
    assert np.allclose(left.polyline.project(left.point_at(ss)), ss, atol=1e-6)
    # SUMO lane coordinates map onto the path
    assert left.arc_length("S2C_0", 12.5) == pytest.approx(12.5)
    assert left.arc_length("C2W_0", 0.0) == pytest.approx(left.exit_s)


def test_conflict_table(paper_junction):
    c = paper_junction.conflicts()
    ids = {(r.a_id, r.b_id) for r in c.itertuples()} | {(r.b_id, r.a_id) for r in c.itertuples()}
    assert ("S2C_0>C2N_0", "E2C_0>C2W_0") in ids  # the paper's S1 pair crosses
    assert ("S2C_0>C2N_0", "N2C_0>C2S_0") not in ids  # opposite straights do not
    assert set(c["kind"]) == {"cross", "merge"}
    assert (c["distance"] < 1.7).all()


def test_cache_reuses_build(tmp_path, monkeypatch):
    p1 = build_four_way(tmp_path)
    calls = []
    monkeypatch.setattr(build_mod, "run_netconvert", lambda *a, **k: calls.append(a))
    p2 = build_four_way(tmp_path)
    assert p1 == p2 and calls == []
    assert str(tmp_path) in str(p1)

    assert build_four_way(tmp_path, lanes=1) == p1  # one lane each way: the same net


def test_two_lanes_each_way_have_a_movement_per_lane(tmp_path):
    j = load_junction(build_four_way(tmp_path, lanes=2, approach_length=60.0))
    assert len(j.movements) == 16  # per approach: right + straight, straight + left
    s = {(m.from_lane, m.turn) for m in j.movements if m.from_edge == "S2C"}
    assert s == {
        ("S2C_0", "right"),
        ("S2C_0", "straight"),
        ("S2C_1", "straight"),
        ("S2C_1", "left"),
    }
    assert j.movement("S2C", "C2N", lane=1).to_lane == "C2N_1"
    assert all(m.entry_s == pytest.approx(60.0, abs=1e-3) for m in j.movements)


@pytest.mark.slow
def test_general_builder_t_and_five_arms(tmp_path):
    t = load_junction(build_junction([(0, 50), (90, 40), (270, 40)], tmp_path))
    assert len(t.movements) == 6
    assert Counter(m.turn for m in t.movements) == {"straight": 2, "left": 2, "right": 2}
    net = sumolib.net.readNet(str(t.net_path))
    assert net.getEdge("A12C").getLanes()[0].getLength() == pytest.approx(40.0, abs=1e-3)
    five = load_junction(build_junction([(h, 45) for h in (0, 72, 144, 216, 288)], tmp_path))
    assert len(five.movements) == 20
    turns = Counter(m.turn for m in five.movements)
    assert turns["left"] == 5 and turns["right"] == 5 and turns["straight"] == 10
    assert not five.conflicts().empty
    # multi-lane arms and junction types
    multi = build_junction(
        [Arm(0, 50, 2, 2), Arm(90, 50), Arm(180, 50, 2, 2), Arm(270, 50)],
        tmp_path,
        junction_type="allway_stop",
    )
    j = load_junction(multi)
    assert j.type == "allway_stop"
    assert len({m.from_lane for m in j.movements}) == 6


@pytest.mark.parametrize(
    "arms, kwargs, fragment",
    [
        ([(0, 50), (180, 50)], {}, "at least 3 arms"),
        ([(0, 50), (90, 0), (180, 50)], {}, "length_m must be > 0"),
        ([(0, 50), (5, 50), (180, 50)], {}, "overlap"),
        ([(0, 50), (90, 50), (180, 50), (360, 50)], {}, "overlap"),
        ([(0, 50), (90, 50), (180, 50)], {"junction_type": "zipperish"}, "allowed"),
        ([(0, 50), (90, 50), (180, 50)], {"lane_width": -1}, "lane_width"),
        (["bad", (90, 50), (180, 50)], {}, "arm 0"),
    ],
)
def test_bad_arm_specs(tmp_path, arms, kwargs, fragment):
    with pytest.raises(NetworkError, match=fragment):
        build_junction(arms, tmp_path, **kwargs)
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_bad_network_inputs(tmp_path, paper_net):
    with pytest.raises(NetworkError, match="does not exist"):
        load_junction(tmp_path / "missing.net.xml")
    junk = tmp_path / "junk.net.xml"
    junk.write_text("<routes><vehicle id='a'/></routes>")
    with pytest.raises(NetworkError, match="not a SUMO network"):
        load_junction(junk)
    with pytest.raises(NetworkError, match="no junction 'X'.*C"):
        load_junction(paper_net, "X")
    with pytest.raises(NetworkError, match="no crossing movements"):
        load_junction(paper_net, "N")
    assert issubclass(NetworkError, ValueError)


def test_gz_network(tmp_path, paper_net):
    import gzip

    gz = tmp_path / "paper.net.xml.gz"
    gz.write_bytes(gzip.compress(paper_net.read_bytes()))
    assert len(load_junction(gz).movements) == 12


def test_real_network_unsignalized(tmp_path, sumo_cross_net):
    src = tmp_path / "cross.net.xml"
    shutil.copy(sumo_cross_net, src)
    before = src.read_bytes()
    with pytest.raises(NetworkError, match="0, m1, m2, m3, m4"):
        load_junction(src)  # several candidates: the user must choose
    j = load_junction(src, "0", unsignalize=True)
    assert src.read_bytes() == before  # the user's file is untouched
    assert j.net_path != src and j.source_path == src
    new = sumolib.net.readNet(str(j.net_path), withInternal=True)
    assert new.getNode("0").getType() == "priority"
    assert "0" not in {t.getID() for t in new.getTrafficLights()}
    old = sumolib.net.readNet(str(src), withInternal=True)
    assert old.getNode("0").getType() == "traffic_light"
    # the original geometry is kept (normal lanes within output precision)
    for e in old.getEdges():
        if e.getFunction() == "internal":
            continue
        for lane in e.getLanes():
            a, b = np.array(lane.getShape()), np.array(new.getLane(lane.getID()).getShape())
            assert a.shape == b.shape and np.abs(a - b).max() <= 0.011
    assert len(j.movements) >= 12
    for m in j.movements:
        pts = np.asarray(m.path.coords)
        start = np.array(new.getLane(m.from_lane).getShape()[0])
        end = np.array(new.getLane(m.to_lane).getShape()[-1])
        assert np.allclose(pts[0], start) and np.allclose(pts[-1], end)
        assert m.max_gap < 0.5  # no jumps between consecutive lanes
        assert 0 < m.entry_s < m.exit_s < m.length
    turns = Counter(m.turn for m in j.movements)
    assert turns["straight"] >= 4 and turns["left"] >= 4 and turns["right"] >= 4
    for m in j.movements:  # plausible: agrees with SUMO's own direction code
        assert m.turn[0] == m.sumo_dir.lower()
    assert len(j.conflicts()) > 0


def test_a_scenario_arm_can_have_its_own_lane_count(tmp_path):
    """A two-lane main road across a one-lane minor road (network.arms entries
    [heading, length, lanes]); a lane count outside 1-4 is refused."""
    from sumo_net.study.networks import junction_of
    from sumo_net.study.scenario import load_scenario
    from sumo_net.study.scenario_types import ScenarioError

    root = Path(__file__).resolve().parents[1]
    sc = load_scenario(root / "scenarios" / "capacity" / "major_minor.toml")
    j = junction_of(sc)
    net = sumolib.net.readNet(str(j.net_path))
    lanes = {e: len(net.getEdge(e).getLanes()) for e in ("A02C", "A12C", "A22C", "A32C")}
    assert lanes == {"A02C": 1, "A12C": 2, "A22C": 1, "A32C": 2}
    assert {m.from_lane for m in j.movements if m.from_edge == "A12C"} == {"A12C_0", "A12C_1"}
    text = (root / "scenarios" / "capacity" / "major_minor.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("[0.0, 100.0, 1]", "[0.0, 100.0, 5]"))
    with pytest.raises(ScenarioError, match="lanes an integer 1-4"):
        load_scenario(bad)
