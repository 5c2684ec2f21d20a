"""The [sweep] table of a scenario: which fields a sweep may set, their values,
and putting one value into a copy of the file's data (validated like the field
it replaces)."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from .scenario_types import ScenarioError, Setup
from .sections import PARAMETERS, setup_of
from .validation import Validator

#: The most experiments one scenario may hold (sweep points times repeats; a
#: range's ``count`` too): beyond it the file is refused before anything is
#: built or run (a range of 1e9 values once filled 24 GB before it was killed).
MAX_EXPERIMENTS = 100_000

#: Sweepable fields: a pattern per kind, checked against the base setup.
_SWEEP_HELP = (
    "sweep fields are 'vehicles.<id>.speed|start|to', 'flows.<id>.rate|begin|end', "
    "'flows.*.rate|begin|end', 'flows.*.scale' (every flow's rate times the value), "
    "'flows.<id>.turns.<name>', 'pedestrians.<id>.rate|begin|end', "
    "'pedestrians.*.rate|begin|end|scale', 'controller.share' or 'controller.params.<name>'"
)


def sweep_of(v: Validator, data: dict, base: Setup) -> tuple:
    """The [sweep] table: (field, values) pairs in file order."""
    sweep = []
    raw_sweep = data.get("sweep", {})
    if not isinstance(raw_sweep, dict):
        raise v.fail("sweep", "must be a table of field = values")
    for key, spec in raw_sweep.items():
        full = f"sweep.{key!r}" if "." in key else f"sweep.{key}"
        parts = key.split(".")
        check = _FIELD_CHECKS.get(parts[0])
        if check is None:
            raise v.fail(full, _SWEEP_HELP)
        why = check(parts, base)
        if why:
            raise v.fail(full, why)
        sweep.append((key, _sweep_values(v, full, spec)))
    return tuple(sweep)


def _vehicle_field(parts: list[str], base: Setup) -> str:
    """Why ``parts`` is not a sweepable vehicle field ("" when it is)."""
    ids = [x.id for x in base.vehicles]
    if len(parts) == 3 and parts[1] in ids and parts[2] in ("speed", "start", "to"):
        return ""
    return (
        "a vehicle field must be 'vehicles.<id>.speed', 'vehicles.<id>.start' "
        f"or 'vehicles.<id>.to' (its exit edge) with id in {ids}"
    )


def _rate_field(parts: list[str], ids: list[str]) -> bool:
    """Whether ``parts`` is ``<kind>.<id>.rate|begin|end`` with id in ``ids``,
    or ``<kind>.*.rate|begin|end|scale`` (every table at once, e.g. one
    demand level; ``scale`` multiplies every rate)."""
    every = parts[1:2] == ["*"]
    fields = ("rate", "begin", "end", "scale") if every else ("rate", "begin", "end")
    return len(parts) == 3 and (parts[1] in ids or (every and bool(ids))) and parts[2] in fields


def _flow_field(parts: list[str], base: Setup) -> str:
    """Why ``parts`` is not a sweepable flow field ("" when it is)."""
    flows = {f.id: f for f in base.flows}
    turn = len(parts) == 4 and parts[1] in flows and parts[2] == "turns"
    if _rate_field(parts, list(flows)) or (turn and parts[3] in dict(flows[parts[1]].turns)):
        return ""
    return (
        "a flow field must be 'flows.<id>.rate|begin|end' ('flows.*.rate' for "
        "every flow, 'flows.*.scale' to multiply every flow's rate) or "
        f"'flows.<id>.turns.<name>' (a turn the flow names) with id in {list(flows)}"
    )


def _pedestrian_field(parts: list[str], base: Setup) -> str:
    """Why ``parts`` is not a sweepable pedestrian field ("" when it is): a
    [[pedestrians]] table's rate, begin or end, or every table's at once
    (``*``, with ``scale`` to multiply every rate)."""
    walks = [p.id for p in base.pedestrians]
    if _rate_field(parts, walks):
        return ""
    return (
        "a pedestrian field must be 'pedestrians.<id>.rate|begin|end' "
        "('pedestrians.*.rate|begin|end' for every pedestrian flow, "
        f"'pedestrians.*.scale' to multiply every rate) with id in {walks} "
        "(the [[pedestrians]] tables' ids)"
    )


def _controller_field(parts: list[str], base: Setup) -> str:
    """Why ``parts`` is not a sweepable controller field ("" when it is)."""
    if parts == ["controller", "share"] or (
        len(parts) == 3 and parts[1] == "params" and parts[2] in PARAMETERS
    ):
        return ""
    return (
        "a controller field must be 'controller.share' or "
        f"'controller.params.<name>' with name in {sorted(PARAMETERS)}"
    )


#: The checks of a sweep field, by its first part.
_FIELD_CHECKS = {
    "vehicles": _vehicle_field,
    "flows": _flow_field,
    "pedestrians": _pedestrian_field,
    "controller": _controller_field,
}


def _sweep_values(v: Validator, full: str, spec: Any) -> tuple:
    if isinstance(spec, list):
        if not spec:
            raise v.fail(full, "the list of values is empty")
        return tuple(spec)
    if isinstance(spec, dict):
        v.table(spec, full, {"start", "stop", "count"})
        missing = sorted({"start", "stop", "count"} - set(spec))
        if missing:
            raise v.fail(f"{full}.{missing[0]}", "missing; a range needs start, stop and count")
        start = v.number(spec, "start", f"{full}.start", 0.0)
        stop = v.number(spec, "stop", f"{full}.stop", 0.0)
        count = v.integer(spec, "count", f"{full}.count", 0, lo=1, hi=MAX_EXPERIMENTS)
        return tuple(float(x) for x in np.linspace(start, stop, count))
    raise v.fail(full, "must be a list of values or {start, stop, count}")


def check_size(v: Validator, sweep: tuple, repeats: int) -> int:
    """The number of experiments (sweep points times repeats), refused beyond
    :data:`MAX_EXPERIMENTS`."""
    size = math.prod(len(values) for _, values in sweep) * repeats
    if size > MAX_EXPERIMENTS:
        raise v.fail(
            "sweep",
            f"{size:,} experiments (sweep points times run.repeats); at most "
            f"{MAX_EXPERIMENTS:,} in one scenario: split the sweep over several files",
        )
    return size


def substitute(data: dict, key: str, value: Any) -> None:
    """Put a sweep value into the raw file data at field ``key``."""
    parts = key.split(".")
    if parts[1:] == ["*", "scale"]:  # a demand level: every rate times the value
        if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
            why = f"must be a number >= 0, got {value!r}"
            raise ScenarioError(f"{key} {why}", key, why)
        for table in data[parts[0]]:
            rate = table.get("rate")
            if isinstance(rate, int | float) and not isinstance(rate, bool):
                table["rate"] = float(rate) * float(value)
        return
    if parts[0] in ("flows", "pedestrians") and parts[1] == "*":
        for table in data[parts[0]]:
            table[parts[2]] = value
        return
    if parts[0] in ("vehicles", "flows", "pedestrians"):
        default = {"vehicles": "v", "flows": "f", "pedestrians": "p"}[parts[0]]
        table = next(
            t for k, t in enumerate(data[parts[0]]) if t.get("id", f"{default}{k + 1}") == parts[1]
        )
        for p in parts[2:-1]:
            table = table[p]
        table[parts[-1]] = value
        return
    node = data.setdefault("controller", {})
    for p in parts[1:-1]:
        node = node.setdefault(p, {})
    node[parts[-1]] = value


def check_sweep_values(v: Validator, data: dict, sweep: tuple) -> None:
    """Every value a sweep substitutes, validated like the field it replaces
    (type, finiteness, range), one at a time on the file's other values."""
    for key, values in sweep:
        full = f"sweep.{key!r}" if "." in key else f"sweep.{key}"
        for i, val in enumerate(values):
            trial = copy.deepcopy(data)
            try:
                substitute(trial, key, val)
                setup_of(v, trial)
            except ScenarioError as exc:
                raise v.fail(f"{full}[{i}]", f"value {val!r}: {exc.key}: {exc.reason}") from exc

