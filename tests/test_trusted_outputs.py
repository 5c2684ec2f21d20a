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
