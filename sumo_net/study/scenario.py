"""Scenario files (TOML): what a traffic engineer writes to describe a study.

A scenario names a network (built, or a user's own ``.net.xml`` / SUMO
configuration and route files), vehicle types, one-shot vehicles (origin and
destination edges, start position, speed) and demand flows (veh/h with turn
shares), the controller condition, its parameters and the penetration rate, a
sweep (Cartesian product over named fields), seeds, the run's time window and
outputs. Everything is validated before anything runs, every value a sweep
substitutes included (it is validated exactly like the field it replaces); a
problem raises :class:`ScenarioError` naming the file, the key and what is
allowed. ``scenarios/example.toml`` documents every key.

The parts live beside this module: the data types (``scenario_types``), the
validation helpers (``validation``), each section's reader (``sections``) and
the sweep (``sweep_spec``); this module loads a file and expands its sweep
into experiments.

Validation is cheap and pure: nothing is built here. What needs the network
(movements exist, start positions, speed limits) is checked by
:func:`sumo_net.study.networks.check_network`.
"""

from __future__ import annotations

import copy
import itertools
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .scenario_types import (
    FlowEntry,
    NetworkSpec,
    ScenarioError,
    Setup,
    VehicleEntry,
    VehicleTypeSpec,
    experiment_seed,
)
from .sections import TOP, setup_of
from .sweep_spec import MAX_EXPERIMENTS, check_size, check_sweep_values, substitute, sweep_of
from .validation import Validator

__all__ = ["Experiment", "Scenario", "ScenarioError", "load_scenario"]

@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``experiment(i)`` gives the i-th point of the sweep."""

    name: str
    source: Path
    description: str
    base: Setup
    sweep: tuple[tuple[str, tuple[Any, ...]], ...]
    raw: dict = field(repr=False, compare=False)
    #: runs of every sweep point, each with its own seed ([run] repeats)
    repeats: int = 1

    def swept(self, key: str) -> tuple[Any, ...]:
        """The values the sweep gives field ``key`` (empty if it is not swept)."""
        return next((vals for k, vals in self.sweep if k == key), ())

    # the base setup's fields, read as the scenario's own
    @property
    def network(self) -> NetworkSpec:
        return self.base.network

    @property
    def vehicles(self) -> tuple[VehicleEntry, ...]:
        return self.base.vehicles

    @property
    def flows(self) -> tuple[FlowEntry, ...]:
        return self.base.flows

    @property
    def condition(self) -> str:
        return self.base.condition

    @property
    def params(self) -> dict[str, Any]:
        return self.base.params

    @property
    def seed(self) -> int:
        return self.base.seed

    @property
    def step_length(self) -> float:
        return self.base.step_length

    @property
    def vtype(self) -> VehicleTypeSpec:
        """The default vehicle type ([vehicle_type])."""
        return self.base.vtypes["car"]

    @property
    def vehicle_length(self) -> float:
        return self.vtype.length

    @property
    def vehicle_width(self) -> float:
        return self.vtype.width

    @property
    def trajectories(self) -> bool:
        return self.base.outputs["trajectories"]

    @property
    def size(self) -> int:
        """Number of experiments: sweep points times repeats."""
        points = int(np.prod([len(v) for _, v in self.sweep])) if self.sweep else 1
        return points * self.repeats

    def values(self, index: int) -> dict[str, Any]:
        """The sweep's values of experiment ``index`` (row-major over the fields)."""
        if not 0 <= index < self.size:
            raise IndexError(f"experiment {index} out of range 0..{self.size - 1}")
        if not self.sweep:
            return {}
        point = index // self.repeats
        combo = next(itertools.islice(itertools.product(*(v for _, v in self.sweep)), point, None))
        return {k: v for (k, _), v in zip(self.sweep, combo, strict=True)}

    def experiment(self, index: int) -> Experiment:
        """The ``index``-th experiment: the sweep's values put into the file's
        fields, validated like the file."""
        values = self.values(index)
        setup = self.base
        if values:
            data = copy.deepcopy(self.raw)
            for key, val in values.items():
                substitute(data, key, val)
            setup = setup_of(Validator(self.source), data)
        seed = experiment_seed(self.name, self.seed, index)
        return Experiment(self, index, setup, seed, values)


