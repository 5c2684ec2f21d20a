"""Outputs and sweeps you can trust (issue 35): resuming a sweep reruns what
changed and what failed and reads only rows; bad options, names and output
folders are refused before any work. Each test reproduced a defect first."""

from __future__ import annotations

import json
import stat
from pathlib import Path

import pandas as pd

from sumo_net.study import cli
from sumo_net.study.fingerprint import task_fingerprint
from sumo_net.study.store import load_rows

SMOKE = Path(__file__).resolve().parents[1] / "scenarios" / "smoke.toml"


def _copy(tmp_path: Path, text: str | None = None) -> Path:
    p = tmp_path / "smoke.toml"
    p.write_text(text if text is not None else SMOKE.read_text())
    return p


def _sweep(scenario: Path, out: Path, *extra: str) -> int:
    args = ["sweep", str(scenario), "--conditions", "C1", "--out", str(out), "--quiet"]
    return cli.main([*args, "--jobs", "1", *extra])


def test_a_sweep_edited_under_the_same_name_is_rerun_on_resume(tmp_path, capsys):
    sc, out = _copy(tmp_path), tmp_path / "out"
    assert _sweep(sc, out) == 0
    before = pd.read_csv(out / "results.csv")
    assert before["speed_v1"].tolist() == [8.0, 9.0]
    sc.write_text(sc.read_text().replace("[8.0, 9.0]", "[6.0, 7.0]"))
    capsys.readouterr()
    assert _sweep(sc, out, "--resume") == 0
    assert "2 run (2 replacing stored rows" in capsys.readouterr().out
    after = pd.read_csv(out / "results.csv")
    assert after["speed_v1"].tolist() == [6.0, 7.0]  # not the old numbers
    assert _sweep(sc, out, "--resume") == 0  # nothing changed: nothing to do
    assert "0 run, 2 already done" in capsys.readouterr().out


def test_a_failed_experiment_is_retried_on_resume(tmp_path, capsys, monkeypatch):
    import sumo_net.study.experiment as ex

    real = ex.run

    def flaky(junction, specs, config, **kw):
        if specs[0].depart_speed == 9.0:
            raise RuntimeError("injected SUMO failure")
        return real(junction, specs, config, **kw)

    sc, out = _copy(tmp_path), tmp_path / "out"
    monkeypatch.setattr(ex, "run", flaky)
    assert _sweep(sc, out) == 1
    assert load_rows(out).error.fillna("").astype(bool).sum() == 1
    monkeypatch.setattr(ex, "run", real)  # the cause is gone
    capsys.readouterr()
    assert _sweep(sc, out, "--resume") == 0
    assert "1 run (1 replacing stored rows" in capsys.readouterr().out
    assert not load_rows(out).error.fillna("").astype(bool).any()


def test_a_broken_row_file_is_not_a_result(tmp_path, capsys):
    sc, out = _copy(tmp_path), tmp_path / "out"
    assert _sweep(sc, out) == 0
    files = sorted((out / "rows").glob("*/*/*.json"))
    files[0].write_text("{}")
    files[1].write_text('{"scenario": "smoke", "condi')  # truncated
    df = load_rows(out)  # read with a warning each, no traceback
    assert df.empty
    capsys.readouterr()
    assert _sweep(sc, out, "--resume") == 0
    assert "2 run (2 replacing" in capsys.readouterr().out
    res = pd.read_csv(out / "results.csv")
    assert res["index"].tolist() == [0, 1] and res["index"].dtype.kind == "i"
    assert all(json.loads(f.read_text())["fingerprint"] for f in files)


def test_rows_and_results_are_as_readable_as_the_other_outputs(tmp_path):
    sc, out = _copy(tmp_path), tmp_path / "out"
    assert _sweep(sc, out) == 0
    for f in [out / "results.csv", *(out / "rows").glob("*/*/*.json")]:
        assert stat.S_IMODE(f.stat().st_mode) & 0o044 == 0o044, f  # group and others read


