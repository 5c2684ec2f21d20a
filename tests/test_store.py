"""A sweep's store (sumo_net.study.store): rows, and the collisions and people
touched of each run beside them, consolidated into one table each. Pure
files: no SUMO."""

from __future__ import annotations

import pandas as pd

from sumo_net.study.experiment import Outcome
from sumo_net.study.store import consolidate, store_outcome


def _outcome(index: int, hits: int) -> Outcome:
    row = {"scenario": "zebra", "condition": "braid", "index": index, "collided": False}
    touched = pd.DataFrame(
        [[f"v{k}", f"p{k}", 10.0 + k, 1.0, 2.0, 3.5, "ours"] for k in range(hits)],
        columns=["vehicle", "person", "time", "x", "y", "speed", "source"],
    )
    none = pd.DataFrame(columns=["source", "a", "b", "time", "x", "y", "kind"])
    return Outcome(row, events={"collisions": none, "people_hits": touched})


def test_a_sweep_keeps_every_person_touched_beside_its_rows(tmp_path):
    for index, hits in ((0, 2), (1, 0), (2, 1)):
        store_outcome(tmp_path, _outcome(index, hits))
    assert consolidate(tmp_path) == tmp_path / "results.csv"
    touched = pd.read_csv(tmp_path / "people_hits.csv")
    assert list(touched.columns[:4]) == ["scenario", "condition", "index", "vehicle"]
    assert list(touched["index"]) == [0, 0, 2] and list(touched.person) == ["p0", "p1", "p0"]
    assert not (tmp_path / "collisions.csv").exists()  # no run had one
    assert not (tmp_path / "events/zebra/braid/000001.people_hits.csv").exists()

    # a row run again without touches leaves none of its old ones behind
    store_outcome(tmp_path, _outcome(0, 0))
    store_outcome(tmp_path, _outcome(2, 0))
    consolidate(tmp_path)
    assert not (tmp_path / "people_hits.csv").exists()
    assert len(pd.read_csv(tmp_path / "results.csv")) == 3
