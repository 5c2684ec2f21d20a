"""Trajectories streamed to disk in chunks (sumo_net.spool, the Recorder's
spool): the same table and the same measures as in memory."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sumo_net.recorder import TYPES, Recorder
from sumo_net.spool import read_chunks, read_grouped, spool_suffix

ROOT = Path(__file__).resolve().parents[1]


def _steps(rec: Recorder, steps: int) -> None:
    rng = np.random.default_rng(3)
    ids = [f"v{k}" for k in range(5)]
    for k in range(steps):
        live = ids[: 1 + k % 5]
        codes = rec.codes(tuple(live))
        n = len(live)
        rec.record(
            round(0.1 * k, 9),
            codes,
            [float(x) for x in rng.uniform(0, 9, n)],
            pos=rng.normal(size=(n, 2)),
            heading=rng.uniform(-3, 3, n),
            speed=rng.uniform(0, 9, n),
            s=rng.uniform(0, 90, n),
            zone=(rng.uniform(size=n) > 0.5).view(np.int8),
        )


def test_a_spooled_table_reads_back_as_the_in_memory_one(tmp_path):
    whole = Recorder()
    _steps(whole, 53)
    spooled = Recorder(spool=tmp_path / f"t{spool_suffix()}", chunk_steps=10)
    _steps(spooled, 53)
    assert spooled.table().empty  # written out, nothing kept
    chunks = list(read_chunks(tmp_path / f"t{spool_suffix()}", TYPES, rows=20))
    assert len(chunks) > 1 and all(len(c) <= 20 for c in chunks)  # read back in chunks
    back = pd.concat(chunks, ignore_index=True)
    want = whole.table()
    pd.testing.assert_frame_equal(back, want, check_dtype=False)
    assert back.zone.dtype == np.int8 and back.vehicle.tolist() == want.vehicle.tolist()
    assert list(read_chunks(tmp_path / "none.csv")) == []


@pytest.mark.parametrize("rows", [1, 2, 3, 7, 20])
def test_grouped_chunks_never_split_a_step(tmp_path, rows):
    rec = Recorder(spool=tmp_path / f"t{spool_suffix()}", chunk_steps=10)
    _steps(rec, 53)  # 1..5 vehicles a step
    rec.table()  # flushes and closes the spool
    path = tmp_path / f"t{spool_suffix()}"
    chunks = list(read_grouped(path, "time", TYPES, rows=rows))
    seen = [set(c.time) for c in chunks]
    assert all(a.isdisjoint(b) for k, a in enumerate(seen) for b in seen[k + 1 :])
    if rows == 1:
        assert len(chunks) == 53  # one step each
    assert len(chunks) > 1
    back = pd.concat(chunks, ignore_index=True)
    pd.testing.assert_frame_equal(back, pd.concat(read_chunks(path, TYPES), ignore_index=True))


@pytest.mark.slow
def test_a_streamed_run_measures_what_an_in_memory_run_measures(tmp_path, monkeypatch):
    from sumo_net.study import experiment
    from sumo_net.study.scenario import load_scenario

    sc = load_scenario(ROOT / "scenarios" / "demand" / "turning_300.toml")
    exp = sc.experiment(0)
    exp = replace(exp, setup=replace(exp.setup, warmup=10.0, duration=60.0))
    streamed = experiment.run_experiment(exp, "SUMO-priority")
    monkeypatch.setattr(experiment, "STREAM_TRAJECTORIES", False)
    whole = experiment.run_experiment(exp, "SUMO-priority")
    assert not streamed.failed and not whole.failed
    skip = {"wall_time"}
    a = {k: v for k, v in streamed.row.items() if k not in skip}
    b = {k: v for k, v in whole.row.items() if k not in skip}
    assert a.keys() == b.keys()
    differ = [k for k in a if str(a[k]) != str(b[k])]
    assert differ == [] and any(k.startswith("queue_max.") and a[k] > 0 for k in a)
