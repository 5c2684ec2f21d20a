"""Every approach served: a car at its line gets its turn against regular
cross streams (braid_controller.pass_order's waiting and batches), on SUMO."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sumo_net.study import cli

LAYOUT = """name = "regular_cross"
[network]
kind = "four_way"
approach_length = 100.0
[[flows]]
id = "N"
from = "N2C"
to = "C2S"
rate = 700.0
arrivals = "uniform"
speed = 13.0
[[flows]]
id = "S"
from = "S2C"
to = "C2N"
rate = 700.0
arrivals = "uniform"
speed = 13.0
[[flows]]
id = "E"
from = "E2C"
to = "C2W"
rate = 700.0
arrivals = "uniform"
speed = 13.0
[[flows]]
id = "W"
from = "W2C"
to = "C2E"
rate = 700.0
arrivals = "uniform"
speed = 13.0
[controller]
condition = "braid"
[run]
seed = 1
warmup = 0.0
duration = 300.0
"""


@pytest.mark.slow
def test_a_car_at_its_line_gets_its_turn_against_regular_cross_streams(tmp_path: Path):
    """Regular through streams at 13 m/s, 700 veh/h from each of four
    approaches (a car every 5.1 s; the junction near its capacity): no car
    stands much longer than ``wait_after`` and a batch's clearing, where before
    an approach's first car stood for minutes (each car of the cross streams,
    slowing for the standing one, came within a second of the entry and so
    went first) and the approach was starved."""
    scenario = tmp_path / "regular_cross.toml"
    scenario.write_text(LAYOUT)
    out = tmp_path / "out"
    assert cli.main(["run", str(scenario), "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    assert m["stand_max_s"] <= 45.0, m["stand_max_s"]
    assert m["starved_vehicles"] == 0
    hits = {k: v for k, v in m.items() if "collisions_per_1000." in k and v}
    assert not hits, hits
    for a in ("N2C", "E2C", "S2C", "W2C"):  # every approach is served
        assert m[f"approach.{a}.throughput_veh_h"] >= 0.8 * m[f"approach.{a}.demand_veh_h"], a


@pytest.mark.slow
def test_every_approach_gets_a_fair_share_above_capacity(tmp_path: Path):
    """Regular through streams at 1,500 veh/h from each of four approaches
    (6,000 offered, far over what one lane each way carries): the junction
    stays busy, no pair of streams keeps it, and every approach gets at least
    20 % of the served flow (a quarter is the even split), no car starved."""
    text = LAYOUT.replace("rate = 700.0", "rate = 1500.0").replace("regular_cross", "overload")
    text = text.replace("warmup = 0.0", "warmup = 30.0").replace(
        "duration = 300.0", "duration = 90.0"
    )
    scenario = tmp_path / "overload.toml"
    scenario.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["run", str(scenario), "--out", str(out)]) == 0
    m = json.loads((out / "measures.json").read_text())
    served = {a: m[f"approach.{a}.throughput_veh_h"] for a in ("N2C", "E2C", "S2C", "W2C")}
    total = sum(served.values())
    assert total >= 3400.0, served  # issue 34's mark above capacity
    for a, veh_h in served.items():
        assert veh_h >= 0.2 * total, (a, served)
    assert m["starved_vehicles"] == 0 and m["locks"] == 0
    hits = {k: v for k, v in m.items() if "collisions_per_1000." in k and v}
    assert not hits, hits
