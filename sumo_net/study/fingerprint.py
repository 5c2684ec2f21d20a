"""What produced a stored row, as one hash: a sweep resumes a row only when the
same inputs would produce it again.

A task's fingerprint covers the scenario file's bytes and the overrides its
reference carries (``path#...``: an evaluation's or a capacity run's ``[run]``
and ``[sweep]``), the bytes of every file the scenario names (network, route
files, SUMO configuration), the condition's name and version (a recipe's
parameters are its version's, a scenario's own ``[controller.params]`` are in
its bytes) and the experiment's index. Editing a sweep's values, a flow or the
network under the same scenario name therefore makes the old rows stale.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

from . import conditions
from .scenario import load_scenario_ref


def inputs_hash(ref: str) -> str:
    """sha256 (hex) of a scenario reference's file, overrides and named files,
    read now (not cached: a file edited between two sweeps of one process is
    another input)."""
    path, _, spec = ref.partition("#")
    h = hashlib.sha256(Path(path).read_bytes())
    h.update(b"\0" + spec.encode())
    net = load_scenario_ref(ref).network
    for named in (net.path, *net.routes, net.sumocfg):
        if named:
            h.update(b"\0" + Path(named).read_bytes())
    return h.hexdigest()


def task_fingerprint(ref: str, condition: str, index: int, inputs: str | None = None) -> str:
    """The fingerprint (hex, 24 characters) of experiment ``index`` of scenario
    reference ``ref`` under ``condition`` (module docstring); ``inputs``: the
    reference's :func:`inputs_hash` when already known."""
    h = hashlib.sha256((inputs or inputs_hash(ref)).encode())
    h.update(f"\0{condition}\0{conditions.version_of(condition)}\0{int(index)}".encode())
    return h.hexdigest()[:24]


def fingerprints(tasks: Iterable[tuple[str, str, str, int]]) -> dict[tuple[str, str, int], str]:
    """Every task's fingerprint, keyed (scenario name, condition, index); each
    scenario reference is read and hashed once."""
    hashes: dict[str, str] = {}
    out = {}
    for name, ref, cond, idx in tasks:
        if ref not in hashes:
            hashes[ref] = inputs_hash(ref)
        out[(name, cond, idx)] = task_fingerprint(ref, cond, idx, hashes[ref])
    return out
