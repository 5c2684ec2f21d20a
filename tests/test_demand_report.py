"""The demand study's report from rows alone (no SUMO): layouts, intervals
over seeds, and the paper's one-shot measures kept to one-shot rows."""

import math

import pandas as pd
import pytest

from sumo_net.study.demand_report import demand_markdown, demand_summary, family
from sumo_net.study.report import one_shot_rows


def _row(scenario: str, condition: str, rate: float, seed: int, delay: float) -> dict:
    return {
        "scenario": scenario,
        "condition": condition,
        "seed": seed,
        "error": "",
        "demand_veh_h": 2 * rate,
        "demand_veh_h_per_approach": rate,
        "throughput_veh_h": 2 * rate - seed,
        "control_delay_mean_s": delay,
        "delay_mean_s": delay,
        "approach.S2C.demand_veh_h": rate,
        "approach.S2C.control_delay_mean_s": delay,
        "approach.N2C.demand_veh_h": 0.0,
        "turn.left.control_delay_mean_s": 2 * delay,
    }


def test_layout_families_join_demand_levels_of_one_layout():
    assert family("turning_600") == "turning"
    assert family("saturated_700") == "saturated"
    assert family("flows") == "flows" and family("s1_a") == "s1_a"
    assert family("rate_2.5") == "rate"


def test_demand_summary_gives_means_and_intervals_per_layout_and_level():
    rows = [_row("turning_300", "braid", 300, s, d) for s, d in ((1, 1.0), (2, 3.0))]
    rows += [_row("turning_600", "braid", 600, 1, 5.0)]
    rows += [_row("saturated_600", "braid", 600, 1, 50.0)]  # another layout, same level
    table = demand_summary(pd.DataFrame(rows))
    assert list(zip(table.family, table.demand_veh_h_per_approach, strict=True)) == [
        ("saturated", 600.0),
        ("turning", 300.0),
        ("turning", 600.0),
    ]
    t300 = table[(table.family == "turning") & (table.demand_veh_h_per_approach == 300)].iloc[0]
    assert t300.runs == 2 and t300.control_delay_mean_s == pytest.approx(2.0)
    # 1.96 standard errors of (1, 3): std sqrt(2), over sqrt(2) runs
    assert t300["control_delay_mean_s.ci95"] == pytest.approx(1.96)
    assert t300["approach.S2C.control_delay_mean_s"] == pytest.approx(2.0)
    assert t300["turn.left.control_delay_mean_s"] == pytest.approx(4.0)
    t600 = table[table.family == "turning"].iloc[1]
    assert math.isnan(t600["control_delay_mean_s.ci95"])  # one run: no interval
    md = demand_markdown(table)
    assert "| turning | braid | 300 | 2 | 598 ± 1 | 2.0 ± 2.0 |" in md


def test_one_shot_rows_leave_out_flows_and_networks():
    df = pd.DataFrame(
        {
            "scenario": ["S1", "turning_300", "town"],
            "demand_veh_h": [math.nan, 600.0, 300.0],
            "junctions_controlled": [math.nan, math.nan, 12.0],
        }
    )
    assert list(one_shot_rows(df).scenario) == ["S1"]


def test_levels_of_a_pedestrian_study_are_their_people_and_get_a_table_and_figure(tmp_path):
    from sumo_net.study.people_report import people_figures, people_markdown, people_rows

    rows = []
    for walk, delay in ((100, 4.6), (200, 4.8), (400, 6.0)):
        for seed in (1, 2):
            r = _row(f"zebra_{walk}", "braid", 300, seed, 30.0 + walk / 10)
            r.update(ped_demand_h_per_flow=float(walk), ped_delay_mean_s=delay + seed / 10)
            r.update(kerb_wait_max_s=1.0, ped_collisions=0, ped_collisions_sumo=seed - 1)
            rows.append(r)
    rows.append(_row("turning_300", "braid", 300, 1, 9.0))  # no people: not in their table
    table = demand_summary(pd.DataFrame(rows))
    # one vehicle level, three people levels: three rows, not one mixing them
    zebra = table[table.family == "zebra"]
    assert list(zebra.ped_demand_h_per_flow) == [100.0, 200.0, 400.0]
    assert list(zebra.runs) == [2, 2, 2]
    assert zebra.ped_delay_mean_s.tolist() == pytest.approx([4.75, 4.95, 6.15])
    people = people_rows(table)
    assert set(people.family) == {"zebra"}
    md = people_markdown(people)
    assert md.count("| zebra | braid |") == 3 and "| 400 | 300 |" in md
    assert "| zebra (200 people/h per flow) | braid |" in demand_markdown(table)
    (fig,) = people_figures(people, tmp_path)
    assert fig.name == "people_zebra.png" and fig.stat().st_size > 1000
