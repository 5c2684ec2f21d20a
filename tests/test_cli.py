"""Scenario files, the command line, resumable sweeps and the report, end to end
on the smoke scenario (real SUMO)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from sumo_net.study import cli
from sumo_net.study.networks import check_network
from sumo_net.study.scenario import ScenarioError, load_scenario
from sumo_net.study.store import load_rows
from sumo_net.study.sweep import run_tasks

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "scenarios" / "smoke.toml"
METRICS = [
    "scenario",
    "condition",
    "index",
    "seed",
    "collided",
    "collisions",
    "max_time_to_destination",
    "timeout",
    "braid",
    "decisions",
    "chose_low",
]


def test_shipped_scenarios_are_valid():
    sizes = {}
    for f in sorted((ROOT / "scenarios").glob("*.toml")):
        sc = load_scenario(f)
        sizes[sc.name] = sc.size
    assert sizes["S1"] == 144 and sizes["S2"] == 125 and sizes["S3"] == 81
    assert sizes["S1i"] == 144 and sizes["S3i"] == 81 and sizes["smoke"] == 2
    s3 = load_scenario(ROOT / "scenarios" / "s3.toml")
    e = s3.experiment(80)
    assert [v.speed for v in e.vehicles] == [10.0, 10.0, 10.0, 10.0]
    assert s3.experiment(1).vehicles[3].speed == 7.5
    assert e.seed == s3.experiment(80).seed != s3.experiment(79).seed
    si = load_scenario(ROOT / "scenarios" / "s2_inattentive.toml")
    assert [v.inattentive for v in si.vehicles] == [True, False, False]


def _write(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


BASE = """
[[vehicles]]
from = "S2C"
to = "C2N"
"""


@pytest.mark.parametrize(
    "text, fragment",
    [
        (BASE + "\n[run]\nseeed = 1\n", "run.seeed: unknown key; allowed: duration, repeats, seed"),
        (BASE + "\n[run]\ntime_limit = 'long'\n", "run.time_limit: must be a number"),
        (BASE + "\n[run]\ntime_limit = -3\n", "run.time_limit: -3 is out of range"),
        (BASE.replace("C2N", "C2X"), "no movement S2C->C2X"),
        (BASE + "\n[controller]\ncondition = 'Cx'\n", "controller.condition: 'Cx' is not allowed"),
        (BASE + "\n[controller.params]\nw = 3.0\n", "controller.params: BraidConfig: w"),
        (BASE + "\n[sweep]\n'vehicles.v9.speed' = [5, 6]\n", "vehicles.<id>.speed"),
        (BASE + "\n[sweep]\n'vehicles.v1.speed' = {start = 5, count = 3}\n", "stop: missing"),
        ("name = 'x'\n", "vehicles: must be a non-empty array"),
        (BASE + "\n[network]\nkind = 'file'\npath = 'nope.net.xml'\n", "network.path"),
        ("this is = not toml =", "not valid TOML"),
    ],
)
def test_validation_messages_name_file_and_key(tmp_path, capsys, text, fragment):
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError, match=re.escape(fragment)):
        check_network(load_scenario(p))
    out = tmp_path / "out"
    assert cli.main(["run", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(p) in err and "Traceback" not in err
    assert not out.exists()  # nothing written


def test_missing_scenario_file(tmp_path, capsys):
    assert cli.main(["sweep", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in capsys.readouterr().err


@pytest.mark.slow
def test_run_prints_a_summary(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", str(SMOKE), "--condition", "C1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "collisions" in text and "v1-v2" in text  # equal speeds, equal distances
    assert "max time to destination: 13.4 s" in text
    assert "braid from v1's view" in text
    assert (out / "spacetime.png").stat().st_size > 1000
    assert (out / "trajectories.csv").is_file()
    hits = pd.read_csv(out / "collisions.csv")  # the pairs behind the counts
    ours = hits[hits.source == "ours"]
    assert len(ours) == 1 and {ours.a.iloc[0], ours.b.iloc[0]} == {"v1", "v2"}
    assert set(hits.source) <= {"ours", "sumo"} and ours.time.iloc[0] > 0
    assert set(ours.a_controller) == {"braid:C1"}
    assert "locks                  : 0" in text  # the monitors' verdicts
    # report on a run folder prints its summary again from what it wrote
    assert cli.main(["report", str(out)]) == 0
    again = capsys.readouterr().out
    assert "scenario smoke" in again and "locks                  : 0" in again


@pytest.mark.slow
def test_run_writes_every_decision(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", str(SMOKE), "--condition", "C2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    decisions = pd.read_csv(out / "decisions.csv")
    assert list(decisions.columns) == [
        "vehicle", "time", "wall_ms", "vehicles_modelled", "rollouts", "exact"
    ]  # fmt: skip
    n = int(text.split("braid decisions        : ")[1].split()[0])
    assert len(decisions) == n > 0 and set(decisions.vehicle) <= {"v1", "v2"}
    assert decisions.exact.all() and decisions.vehicles_modelled.between(1, 2).all()
    # the ego's 2 speeds x the other's 3 paths x 2 speeds, 1 option once it is in the box
    pairs = decisions.rollouts[decisions.vehicles_modelled == 2]
    assert set(pairs) <= {2, 4, 12} and 12 in set(pairs)
    assert decisions.time.is_monotonic_increasing


def _metrics(df):
    return df[METRICS].sort_values(["condition", "index"]).reset_index(drop=True)


@pytest.mark.slow
def _sweep(out, *extra):
    """The smoke sweep under C1 and C2 into ``out`` through the command line."""
    return cli.main(
        ["sweep", str(SMOKE), "--conditions", "C1,C2", "--out", str(out), "--quiet", *extra]
    )


@pytest.mark.slow
def test_sweep_resume_jobs_and_report(tmp_path, capsys):
    full, part = tmp_path / "full", tmp_path / "part"
    assert _sweep(full, "--jobs", "2") == 0
    df_full = pd.read_csv(full / "results.csv")
    assert len(df_full) == 4 and set(df_full.condition) == {"C1", "C2"}
    assert _sweep(part, "--limit", "1", "--jobs", "1") == 0  # an interrupted sweep
    assert _sweep(part) == 2  # refuses to redo or overwrite
    assert _sweep(part, "--resume", "--jobs", "1") == 0
    df_part = pd.read_csv(part / "results.csv")
    assert len(df_part) == 4  # each experiment exactly once
    pd.testing.assert_frame_equal(_metrics(df_full), _metrics(df_part))  # same numbers
    assert cli.main(["report", str(part)]) == 0
    text = capsys.readouterr().out
    assert "| smoke | C1 | 2 | 0 | 1.000" in text
    assert (part / "summary.csv").is_file() and (part / "bars_smoke.png").is_file()


def test_failed_experiment_is_recorded_and_sweep_goes_on(tmp_path, monkeypatch):
    import sumo_net.study.experiment as ex

    real = ex.run

    def flaky(junction, specs, config, **kw):
        if specs[0].depart_speed == 9.0:
            raise RuntimeError("injected SUMO failure")
        return real(junction, specs, config, **kw)

    monkeypatch.setattr(ex, "run", flaky)
    sc = load_scenario(SMOKE)
    tasks = [(sc.name, str(SMOKE), "C1", i) for i in range(sc.size)]
    s = run_tasks(tasks, tmp_path, jobs=1, progress=False)
    assert (s.done, s.failed) == (2, 1)
    rows = load_rows(tmp_path)
    assert rows.error.fillna("").str.contains("injected SUMO failure").sum() == 1
    assert rows[rows["index"] == 0].collided.iloc[0]  # the other experiment ran


@pytest.mark.slow
@pytest.mark.leaves_tmp("dask-scratch-space")  # dask's own scratch folder, kept by design
def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    try:
        out = tmp_path / "dask"
        assert _sweep(out, "--executor", "dask", "--scheduler", cluster.scheduler_address) == 0
        local = tmp_path / "local"
        _sweep(local, "--jobs", "1")
        pd.testing.assert_frame_equal(
            _metrics(pd.read_csv(out / "results.csv")), _metrics(pd.read_csv(local / "results.csv"))
        )
    finally:
        cluster.close()


@pytest.mark.slow
def test_example_scenario_runs(tmp_path):
    ex = tmp_path / "example.toml"
    shutil.copy(ROOT / "scenarios" / "example.toml", ex)
    sc = load_scenario(ex)
    assert sc.size == 6 and sc.network.kind == "junction"
    assert cli.main(["run", str(ex), "--index", "5", "--out", str(tmp_path / "o")]) == 0


@pytest.mark.slow
def test_real_network_scenario(tmp_path, sumo_cross_net):
    """A traffic engineer's own network: SUMO's cross example, its signalized
    junction made unsignalized in a copy, run under C2 and a SUMO baseline."""
    net = tmp_path / "cross.net.xml"
    shutil.copy(sumo_cross_net, net)
    sc = tmp_path / "cross.toml"
    sc.write_text("""
