"""braid-junctions evaluate: suites, their tasks, the summary and verdicts, the soak."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from sumo_net.study import cli
from sumo_net.study.evaluate import (
    load_suite,
    poisson_upper,
    suite_path,
    suite_tasks,
    summarize,
)
from sumo_net.study.scenario_types import ScenarioError

ROOT = Path(__file__).resolve().parents[1]


def _suite(tmp_path: Path, body: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(body)
    return p


TINY = f"""
name = "tiny"
description = "a test suite"
baselines = ["SUMO-priority"]
[[case]]
scenario = "{ROOT}/scenarios/turning/t2.toml"
every = 216
[[case]]
scenario = "{ROOT}/scenarios/demand/turning_300.toml"
warmup = 5.0
duration = 20.0
"""


def test_the_shipped_suites_load_and_name_their_cases():
    for name in ("quick", "full", "soak"):
        s = load_suite(suite_path(name, ROOT))
        assert s.cases and s.name == name
    assert load_suite(suite_path("soak", ROOT)).vehicles == 100_000


@pytest.mark.parametrize(
    "body, fragment",
    [
        ("[[case]]\nevery = 2\n", "'scenario'"),
        ('[[case]]\nscenario = "nowhere.toml"\n', "not found"),
        (f'[[case]]\nscenario = "{ROOT}/scenarios/s3.toml"\nevery = 0\n', "every must be"),
        (f'[[case]]\nscenario = "{ROOT}/scenarios/s3.toml"\nspeed = 3\n', "unknown key"),
        (f'colour = 1\n[[case]]\nscenario = "{ROOT}/scenarios/s3.toml"\n', "unknown key"),
        ("", "at least one"),
    ],
)
def test_a_bad_suite_is_refused_naming_the_file_and_key(tmp_path, body, fragment):
    p = _suite(tmp_path, body)
    with pytest.raises(ScenarioError, match=fragment) as exc:
        load_suite(p)
    assert str(p) in str(exc.value)


def test_seeds_replace_a_flows_repeats_and_batches_take_new_seeds(tmp_path):
    s = load_suite(_suite(tmp_path, TINY))
    one = suite_tasks(s, ["braid"])
    assert [t[3] for t in one] == [0, 0]  # T2's first experiment, the flow's seed 0
    three = [t for t in suite_tasks(s, ["braid", "C2"], seeds=3) if t[0] == "turning_300"]
    assert sorted({t[3] for t in three}) == [0, 1, 2] and len(three) == 6
    later = [t for t in suite_tasks(s, ["braid"], 2, first_seed=3) if t[0] == "turning_300"]
    assert [t[3] for t in later] == [3, 4]
    assert all("#" in t[1] and "duration=20.0" in t[1] for t in later)
    t2 = [t for t in suite_tasks(s, ["braid"], seeds=3) if t[0] == "T2"]
    assert [t[3] for t in t2] == [0]  # a one-shot protocol is not repeated


def test_the_rule_of_three_and_poisson_bounds():
    assert poisson_upper(0) == pytest.approx(2.9957, abs=1e-3)
    assert poisson_upper(1) == pytest.approx(4.7439, abs=1e-3)
    assert poisson_upper(10) == pytest.approx(17.0, abs=0.05)


def test_verdicts_say_what_was_found_and_where():
    rows = pd.DataFrame(
        {
            "scenario": ["a", "a", "b", "b"],
            "condition": ["braid", "SUMO-priority", "braid", "SUMO-priority"],
            "error": ["", "", "", ""],
            "collisions": [0, 3, 0, 0],
            "locks": [1, 0, 0, 0],
            "starved_vehicles": [0, 0, 2, 5],
            "teleports": [0, 0, 0, 0],
            "speeding_share_braid": [0.0, 0.0, 0.05, 0.0],
            "speeding_worst_braid_mps": [0.0, 0.0, 7.4, 0.0],
            "unobserved": [0, 0, 0, 0],
            "unlocated": [0, 0, 0, 0],
            "braid_vehicles": [10, 0, 20, 0],
            "throughput_veh_h": [100.0, 90.0, 200.0, 210.0],
        }
    )
    table, lines = summarize(rows, "braid")
    text = "\n".join(lines)
    assert "collisions  : clean" in text  # SUMO's collisions are not the driver's
    assert "locks       : FOUND 1 (in a)" in text
    assert "starvation  : FOUND 2 starved cars (in b)" in text
    assert "speeding    : FOUND up to 5.0 % of braid steps, worst +7.4 m/s (in b)" in text
    assert list(table.condition) == ["braid", "SUMO-priority", "braid", "SUMO-priority"]


@pytest.mark.slow
def test_evaluate_runs_a_suite_beside_the_baselines_and_resumes(tmp_path, capsys):
    p = _suite(tmp_path, TINY)
    out = tmp_path / "ev"
    args = ["evaluate", "braid", "--suite", str(p), "--jobs", "2", "--quiet", "--out", str(out)]
    assert cli.main(args) == 0
    text = capsys.readouterr().out
    assert "4 run, 0 failed" in text and "locks       : clean" in text
    df = pd.read_csv(out / "results.csv")
    assert sorted(set(df.condition)) == ["SUMO-priority", "braid"] and len(df) == 4
    table = pd.read_csv(out / "evaluation.csv")
    assert len(table) == 4 and "throughput_veh_h.ci95" in table
    assert "| turning_300 | braid | 1 |" in (out / "evaluation.md").read_text()
    assert cli.main(args) == 2  # the folder holds results: refused without --resume
    assert cli.main([*args, "--resume"]) == 0
    assert "0 run, 0 failed" in capsys.readouterr().out


def test_a_soak_runs_new_seeds_until_enough_braid_vehicles_and_bounds_collisions(
    tmp_path, capsys
):
    body = f"""
name = "tiny-soak"
[[case]]
scenario = "{ROOT}/scenarios/demand/turning_300.toml"
warmup = 5.0
duration = 20.0
"""
    p = _suite(tmp_path, body)
    out = tmp_path / "soak"
    args = ["evaluate", "braid", "--suite", str(p), "--vehicles", "12", "--seeds", "1"]
    assert cli.main([*args, "--jobs", "1", "--quiet", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    df = pd.read_csv(out / "results.csv")
    assert set(df.condition) == {"braid"} and df.braid_vehicles.sum() >= 12
    assert df.braid_vehicles.sum() - df.braid_vehicles.iloc[-1] < 12  # it stopped in time
    assert "soak        : 0 collisions in" in text and "at 95 %" in text
