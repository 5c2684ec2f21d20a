"""The capacity command: demand levels, what counts as served, the files."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from sumo_net.study import cli
from sumo_net.study.capacity import capacities, capacity_tasks, level_table
from sumo_net.study.scenario import load_scenario, load_scenario_ref
from sumo_net.study.scenario_types import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
SHORT = """name = "cap"
[network]
kind = "four_way"
approach_length = 60.0
[[flows]]
id = "S"
from = "S2C"
to = "C2N"
rate = 400.0
[[flows]]
id = "E"
from = "E2C"
to = "C2W"
rate = 200.0
[run]
seed = 3
warmup = 10.0
duration = 40.0
"""


def _rows(cond, scale, offered, served, delay, worst=1.0, starved=0, saturated=False):
    return {
        "condition": cond,
        "scale": scale,
        "offered_veh_h": offered,
        "served_veh_h": served,
        "delay_s": delay,
        "worst_served_share": worst,
        "worst_share_of_all": 0.25,
        "saturated": saturated,
        "stand_max_s": 10.0,
        "starved": starved,
        "collisions": 0,
    }


def test_a_level_is_served_only_with_bounded_delay_and_every_approach_served():
    rows = pd.DataFrame(
        [
            _rows("a", 0.5, 1000, 1000, 5.0),
            _rows("a", 1.0, 2000, 1990, 20.0),
            _rows("a", 1.5, 3000, 2400, 90.0),  # saturated: served 80 %, delay 90 s
            _rows("a", 2.0, 4000, 3900, 10.0),  # above an unserved level: not counted
            _rows("b", 0.5, 1000, 1000, 5.0),
            _rows("b", 1.0, 2000, 2000, 10.0, worst=0.5),  # one approach half served
            _rows("c", 0.5, 1000, 1000, 5.0, starved=1),
            _rows("d", 0.5, 1000, 1000, 5.0),
            _rows("d", 1.0, 2000, 1990, 20.0, saturated=True),  # its backlog grew
        ]
    )
    t = level_table(rows, delay_bound=35.0)
    assert t.served.tolist() == [True, True, False, True, True, False, False, True, False]
    caps = capacities(t).set_index("condition")
    assert caps.capacity_veh_h.to_dict() == {"a": 2000.0, "b": 1000.0, "c": 0.0, "d": 1000.0}
    assert caps.loc["a", "most_served_veh_h"] == 3900.0
    assert not caps.above_every_level.any()


def test_levels_scale_every_flow_and_replace_the_files_sweep(tmp_path):
    p = tmp_path / "cap.toml"
    p.write_text(SHORT)
    sc = load_scenario(p)
    tasks = capacity_tasks(sc, ["SUMO-priority"], [0.5, 2.0], seeds=2)
    assert [t[3] for t in tasks] == [0, 1, 2, 3]
    again = load_scenario_ref(tasks[0][1])
    assert again.size == 4
    rates = [[f.rate for f in again.experiment(i).flows] for i in range(4)]
    assert rates == [[200.0, 100.0]] * 2 + [[800.0, 400.0]] * 2
    with pytest.raises(ScenarioError, match=r"flows\.\*\.scale"):
        bad = SHORT + '[sweep]\n"flows.*.scale" = [1.0, -1.0]\n'
        p.write_text(bad)
        load_scenario(p)
    with pytest.raises(ValueError, match="has none"):  # one-shot cars only
        capacity_tasks(load_scenario(ROOT / "scenarios" / "s1.toml"), ["C2"], [1.0], seeds=1)


def test_the_capacity_command_writes_the_table_and_figure(tmp_path, capsys):
    p = tmp_path / "cap.toml"
    p.write_text(SHORT)
    out = tmp_path / "out"
    args = ["capacity", str(p), "--conditions", "SUMO-priority", "--scales", "1,0.5"]
    assert cli.main([*args, "--seeds", "1", "--jobs", "1", "--quiet", "--out", str(out)]) == 0
    t = pd.read_csv(out / "capacity.csv")
    assert t.scale.tolist() == [0.5, 1.0]
    assert t.offered_veh_h.tolist() == pytest.approx([300.0, 600.0])
    assert (out / "capacity.png").stat().st_size > 0
    text = capsys.readouterr().out
    assert "Capacity (delay at most 35 s" in text and "SUMO-priority:" in text
    assert cli.main([*args, "--scales", "0,1", "--out", str(out)]) == 2