def test_the_fingerprint_follows_the_inputs(tmp_path):
    sc = _copy(tmp_path)
    a = task_fingerprint(str(sc), "C1", 0)
    assert a == task_fingerprint(str(sc), "C1", 0)
    assert a != task_fingerprint(str(sc), "C2", 0)
    assert a != task_fingerprint(str(sc), "C1", 1)
    assert a != task_fingerprint(f"{sc}#duration=10.0", "C1", 0)


def test_sweep_options_that_would_do_something_else_are_refused(tmp_path, capsys):
    """Exit 2 and one line naming the option, before anything runs: no worker
    count below 1, no limit below 1, no condition named twice or left empty
    (``C2,,C2`` ran everything twice), the singular option named as such."""
    out = tmp_path / "out"
    cases = {
        ("--jobs", "0"): "--jobs must be >= 1",
        ("--jobs", "-2"): "--jobs must be >= 1",
        ("--limit", "0"): "--limit must be >= 1",
        ("--limit", "-1"): "--limit must be >= 1",
    }
    for extra, message in cases.items():
        assert cli.main(["sweep", str(SMOKE), "--out", str(out), *extra]) == 2, extra
        assert message in capsys.readouterr().err
    assert cli.main(["sweep", str(SMOKE), "--conditions", "C2,,C2", "--out", str(out)]) == 2
    assert "has an empty item" in capsys.readouterr().err
    assert cli.main(["sweep", str(SMOKE), "--conditions", "C2,C1,C2", "--out", str(out)]) == 2
    assert "C2 named twice" in capsys.readouterr().err
    assert cli.main(["run", str(SMOKE), "--condition", "c2", "--out", str(out)]) == 2
    assert "--condition: 'c2' is not a condition" in capsys.readouterr().err
    assert cli.main(["evaluate", "C1,C2", "--out", str(out)]) == 2
    assert "name one driver" in capsys.readouterr().err
    assert not out.exists()


def test_report_on_a_sweep_whose_every_run_failed_says_so(tmp_path, capsys, monkeypatch):
    import sumo_net.study.experiment as ex

    def broken(junction, specs, config, **kw):
        raise RuntimeError("injected SUMO failure")

    monkeypatch.setattr(ex, "run", broken)
    sc, out = _copy(tmp_path), tmp_path / "out"
    assert _sweep(sc, out) == 1
    assert cli.main(["report", str(out)]) == 1  # failures, and no traceback
    assert "| smoke | C1 | 0 | 2 |" in capsys.readouterr().out


def test_an_output_folder_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("not a folder")
    assert cli.main(["run", str(SMOKE), "--out", str(f)]) == 2
    assert "is a file; give a folder" in capsys.readouterr().err
    assert cli.main(["sweep", str(SMOKE), "--out", str(f), "--jobs", "1", "--quiet"]) == 2
    assert "is a file; give a folder" in capsys.readouterr().err
    under = f / "below"  # a folder below a file cannot be made either
    assert cli.main(["run", str(SMOKE), "--out", str(under)]) == 2
    assert "not a writable folder" in capsys.readouterr().err
    assert f.read_text() == "not a folder"


def test_a_scenario_name_cannot_put_results_outside_the_folder(tmp_path):
    from sumo_net.study.scenario import load_scenario
    from sumo_net.study.scenario_types import ScenarioError

    for name in ("../up", "/etc/x", "a/b", ".hidden"):
        p = _copy(tmp_path, SMOKE.read_text().replace('name = "smoke"', f"name = {name!r}"))
        try:
            load_scenario(p)
        except ScenarioError as exc:
            assert exc.key == "name" and "no '/'" in str(exc), name
        else:
            raise AssertionError(f"name {name!r} was accepted")
    spaced = _copy(tmp_path, SMOKE.read_text().replace('name = "smoke"', 'name = "my smoke"'))
    assert load_scenario(spaced).name == "my smoke"


