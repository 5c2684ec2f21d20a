"""Scenario files (TOML): what a traffic engineer writes to describe a study.

A scenario names a network, a vehicle type, the vehicles (origin and
destination edges, start position, speed), the controller condition and its
parameters, a sweep (Cartesian product over named fields), seeds, a time limit
and outputs. Everything is validated before anything runs; a problem raises
:class:`ScenarioError` naming the file, the key and what is allowed.
``scenarios/example.toml`` documents every key.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from braid_controller.config import BraidConfig

from ..build import JUNCTION_TYPES
from . import conditions


class ScenarioError(ValueError):
    """A scenario file is not valid; the message names file, key and what is allowed."""


@dataclass(frozen=True)
class NetworkSpec:
    kind: str = "four_way"  # four_way | junction | file
    approach_length: float = 50.0
    lane_width: float = 3.6
    junction_type: str = "priority"
    arms: tuple[tuple[float, float], ...] = ()
    path: str = ""
    junction: str = ""
    unsignalize: bool = False


@dataclass(frozen=True)
class VehicleEntry:
    id: str
    origin: str  # approach edge
    destination: str  # exit edge
    start: float = 0.0  # m, front bumper from the start of the approach lane
    speed: float = 8.0  # m/s: v_high, also the start speed
    inattentive: bool = False


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``experiment(i)`` gives the i-th point of the sweep."""

    name: str
    source: Path
    description: str
    network: NetworkSpec
    vehicle_length: float
    vehicle_width: float
    vehicles: tuple[VehicleEntry, ...]
    condition: str
    params: dict[str, Any]
    sweep: tuple[tuple[str, tuple[Any, ...]], ...]
    seed: int
    time_limit: float
    step_length: float
    trajectories: bool
    fcd: bool
    tripinfo: bool

    @property
    def size(self) -> int:
        """Number of experiments in the sweep."""
        return int(np.prod([len(v) for _, v in self.sweep])) if self.sweep else 1

    def experiment(self, index: int) -> Experiment:
        """The ``index``-th experiment (row-major over the sweep's fields)."""
        if not 0 <= index < self.size:
            raise IndexError(f"experiment {index} out of range 0..{self.size - 1}")
        values = {}
        if self.sweep:
            combo = next(
                itertools.islice(itertools.product(*(v for _, v in self.sweep)), index, None)
            )
            values = {k: v for (k, _), v in zip(self.sweep, combo, strict=True)}
        vehicles = list(self.vehicles)
        params = dict(self.params)
        for key, v in values.items():
            parts = key.split(".")
            if parts[0] == "vehicles":
                k = next(i for i, x in enumerate(vehicles) if x.id == parts[1])
                vehicles[k] = replace(vehicles[k], **{parts[2]: v})
            elif parts[0] == "controller":
                params[parts[2]] = v
        seed = experiment_seed(self.name, self.seed, index)
        return Experiment(self, index, tuple(vehicles), params, seed, values)

    def braid_config(self, params: dict | None = None) -> BraidConfig:
        return BraidConfig(**(self.params if params is None else params))


@dataclass(frozen=True)
class Experiment:
    """One point of a scenario's sweep, with its own seed."""

    scenario: Scenario
    index: int
    vehicles: tuple[VehicleEntry, ...]
    params: dict[str, Any]
    seed: int
    values: dict[str, Any]


def experiment_seed(name: str, base_seed: int, index: int) -> int:
    """Seed of one experiment: from the scenario's name, base seed and the
    experiment index only, so results do not depend on job count or order."""
    h = hashlib.sha256(f"{name}|{base_seed}|{index}".encode()).digest()
    return int.from_bytes(h[:4], "little") & 0x7FFFFFFF  # SUMO wants a signed 32-bit seed


# -- validation -----------------------------------------------------------------

_TOP = {
    "name",
    "description",
    "network",
    "vehicle_type",
    "vehicles",
    "controller",
    "sweep",
    "run",
    "outputs",
}
_NETWORK = {
    "kind",
    "approach_length",
    "lane_width",
    "junction_type",
    "arms",
    "path",
    "junction",
    "unsignalize",
}
_VTYPE = {"length", "width"}
_VEHICLE = {"id", "from", "to", "start", "speed", "inattentive"}
_CONTROLLER = {"condition", "params"}
_RUN = {"seed", "time_limit", "step_length"}
_OUTPUTS = {"trajectories", "fcd", "tripinfo"}
_PARAMS = {f.name for f in fields(BraidConfig)} - {"clustering", "true_paths"}