@dataclass(frozen=True)
class Experiment:
    """One point of a scenario's sweep, with its own seed."""

    scenario: Scenario
    index: int
    setup: Setup
    seed: int
    values: dict[str, Any]

    @property
    def vehicles(self) -> tuple[VehicleEntry, ...]:
        return self.setup.vehicles

    @property
    def flows(self) -> tuple[FlowEntry, ...]:
        return self.setup.flows

    @property
    def params(self) -> dict[str, Any]:
        return self.setup.params


#: what a scenario name may be (it names a folder of the results)
_NAME = re.compile(r"[^./\\\0][^/\\\0]{0,99}")


def load_scenario(
    path: str | Path,
    run: Mapping[str, Any] | None = None,
    sweep: Mapping[str, Any] | None = None,
) -> Scenario:
    """Read and validate a scenario file: cheap and pure, it builds nothing (the
    files it names must exist). :func:`sumo_net.study.networks.check_network`
    then builds or loads the network and checks the vehicles against it.
    ``run``: values that replace keys of the file's ``[run]`` table (e.g. a
    shorter ``duration`` or more ``repeats``, as an evaluation suite asks),
    validated as if the file had them. ``sweep``: a ``[sweep]`` table that
    replaces the file's (e.g. the demand levels of a capacity run)."""
    path = Path(path)
    if path.is_dir():
        raise ScenarioError(f"{path}: is a folder; give a scenario file (.toml)")
    if not path.is_file():
        raise ScenarioError(f"{path}: scenario file not found")
    try:
        # utf-8-sig: an editor's byte-order mark is not a TOML error
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc
    if run:
        data["run"] = {**data.get("run", {}), **run}
    if sweep is not None:
        data["sweep"] = dict(sweep)
    v = Validator(path)
    v.table(data, "", TOP)  # sections are checked in the order of the file format
    name = v.string(data, "name", "name", path.stem)
    if not _NAME.fullmatch(name):
        # the name is a folder of the results: '/', '..' or an absolute path put rows
        # outside --out
        raise v.fail(
            "name",
            f"{name!r}: at most 100 characters, no '/' or '\\', not starting with '.' "
            "(it names the folder of its results)",
        )
    description = v.string(data, "description", "description", "")
    base = setup_of(v, data)
    sweep = sweep_of(v, data, base)
    repeats = v.integer(data.get("run", {}), "repeats", "run.repeats", 1, lo=1, hi=MAX_EXPERIMENTS)
    check_size(v, sweep, repeats)  # before every value is checked: a bounded amount of work
    check_sweep_values(v, data, sweep)
    return Scenario(name, path, description, base, sweep, data, repeats)


def scenario_ref(
    path: str | Path,
    run: Mapping[str, Any] | None = None,
    sweep: Mapping[str, Any] | None = None,
) -> str:
    """A scenario file with ``[run]`` overrides and a replacing ``[sweep]`` as
    one string (what a sweep task names; :func:`load_scenario_ref` reads it):
    ``path#key=value;...;sweep."field"=[values]``."""
    parts = [f"{k}={v!r}" for k, v in sorted((run or {}).items())]
    parts += [f'sweep."{k}"={list(v)!r}' for k, v in (sweep or {}).items()]
    return f"{path}#" + ";".join(parts) if parts else str(path)


def load_scenario_ref(ref: str) -> Scenario:
    """The scenario a :func:`scenario_ref` names."""
    path, _, spec = ref.partition("#")
    run = tomllib.loads("\n".join(spec.split(";"))) if spec else {}
    sweep = run.pop("sweep", None)
    return load_scenario(path, run=run or None, sweep=sweep)