def test_a_byte_order_mark_and_a_folder_given_as_scenario(tmp_path, capsys):
    from sumo_net.study.scenario import load_scenario

    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + SMOKE.read_bytes())  # as some editors save UTF-8
    assert load_scenario(p).name == "smoke"
    assert cli.main(["run", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "is a folder; give a scenario file" in capsys.readouterr().err


def test_a_run_into_a_used_folder_keeps_no_earlier_runs_outputs(tmp_path, capsys):
    """A network run's map and per-junction table stayed beside a later
    junction run's outputs in the same folder, without a word."""
    import os

    out = tmp_path / "out"
    out.mkdir()
    for name in ("map.png", "junctions.csv", "notes.txt"):
        (out / name).write_text("an earlier run's")
        os.utime(out / name, (1e9, 1e9))
    assert cli.main(["run", str(SMOKE), "--condition", "C1", "--out", str(out)]) == 0
    assert "removed                : junctions.csv, map.png" in capsys.readouterr().out
    assert not (out / "map.png").exists() and not (out / "junctions.csv").exists()
    assert (out / "notes.txt").read_text() == "an earlier run's"  # not a run output
    assert (out / "measures.json").is_file() and (out / "run.json").is_file()


def test_a_run_in_which_no_vehicle_is_due_ends_cleanly(tmp_path, capsys):
    """Every rate 0: it failed with an internal FileNotFoundError (the empty
    trajectory spool) and left a temporary file behind."""
    text = SMOKE.read_text().split("[[vehicles]]")[0]
    text += '[[flows]]\nid = "S"\nfrom = "S2C"\nto = "C2N"\nrate = 0.0\n[run]\nduration = 10.0\n'
    sc = _copy(tmp_path, text)
    out = tmp_path / "out"
    assert cli.main(["run", str(sc), "--condition", "SUMO-priority", "--out", str(out)]) == 0
    assert "vehicles               : 0 braid, 0 SUMO" in capsys.readouterr().out
    assert json.loads((out / "measures.json").read_text())["vehicles_due"] == 0


def test_a_route_file_sumo_refuses_is_bad_input_in_a_parallel_sweep(tmp_path, capsys):
    """SUMO's refusal could not cross the process pool (its exception did not
    unpickle): the pool broke with a traceback of every worker and exit 1."""
    (tmp_path / "bad.rou.xml").write_text(
        '<routes><vehicle id="x" depart="0"><route edges="S2C NOPE"/></vehicle></routes>'
    )
    text = SMOKE.read_text().split("[[vehicles]]")[0]
    text += 'routes = ["bad.rou.xml"]\n[controller]\ncondition = "C1"\n[run]\nduration = 5.0\n'
    sc = tmp_path / "routes.toml"
    sc.write_text(text)
    args = ["sweep", str(sc), "--out", str(tmp_path / "o"), "--jobs", "2", "--quiet"]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert "bad.rou.xml" in err and "'NOPE'" in err and "Traceback" not in err


def test_a_sweep_too_large_to_hold_is_refused_before_anything_runs(tmp_path):
    from sumo_net.study.scenario import load_scenario
    from sumo_net.study.scenario_types import ScenarioError
    from sumo_net.study.sweep_spec import MAX_EXPERIMENTS

    huge = '"vehicles.v1.speed" = { start = 5.0, stop = 9.0, count = 1000000000 }'
    p = _copy(tmp_path, SMOKE.read_text().replace('"vehicles.v1.speed" = [8.0, 9.0]', huge))
    try:
        load_scenario(p)
    except ScenarioError as exc:
        assert exc.key.endswith(".count") and str(MAX_EXPERIMENTS) in exc.reason
    else:
        raise AssertionError("a range of 1e9 values was accepted")
    # the product of fields and repeats counts too
    many = SMOKE.read_text().replace("seed = 7", "seed = 7\nrepeats = 60000")
    try:
        load_scenario(_copy(tmp_path, many))
    except ScenarioError as exc:
        assert exc.key == "sweep" and "120,000 experiments" in exc.reason
    else:
        raise AssertionError("120,000 experiments were accepted")


def test_a_run_folder_says_what_produced_it_and_travels(tmp_path, monkeypatch, capsys):
    """run.json held the network path relative to where the run started (so
    ``animate`` from elsewhere failed) and recorded no provenance."""
    from sumo_net.build import build_four_way
    from sumo_net.study.fingerprint import inputs_hash

    # the user's own network file, named relative to the scenario
    (tmp_path / "my.net.xml").write_bytes(build_four_way().read_bytes())
    text = SMOKE.read_text().replace('kind = "four_way"', 'kind = "file"\npath = "my.net.xml"')
    sc = _copy(tmp_path, text)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "smoke.toml", "--condition", "C1", "--out", "rel"]) == 0
    info = json.loads((tmp_path / "rel" / "run.json").read_text())
    assert Path(info["net"]).is_absolute() and Path(info["net"]).is_file()
    assert info["scenario_file"] == str(sc.resolve())
    assert info["scenario_sha256"] == inputs_hash(str(sc.resolve()))
    assert (info["condition"], info["index"]) == ("C1", 0) and isinstance(info["seed"], int)
    assert info["condition_version"] and info["sweep_values"] == {"vehicles.v1.speed": 8.0}
    assert set(info["versions"]) == {"braid-junctions", "sumo", "libsumo", "python"}
    assert info["versions"]["sumo"][0].isdigit()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    capsys.readouterr()
    assert cli.main(["animate", str(tmp_path / "rel"), "--out", "a.gif", "--end", "2"]) == 0
    assert (elsewhere / "a.gif").stat().st_size > 0