name = "cross"
[network]
kind = "file"
path = "cross.net.xml"
junction = "0"
unsignalize = true
[[vehicles]]
from = "1si"
to = "2o"
start = 100.0
speed = 6.0
[[vehicles]]
from = "3si"
to = "4o"
start = 90.0
speed = 8.0
""")
    out = tmp_path / "out"
    assert (
        cli.main(
            [
                "sweep",
                str(sc),
                "--conditions",
                "C2,SUMO-priority",
                "--jobs",
                "1",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 2 and df.error.isna().all() and not df.timeout.any()
    assert not df.collided.any()


def test_sweep_stores_trajectories_when_asked(tmp_path):
    sc = tmp_path / "traj.toml"
    sc.write_text(SMOKE.read_text().replace("[run]", "[outputs]\ntrajectories = true\n\n[run]"))
    out = tmp_path / "out"
    assert (
        cli.main(
            ["sweep", str(sc), "--conditions", "C1", "--jobs", "1", "--out", str(out), "--quiet"]
        )
        == 0
    )
    files = sorted((out / "trajectories" / "smoke" / "C1").glob("*.csv.gz"))
    assert len(files) == 2
    t = pd.read_csv(files[0])
    assert {"time", "vehicle", "x", "y", "s", "zone"} <= set(t.columns) and len(t) > 100
