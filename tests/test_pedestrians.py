"""People at crossings with SUMO for real: built zebras, pedestrian flows in
scenario files (and their errors), and short coupled runs whose people
measures come from SUMO's walks and the step loop's geometry."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from sumo_net import build_four_way, load_junction
from sumo_net.build import build_grid
from sumo_net.crosswalks import read_crossings
from sumo_net.people import PeopleLog, PersonHit
from sumo_net.study import cli
from sumo_net.study.networks import check_network
from sumo_net.study.pedestrian_measures import (
    pedestrian_los,
    pedestrian_measures,
    read_personinfo,
)
from sumo_net.study.scenario import ScenarioError, load_scenario
from sumo_net.study.window import Window

ZEBRAS = """
name = "zebras"
[network]
kind = "four_way"
crossings = true
[[flows]]
id = "S"
from = "S2C"
turns = { straight = 0.6, left = 0.2, right = 0.2 }
rate = 400.0
[[flows]]
id = "W"
from = "W2C"
turns = { straight = 0.6, left = 0.2, right = 0.2 }
rate = 400.0
[[pedestrians]]
id = "xS"
across = "S"
rate = 600.0
[[pedestrians]]
id = "xW"
across = "W"
rate = 600.0
[controller]
condition = "braid"
[run]
seed = 2
warmup = 20.0
duration = 70.0
"""


def _file(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "sc.toml"
    p.write_text(text)
    return p


def test_a_built_junction_gets_zebras_on_every_arm_and_keeps_its_approaches():
    j = load_junction(build_four_way(crossings=True))
    cs = read_crossings(j.net_path)
    assert len(cs) == 4 and all(c.priority for c in cs) and {c.width for c in cs} == {3.0}
    assert {frozenset(c.crossed) for c in cs} == {frozenset((f"{a}2C", f"C2{a}")) for a in "NESW"}
    assert [c.id for c in j.crossings] == [c.id for c in cs]
    # the cars' lanes and approach lengths are the paper junction's
    assert {m.entry_s for m in j.movements} == {50.0}
    assert all(m.from_lane.endswith("_1") for m in j.movements)  # lane 0 is the sidewalk
    # without crossings: no sidewalk, no crossing (the paper's net, untouched)
    assert read_crossings(build_four_way()) == ()


@pytest.mark.parametrize(
    ("change", "key", "fragment"),
    [
        ('across = "S"', "pedestrians[0].across", "no pedestrian crossing 'Q'"),
        ('id = "xS"', "pedestrians[0]", "either 'across'"),
    ],
)
def test_a_crossing_that_does_not_exist_is_named(tmp_path, change, key, fragment):
    text = ZEBRAS.replace('across = "S"', 'across = "Q"')
    if key == "pedestrians[0]":
        text = ZEBRAS.replace('across = "S"', 'across = "S"\nfrom = "C2S"')
    with pytest.raises(ScenarioError) as err:
        check_network(load_scenario(_file(tmp_path, text)))
    assert err.value.key == key and fragment in str(err.value)
    if key.endswith("across"):
        assert ":C_c0" in str(err.value)  # what the network has


def test_a_walk_from_an_edge_that_does_not_exist_is_refused(tmp_path):
    text = ZEBRAS.replace('across = "S"', 'from = "C2Q"\nto = "N2C"')
    with pytest.raises(ScenarioError) as err:
        check_network(load_scenario(_file(tmp_path, text)))
    assert err.value.key == "pedestrians[0].from" and "'C2Q' is not in the network" in str(
        err.value
    )


def test_crossings_are_built_only_on_built_junctions(tmp_path, paper_net):
    text = f'name = "x"\n[network]\nkind = "file"\npath = "{paper_net}"\ncrossings = true\n'
    text += '[[vehicles]]\nid = "a"\nfrom = "S2C"\nto = "C2N"\n'
    with pytest.raises(ScenarioError) as err:
        load_scenario(_file(tmp_path, text))
    assert err.value.key == "network.crossings"


def test_a_built_grid_gets_zebras_across_every_arm_of_every_junction(tmp_path):
    net = build_grid(tmp_path, rows=1, columns=2, crossings=True)
    cs = read_crossings(net)
    # four arms at each of A0 and B0; none at the fringe's dead ends
    assert sorted(c.id for c in cs) == [f":{n}_c{k}" for n in ("A0", "B0") for k in range(4)]
    assert all(c.priority for c in cs) and {c.width for c in cs} == {3.0}
    # without crossings: the grid of before (no sidewalk, no crossing)
    assert read_crossings(build_grid(tmp_path, rows=1, columns=2)) == ()


def test_a_sweep_sets_a_pedestrian_flow_or_every_one_and_refuses_other_fields(tmp_path):
    sweep = '[sweep]\n"pedestrians.xS.rate" = [100.0, 300.0]\n"pedestrians.*.scale" = [0.5, 2.0]\n'
    sc = load_scenario(_file(tmp_path, ZEBRAS + sweep))
    assert sc.size == 4
    rates = [{p.id: p.rate for p in sc.experiment(i).setup.pedestrians} for i in range(4)]
    # row-major: xS's rate first, then every rate (xS's swept one included) scaled
    assert rates == [
        {"xS": 50.0, "xW": 300.0},
        {"xS": 200.0, "xW": 1200.0},
        {"xS": 150.0, "xW": 300.0},
        {"xS": 600.0, "xW": 1200.0},
    ]
    every = load_scenario(_file(tmp_path, ZEBRAS + '[sweep]\n"pedestrians.*.end" = [40.0]\n'))
    assert {p.end for p in every.experiment(0).setup.pedestrians} == {40.0}
    for field, fragment in [
        ("pedestrians.xQ.rate", "with id in ['xS', 'xW']"),
        ("pedestrians.xS.scale", "'pedestrians.<id>.rate|begin|end'"),
        ("pedestrians.xS.speed", "'pedestrians.*.scale'"),
    ]:
        with pytest.raises(ScenarioError) as err:
            load_scenario(_file(tmp_path, ZEBRAS + f'[sweep]\n"{field}" = [1.0]\n'))
        assert err.value.key == f"sweep.{field!r}" and fragment in str(err.value)
    # a value is checked like the field it replaces
    with pytest.raises(ScenarioError) as err:
        load_scenario(_file(tmp_path, ZEBRAS + '[sweep]\n"pedestrians.*.rate" = [-5.0]\n'))
    assert err.value.key == "sweep.'pedestrians.*.rate'[0]" and "pedestrians[0].rate" in str(
        err.value
    )
    no_people = ZEBRAS[: ZEBRAS.index("[[pedestrians]]")] + ZEBRAS[ZEBRAS.index("[controller]") :]
    with pytest.raises(ScenarioError) as err:
        load_scenario(_file(tmp_path, no_people + '[sweep]\n"pedestrians.*.rate" = [5.0]\n'))
    assert "with id in []" in str(err.value)


def test_pedestrian_level_of_service_follows_the_hcm_bounds():
    assert [pedestrian_los(x) for x in (0, 5, 5.1, 10, 20, 30, 45, 46)] == list("AABBCDEF")
    assert pedestrian_los(float("nan")) == ""
    assert len(read_personinfo(Path("/nonexistent/tripinfo.xml"))) == 0


def test_a_person_touched_in_the_warm_up_counts_as_vehicle_collisions_do():
    # people seen first in the warm-up are outside the delays, not the touches
    log = PeopleLog(
        hits=[
            PersonHit("v", "p0", 20.0, 0.0, 0.0, 6.9),
            PersonHit("v", "p0", 20.1, 0, 0, 6.9, "sumo"),
        ],
        seen={"p0": (15.0, 40.0), "p1": (70.0, 90.0)},
    )
    m = pedestrian_measures(
        log, pd.DataFrame(columns=["id", "timeLoss", "waitingTime"]), Window(60, 460)
    )
    assert m["people_entered"] == 1 and m["ped_collisions"] == 1 and m["ped_collisions_sumo"] == 1


@pytest.mark.slow
@pytest.mark.parametrize("condition", ["braid", "SUMO-priority"])
def test_people_walk_across_zebras_and_no_car_touches_them(tmp_path, condition):
    out = tmp_path / "out"
    sc = _file(tmp_path, ZEBRAS)
    assert cli.main(["run", str(sc), "--condition", condition, "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    assert m["people_entered"] > 10 and m["people_arrived"] > 5
    assert m["ped_delay_mean_s"] is not None and m["ped_los"] in "ABCDEF"
    assert m["collisions_per_1000.junction"] == 0 and m["sumo_collisions_per_1000.junction"] == 0
    if condition == "braid":
        # the recommended driver yields: nobody touched, nobody kept at a zebra's kerb
        assert m["ped_collisions"] == 0 and m["ped_collisions_sumo"] == 0
        assert m["kerb_wait_max_s"] <= 10.0 and m["ped_closest_m"] > 0.2
        assert m["braid_vehicles"] > 5
    assert (out / "people_hits.csv").is_file()
    people = pd.read_csv(out / "people.csv")
    assert set(people.columns) == {"time", "person", "x", "y", "speed"} and len(people) > 100


def test_the_watch_counts_a_body_touching_a_person_once_and_the_closest_approach(caplog):
    import numpy as np

    from sumo_net.people import PERSON_RADIUS, PeopleWatch, body_distance

    front = np.array([[0.0, 0.0], [20.0, 0.0]])
    heading = np.array([0.0, np.pi / 2])  # east, north
    length, width = np.array([4.7, 4.7]), np.array([1.8, 1.8])
    # beside the first car's middle, 0.5 m off its side; inside it; ahead of its front
    d = body_distance(np.array([-2.0, 1.4]), front, heading, length, width)
    assert np.isclose(d[0], 0.5)
    assert body_distance(np.array([-2.0, 0.0]), front, heading, length, width)[0] == 0.0
    assert np.isclose(body_distance(np.array([3.0, 4.9]), front, heading, length, width)[0], 5.0)
    watch = PeopleWatch(0.1)
    vehicles = (("a", "b"), front, heading, np.array([5.0, 0.0]), length, width)
    with caplog.at_level("WARNING", logger="sumo_net.people"):
        for k, x in enumerate((-2.0, -2.0, -2.0, 8.0)):  # touching for three steps, then away
            y = 0.9 + PERSON_RADIUS - 0.05 if k < 3 else 0.0
            people = (["p"], np.array([[x, y]]), np.zeros(1), np.zeros(1), [":C_w0"])
            watch.step(0.1 * k, people, vehicles)
    assert [(h.vehicle, h.person, h.time) for h in watch.log.ours()] == [("a", "p", 0.0)]
    assert caplog.text.count("a touched p at 5.0 m/s") == 1  # logged once, when it happens
    assert watch.log.closest["p"] == 0.0
    assert np.isclose(watch.log.kerb_wait["p"], 0.4)  # standing on a walking area
    rest = watch.sumo_records(0.3, [("a", "p"), ("a", "b")])
    assert rest == [("a", "b")] and [h.source for h in watch.log.sumo()] == ["sumo"]


def test_post_encroachment_time_of_a_person_crossing_where_a_car_just_was():
    import numpy as np

    from sumo_net.people import PeopleWatch

    watch = PeopleWatch(0.1)
    length, width = np.array([4.7]), np.array([1.8])
    # a car drives east along y = 0 at 10 m/s; a person stands at (20, 3), then
    # steps to (9.4, 0.2) at t = 1.5 s, where the car's body was at 0.94-1.41 s
    for k in range(30):
        t = round(0.1 * k, 9)
        front = np.array([[10.0 * t, 0.0]])
        where = (20.0, 3.0) if t < 1.5 else (9.4, 0.2)
        vehicles = (("a",), front, np.zeros(1), np.array([10.0]), length, width)
        watch.step(t, (["p"], np.array([where]), np.zeros(1), np.zeros(1), ["e"]), vehicles)
    assert watch.log.ours() == []
    assert 0.0 < watch.log.pet["p"] <= 0.7