def test_parameters_a_sumo_condition_does_not_read_are_said(tmp_path, caplog):
    text = SMOKE.read_text().replace(
        'condition = "C2"', 'condition = "C2"\n[controller.params]\ndelta = 3.0'
    )
    sc = _copy(tmp_path, text)
    out = tmp_path / "o"
    assert cli.main(["run", str(sc), "--condition", "SUMO-priority", "--out", str(out)]) == 0
    assert "controller.params delta ignored" in caplog.text
    info = json.loads((out / "run.json").read_text())
    assert info["params"] == {} and info["params_ignored"] == {"delta": 3.0}


def test_a_signal_while_a_run_is_written_waits_for_the_folder_to_be_whole():
    """SIGTERM during the write phase left a partial run folder (exit 143)."""
    import os
    import signal

    written = []
    try:
        with cli.signals_held():
            os.kill(os.getpid(), signal.SIGTERM)
            written.append("every output")  # reached: the signal was held
    except cli.Terminated:
        pass
    else:
        raise AssertionError("the held SIGTERM was dropped")
    assert written == ["every output"]
    assert signal.getsignal(signal.SIGTERM) is not None


def test_a_damaged_cached_network_is_built_again(tmp_path, caplog):
    """A cut net.net.xml in the cache was reported as an error of the scenario
    file that named the network."""
    import xml.etree.ElementTree as ET

    from sumo_net.build import build_four_way

    net = build_four_way(tmp_path)
    whole = net.read_bytes()
    net.write_bytes(whole[:3000])
    again = build_four_way(tmp_path)
    assert "is damaged: building it again" in caplog.text
    assert again == net  # the same network (netconvert's header comment has the time)
    assert ET.tostring(ET.parse(again).getroot()) == ET.tostring(ET.fromstring(whole))
    caplog.clear()
    (net.parent / "net.sha256").unlink()  # a cache from before checksums: kept, checked once
    assert build_four_way(tmp_path) == net and "damaged" not in caplog.text
    assert (net.parent / "net.sha256").is_file()


def test_random_streams_follow_the_names_as_the_readme_says():
    """The README's 'Randomness': an experiment's seed derives from the
    scenario's name, base seed and index; a flow's draw from that seed and the
    flow's id, so renaming one flow leaves every other flow's arrivals alone."""
    from sumo_net.demand import arrivals
    from sumo_net.study.scenario_types import experiment_seed

    assert experiment_seed("a", 1, 0) == experiment_seed("a", 1, 0)
    assert experiment_seed("a", 1, 0) != experiment_seed("b", 1, 0)
    kw = {"rate": 600.0, "begin": 0.0, "end": 600.0, "process": "poisson", "shares": [1.0]}
    s = experiment_seed("a", 1, 0)
    assert arrivals("S", seed=s, **kw) == arrivals("S", seed=s, **kw)
    assert arrivals("S", seed=s, **kw)[0] != arrivals("S2", seed=s, **kw)[0]