class Validator:
    """Validation helpers that name the file and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.path}: {key}: {msg}")

    def table(self, data: Any, key: str, allowed: set[str]) -> dict:
        if not isinstance(data, dict):
            raise self.fail(key, f"must be a table, got {type(data).__name__}")
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise self.fail(
                f"{key}.{unknown[0]}" if key else unknown[0],
                f"unknown key; allowed: {', '.join(sorted(allowed))}",
            )
        return data

    def number(
        self,
        data: dict,
        key: str,
        full: str,
        default: float,
        lo: float = -math.inf,
        hi: float = math.inf,
        lo_open: bool = False,
    ) -> float:
        v = data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.fail(full, f"must be a number, got {v!r}")
        if v < lo or v > hi or (lo_open and v == lo):
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise self.fail(full, f"{v!r} is out of range; allowed: {rng}")
        return float(v)

    def integer(self, data: dict, key: str, full: str, default: int, lo: int = 0) -> int:
        v = data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise self.fail(full, f"must be an integer >= {lo}, got {v!r}")
        return v

    def boolean(self, data: dict, key: str, full: str, default: bool) -> bool:
        v = data.get(key, default)
        if not isinstance(v, bool):
            raise self.fail(full, f"must be true or false, got {v!r}")
        return v

    def string(
        self,
        data: dict,
        key: str,
        full: str,
        default: str | None = None,
        choices: tuple[str, ...] | None = None,
    ) -> str:
        v = data.get(key, default)
        if not isinstance(v, str) or (default is None and key not in data):
            raise self.fail(full, f"must be a string, got {v!r}")
        if choices and v not in choices:
            raise self.fail(full, f"{v!r} is not allowed; allowed: {', '.join(choices)}")
        return v


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file: cheap and pure, it builds nothing (the
    network file must exist). :func:`sumo_net.study.networks.check_network`
    then builds or loads the network and checks the vehicles against it."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: scenario file not found")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc
    v = Validator(path)
    v.table(data, "", _TOP)  # sections are checked in the order of the file format
    name = v.string(data, "name", "name", path.stem)
    description = v.string(data, "description", "description", "")
    network = _network(v, data, path)
    vt = v.table(data.get("vehicle_type", {}), "vehicle_type", _VTYPE)
    length = v.number(vt, "length", "vehicle_type.length", 4.7, 0, 30, lo_open=True)
    width = v.number(vt, "width", "vehicle_type.width", 1.7, 0, 5, lo_open=True)
    vehicles = _vehicles(v, data)
    condition, params = _controller(v, data)
    sweep = _sweep(v, data, [x.id for x in vehicles])
    run = v.table(data.get("run", {}), "run", _RUN)
    seed = v.integer(run, "seed", "run.seed", 0)
    time_limit = v.number(run, "time_limit", "run.time_limit", 60.0, 0, 3600, lo_open=True)
    step = v.number(run, "step_length", "run.step_length", 0.1, 0.001, 1.0)
    out = v.table(data.get("outputs", {}), "outputs", _OUTPUTS)
    return Scenario(
        name=name,
        source=path,
        description=description,
        network=network,
        vehicle_length=length,
        vehicle_width=width,
        vehicles=vehicles,
        condition=condition,
        params=params,
        sweep=sweep,
        seed=seed,
        time_limit=time_limit,
        step_length=step,
        trajectories=v.boolean(out, "trajectories", "outputs.trajectories", False),
        fcd=v.boolean(out, "fcd", "outputs.fcd", False),
        tripinfo=v.boolean(out, "tripinfo", "outputs.tripinfo", False),
    )


def _network(v: Validator, data: dict, path: Path) -> NetworkSpec:
    """The [network] table."""
    net = v.table(data.get("network", {}), "network", _NETWORK)
    kind = v.string(net, "kind", "network.kind", "four_way", ("four_way", "junction", "file"))
    arms: tuple = ()
    if kind == "junction":
        raw = net.get("arms")
        if (
            not isinstance(raw, list)
            or len(raw) < 3
            or not all(
                isinstance(a, list)
                and len(a) == 2
                and all(isinstance(x, int | float) and not isinstance(x, bool) for x in a)
                for a in raw
            )
        ):
            raise v.fail(
                "network.arms",
                f"must be a list of at least 3 [heading_deg, length_m] pairs, got {raw!r}",
            )
        arms = tuple((float(a), float(b)) for a, b in raw)
    net_path = ""
    if kind == "file":
        net_path = v.string(net, "path", "network.path")
        p = Path(net_path)
        if not p.is_absolute():
            p = path.parent / p
        if not p.is_file():
            raise v.fail("network.path", f"network file {p} not found")
        net_path = str(p)
    return NetworkSpec(
        kind=kind,
        approach_length=v.number(
            net, "approach_length", "network.approach_length", 50.0, 0, 10_000, lo_open=True
        ),
        lane_width=v.number(net, "lane_width", "network.lane_width", 3.6, 0, 20, lo_open=True),
        junction_type=v.string(
            net, "junction_type", "network.junction_type", "priority", JUNCTION_TYPES
        ),
        arms=arms,
        path=net_path,
        junction=v.string(net, "junction", "network.junction", ""),
        unsignalize=v.boolean(net, "unsignalize", "network.unsignalize", False),
    )


def _vehicles(v: Validator, data: dict) -> tuple[VehicleEntry, ...]:
    """The [[vehicles]] tables."""
    raw_vehicles = data.get("vehicles")
    if not isinstance(raw_vehicles, list) or not raw_vehicles:
        raise v.fail("vehicles", "must be a non-empty array of tables ([[vehicles]])")
    vehicles = []
    for k, rv in enumerate(raw_vehicles):
        key = f"vehicles[{k}]"
        v.table(rv, key, _VEHICLE)
        vid = v.string(rv, "id", f"{key}.id", f"v{k + 1}")
        vehicles.append(
            VehicleEntry(
                id=vid,
                origin=v.string(rv, "from", f"{key}.from"),
                destination=v.string(rv, "to", f"{key}.to"),
                start=v.number(rv, "start", f"{key}.start", 0.0, 0.0),
                speed=v.number(rv, "speed", f"{key}.speed", 8.0, 0, 50, lo_open=True),
                inattentive=v.boolean(rv, "inattentive", f"{key}.inattentive", False),
            )
        )
    ids = [x.id for x in vehicles]
    if len(set(ids)) != len(ids):
        raise v.fail("vehicles", f"vehicle ids must be unique, got {ids}")
    return tuple(vehicles)


def _controller(v: Validator, data: dict) -> tuple[str, dict]:
    """The [controller] table: condition and BraidConfig parameters."""
    ctl = v.table(data.get("controller", {}), "controller", _CONTROLLER)
    condition = v.string(ctl, "condition", "controller.condition", "C2", conditions.names())
    params = dict(v.table(ctl.get("params", {}), "controller.params", _PARAMS))
    try:
        BraidConfig(**_coerce_params(params))
    except (TypeError, ValueError) as exc:
        raise v.fail("controller.params", str(exc)) from exc
    params = _coerce_params(params)
    return condition, params


def _sweep(v: Validator, data: dict, ids: list[str]) -> tuple:
    """The [sweep] table: (field, values) pairs in file order."""
    sweep = []
    raw_sweep = data.get("sweep", {})
    if not isinstance(raw_sweep, dict):
        raise v.fail("sweep", "must be a table of field = values")
    for key, spec in raw_sweep.items():
        full = f"sweep.{key!r}" if "." in key else f"sweep.{key}"
        parts = key.split(".")
        if parts[0] == "vehicles":
            if len(parts) != 3 or parts[1] not in ids or parts[2] not in ("speed", "start"):
                raise v.fail(
                    full,
                    "a vehicle field must be 'vehicles.<id>.speed' or "
                    f"'vehicles.<id>.start' with id in {ids}",
                )
        elif parts[0] == "controller":
            if len(parts) != 3 or parts[1] != "params" or parts[2] not in _PARAMS:
                raise v.fail(
                    full,
                    "a controller field must be 'controller.params.<name>' "
                    f"with name in {sorted(_PARAMS)}",
                )
        else:
            raise v.fail(
                full, "sweep fields are 'vehicles.<id>.speed|start' or 'controller.params.<name>'"
            )
        values = _sweep_values(v, full, spec)
        if parts[0] == "vehicles":
            bad = [
                x
                for x in values
                if not isinstance(x, int | float) or x < 0 or (parts[2] == "speed" and x <= 0)
            ]
            if bad:
                raise v.fail(full, f"values must be positive numbers, got {bad[0]!r}")
        sweep.append((key, values))
    return tuple(sweep)


def _coerce_params(params: dict) -> dict:
    out = dict(params)
    if "p_high_range" in out and isinstance(out["p_high_range"], list):
        out["p_high_range"] = tuple(out["p_high_range"])
    return out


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
        count = v.integer(spec, "count", f"{full}.count", 0, lo=1)
        return tuple(float(x) for x in np.linspace(start, stop, count))
    raise v.fail(full, "must be a list of values or {start, stop, count}")
