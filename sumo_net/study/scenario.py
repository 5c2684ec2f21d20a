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

Validation is cheap and pure: nothing is built here. What needs the network
(movements exist, start positions, speed limits) is checked by
:func:`sumo_net.study.networks.check_network`.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from braid_controller.recipes import check_params, parameter_fields

from ..build import JUNCTION_TYPES
from ..errors import NetworkError
from ..sumo_home import SUMO_PREFIX, resolve_sumo_path
from . import conditions

TURNS = ("left", "straight", "right")
ARRIVALS = ("poisson", "uniform")
#: SUMO vehicle classes a scenario may name (the road-vehicle ones).
VCLASSES = (
    "passenger",
    "private",
    "taxi",
    "bus",
    "coach",
    "delivery",
    "truck",
    "trailer",
    "emergency",
    "motorcycle",
    "moped",
    "evehicle",
    "custom1",
    "custom2",
)


class ScenarioError(ValueError):
    """A scenario file is not valid; the message names file, key and what is
    allowed (``key`` and ``reason`` hold the two parts)."""

    def __init__(self, message: str, key: str = "", reason: str = "") -> None:
        super().__init__(message)
        self.key = key
        self.reason = reason


@dataclass(frozen=True)
class NetworkSpec:
    kind: str = "four_way"  # four_way | junction | file
    approach_length: float = 50.0
    lane_width: float = 3.6
    junction_type: str = "priority"
    arms: tuple[tuple[float, float], ...] = ()
    path: str = ""  # resolved network file (kind "file")
    junction: str = ""
    unsignalize: bool = False
    routes: tuple[str, ...] = ()  # resolved route files of the user's
    sumocfg: str = ""  # resolved SUMO configuration of the user's


@dataclass(frozen=True)
class VehicleTypeSpec:
    """A vehicle type of the scenario (m, SUMO vehicle class)."""

    id: str = "car"
    length: float = 4.7
    width: float = 1.7
    vclass: str = "passenger"


@dataclass(frozen=True)
class VehicleEntry:
    id: str
    origin: str  # approach edge
    destination: str  # exit edge
    start: float = 0.0  # m, front bumper from the start of the approach lane
    speed: float = 8.0  # m/s: v_high, also the start speed
    inattentive: bool = False
    lane: int | None = None  # approach lane index (default: the rightmost that can)


@dataclass(frozen=True)
class FlowEntry:
    """Demand from one approach edge: ``rate`` veh/h from ``begin`` to ``end`` s
    (None: until the run's window closes), to one exit (``to``) or split by
    ``turns`` ((name, share): left / straight / right or an exit edge id);
    ``speed`` (m/s) is each vehicle's desired speed, drawn uniformly from the
    (low, high) range (None: the approach lane's limit)."""

    id: str
    origin: str
    to: str | None
    turns: tuple[tuple[str, float], ...]
    rate: float
    arrivals: str = "poisson"
    begin: float = 0.0
    end: float | None = None
    speed: tuple[float, float] | None = None
    vtype: str = "car"
    lane: int | None = None


@dataclass(frozen=True)
class Setup:
    """Everything one experiment runs with, validated (a scenario's base and each
    sweep point have one)."""

    network: NetworkSpec
    vtypes: dict[str, VehicleTypeSpec]
    vehicles: tuple[VehicleEntry, ...]
    flows: tuple[FlowEntry, ...]
    condition: str
    params: dict[str, Any]
    share: float
    control_vtypes: tuple[str, ...]
    seed: int
    time_limit: float | None
    warmup: float
    duration: float | None
    step_length: float
    outputs: dict[str, bool]

    @property
    def has_demand(self) -> bool:
        """Flows or the user's route files insert vehicles (not only one-shot cars)."""
        return bool(self.flows or self.network.routes or self.network.sumocfg)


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
                _substitute(data, key, val)
            setup = _setup(Validator(self.source), data)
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
    "vehicle_types",
    "vehicles",
    "flows",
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
    "routes",
    "sumocfg",
}
_VTYPE = {"length", "width", "vclass"}
_VEHICLE = {"id", "from", "to", "start", "speed", "inattentive", "lane"}
_FLOW = {"id", "from", "to", "turns", "rate", "arrivals", "begin", "end", "speed", "vtype", "lane"}
_CONTROLLER = {"condition", "params", "share", "vtypes"}
_RUN = {"seed", "time_limit", "step_length", "warmup", "duration", "repeats"}
_OUTPUTS = {"trajectories", "fcd", "tripinfo", "ssm", "parquet"}
_PARAMS = {name: f for name, (_, f) in parameter_fields().items()}


class Validator:
    """Validation helpers that name the file and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.path}: {key}: {msg}", key, msg)

    def table(self, data: Any, key: str, allowed: set[str] | None) -> dict:
        if not isinstance(data, dict):
            raise self.fail(key, f"must be a table, got {type(data).__name__}")
        unknown = sorted(set(data) - allowed) if allowed is not None else []
        if unknown:
            raise self.fail(
                f"{key}.{unknown[0]}" if key else unknown[0],
                f"unknown key; allowed: {', '.join(sorted(allowed or ()))}",
            )
        return data

    def number(
        self,
        data: dict,
        key: str,
        full: str,
        default: float | None,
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

    def optional_number(self, data: dict, key: str, full: str, **kw: Any) -> float | None:
        return None if key not in data else self.number(data, key, full, None, **kw)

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

    def strings(self, data: dict, key: str, full: str) -> tuple[str, ...]:
        v = data.get(key, [])
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not all(isinstance(x, str) and x for x in v):
            raise self.fail(full, f"must be a list of strings, got {v!r}")
        return tuple(v)

    def file(self, text: str, full: str) -> str:
        """A file named in the scenario: relative to it, or ``sumo:...``."""
        try:
            p = resolve_sumo_path(text, self.path.parent)
        except NetworkError as exc:
            raise self.fail(full, str(exc)) from exc
        if not p.is_file():
            where = " (relative to the installed SUMO)" if text.startswith(SUMO_PREFIX) else ""
            raise self.fail(full, f"file {p} not found{where}")
        return str(p)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file: cheap and pure, it builds nothing (the
    files it names must exist). :func:`sumo_net.study.networks.check_network`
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
    base = _setup(v, data)
    sweep = _sweep(v, data, base)
    _check_sweep_values(v, data, sweep)
    repeats = v.integer(data.get("run", {}), "repeats", "run.repeats", 1, lo=1)
    return Scenario(name, path, description, base, sweep, data, repeats)


def _setup(v: Validator, data: dict) -> Setup:
    """Every section but the sweep."""
    network = _network(v, data)
    vtypes = _vtypes(v, data)
    vehicles = _vehicles(
        v, data, bool(data.get("flows")) or bool(network.routes or network.sumocfg)
    )
    flows = _flows(v, data, vtypes)
    condition, params, share, control_vtypes = _controller(v, data)
    run = v.table(data.get("run", {}), "run", _RUN)
    demand = bool(flows or network.routes or network.sumocfg)
    warmup = v.number(run, "warmup", "run.warmup", 0.0, 0, 86_400)
    duration = v.optional_number(run, "duration", "run.duration", lo=0, hi=86_400, lo_open=True)
    if duration is None and demand:
        raise v.fail("run.duration", "a scenario with demand (flows or route files) needs one (s)")
    out = v.table(data.get("outputs", {}), "outputs", _OUTPUTS)
    return Setup(
        network=network,
        vtypes=vtypes,
        vehicles=vehicles,
        flows=flows,
        condition=condition,
        params=params,
        share=share,
        control_vtypes=control_vtypes,
        seed=v.integer(run, "seed", "run.seed", 0),
        time_limit=v.optional_number(
            run, "time_limit", "run.time_limit", lo=0, hi=86_400, lo_open=True
        ),
        warmup=warmup,
        duration=duration,
        step_length=v.number(run, "step_length", "run.step_length", 0.1, 0.001, 1.0),
        outputs={k: v.boolean(out, k, f"outputs.{k}", False) for k in sorted(_OUTPUTS)},
    )


def _network(v: Validator, data: dict) -> NetworkSpec:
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
    sumocfg = ""
    if "sumocfg" in net:
        sumocfg = v.file(v.string(net, "sumocfg", "network.sumocfg"), "network.sumocfg")
    net_path = ""
    if kind == "file":
        if "path" in net or not sumocfg:
            net_path = v.file(v.string(net, "path", "network.path"), "network.path")
        else:
            net_path = _sumocfg_net(v, sumocfg)
    elif sumocfg:
        raise v.fail("network.sumocfg", "needs kind = 'file' (the configuration's own network)")
    routes = tuple(
        v.file(r, f"network.routes[{k}]")
        for k, r in enumerate(v.strings(net, "routes", "network.routes"))
    )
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
        routes=routes,
        sumocfg=sumocfg,
    )


def _sumocfg_net(v: Validator, sumocfg: str) -> str:
    """The net-file a SUMO configuration names (resolved against its folder)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(sumocfg).getroot()
    except ET.ParseError as exc:
        raise v.fail("network.sumocfg", f"{sumocfg} is not valid XML: {exc}") from exc
    node = root.find("./input/net-file")
    value = node.get("value") if node is not None else None
    if not value:
        raise v.fail("network.sumocfg", f"{sumocfg} names no <net-file>; give network.path")
    p = Path(sumocfg).parent / value.split(",")[0].strip()
    if not p.is_file():
        raise v.fail("network.sumocfg", f"its net-file {p} not found")
    return str(p)


def _vtype(v: Validator, t: Any, key: str, tid: str) -> VehicleTypeSpec:
    v.table(t, key, _VTYPE)
    return VehicleTypeSpec(
        id=tid,
        length=v.number(t, "length", f"{key}.length", 4.7, 0, 30, lo_open=True),
        width=v.number(t, "width", f"{key}.width", 1.7, 0, 5, lo_open=True),
        vclass=v.string(t, "vclass", f"{key}.vclass", "passenger", VCLASSES),
    )


def _vtypes(v: Validator, data: dict) -> dict[str, VehicleTypeSpec]:
    """[vehicle_type] (the default, id "car") and [vehicle_types.<id>]."""
    out = {"car": _vtype(v, data.get("vehicle_type", {}), "vehicle_type", "car")}
    more = v.table(data.get("vehicle_types", {}), "vehicle_types", None)
    for tid, t in more.items():
        if tid == "car":
            raise v.fail("vehicle_types.car", "'car' is [vehicle_type]; choose another id")
        out[tid] = _vtype(v, t, f"vehicle_types.{tid}", tid)
    return out


def _lane(v: Validator, d: dict, key: str) -> int | None:
    return None if "lane" not in d else v.integer(d, "lane", f"{key}.lane", 0, lo=0)


def _vehicles(v: Validator, data: dict, optional: bool) -> tuple[VehicleEntry, ...]:
    """The [[vehicles]] tables (may be absent when the scenario has demand)."""
    raw_vehicles = data.get("vehicles", [] if optional else None)
    if not isinstance(raw_vehicles, list) or (not raw_vehicles and not optional):
        raise v.fail(
            "vehicles", "must be a non-empty array of tables ([[vehicles]]), or give [[flows]]"
        )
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
                lane=_lane(v, rv, key),
            )
        )
    ids = [x.id for x in vehicles]
    if len(set(ids)) != len(ids):
        raise v.fail("vehicles", f"vehicle ids must be unique, got {ids}")
    return tuple(vehicles)


def _flows(v: Validator, data: dict, vtypes: dict) -> tuple[FlowEntry, ...]:
    """The [[flows]] tables."""
    raw = data.get("flows", [])
    if not isinstance(raw, list):
        raise v.fail("flows", "must be an array of tables ([[flows]])")
    flows = []
    for k, rf in enumerate(raw):
        key = f"flows[{k}]"
        v.table(rf, key, _FLOW)
        fid = v.string(rf, "id", f"{key}.id", f"f{k + 1}")
        if not fid.replace("_", "").replace("-", "").isalnum():
            raise v.fail(f"{key}.id", f"{fid!r}: use letters, digits, '_' and '-' only")
        has_to, has_turns = "to" in rf, "turns" in rf
        if has_to == has_turns:
            raise v.fail(key, "give either 'to' (one exit edge) or 'turns' (shares)")
        turns: tuple = ()
        if has_turns:
            t = v.table(rf["turns"], f"{key}.turns", None)
            if not t:
                raise v.fail(f"{key}.turns", "must name at least one turn or exit edge")
            turns = tuple(
                (name, v.number(t, name, f"{key}.turns.{name}", 0.0, 0.0, 1e9)) for name in t
            )
            total = sum(x for _, x in turns)
            if total <= 0:
                raise v.fail(f"{key}.turns", "the shares add up to 0; give positive shares")
        speed = None
        if "speed" in rf:
            sp = rf["speed"]
            if isinstance(sp, list):
                if len(sp) != 2:
                    raise v.fail(f"{key}.speed", f"a range is [low, high], got {sp!r}")
                lo = v.number({"x": sp[0]}, "x", f"{key}.speed[0]", None, 0, 50, lo_open=True)
                hi = v.number({"x": sp[1]}, "x", f"{key}.speed[1]", None, 0, 50, lo_open=True)
                if hi < lo:
                    raise v.fail(f"{key}.speed", f"low {lo:g} is above high {hi:g}")
                speed = (lo, hi)
            else:
                x = v.number(rf, "speed", f"{key}.speed", None, 0, 50, lo_open=True)
                speed = (x, x)
        vtype = v.string(rf, "vtype", f"{key}.vtype", "car")
        if vtype not in vtypes:
            raise v.fail(
                f"{key}.vtype", f"{vtype!r} is not a vehicle type; have: {', '.join(vtypes)}"
            )
        begin = v.number(rf, "begin", f"{key}.begin", 0.0, 0, 86_400)
        end = v.optional_number(rf, "end", f"{key}.end", lo=0, hi=86_400)
        if end is not None and end <= begin:
            raise v.fail(f"{key}.end", f"{end:g} s is not after begin {begin:g} s")
        flows.append(
            FlowEntry(
                id=fid,
                origin=v.string(rf, "from", f"{key}.from"),
                to=v.string(rf, "to", f"{key}.to") if has_to else None,
                turns=turns,
                rate=v.number(rf, "rate", f"{key}.rate", None, 0, 20_000),
                arrivals=v.string(rf, "arrivals", f"{key}.arrivals", "poisson", ARRIVALS),
                begin=begin,
                end=end,
                speed=speed,
                vtype=vtype,
                lane=_lane(v, rf, key),
            )
        )
    ids = [f.id for f in flows]
    if len(set(ids)) != len(ids):
        raise v.fail("flows", f"flow ids must be unique, got {ids}")
    return tuple(flows)


def _param(v: Validator, name: str, value: Any) -> Any:
    """One controller parameter, type-checked against its field (so that a type
    error names the key instead of surfacing from inside the controller)."""
    key = f"controller.params.{name}"
    kind = _PARAMS[name].type
    if kind in ("float", float):
        return v.number({"x": value}, "x", key, None)
    if kind in ("int", int):
        return v.integer({"x": value}, "x", key, 0, lo=-(10**9))
    if kind in ("bool", bool):
        return v.boolean({"x": value}, "x", key, False)
    if kind in ("str", str):
        return v.string({"x": value}, "x", key)
    if str(kind).startswith("tuple"):
        if not (isinstance(value, list | tuple) and len(value) == 2):
            raise v.fail(key, f"must be [low, high], got {value!r}")
        return tuple(v.number({"x": x}, "x", f"{key}[{i}]", None) for i, x in enumerate(value))
    return value


def _controller(v: Validator, data: dict) -> tuple[str, dict, float, tuple[str, ...]]:
    """The [controller] table: condition, controller parameters, penetration."""
    ctl = v.table(data.get("controller", {}), "controller", _CONTROLLER)
    condition = v.string(ctl, "condition", "controller.condition", "C2", conditions.names())
    raw = v.table(ctl.get("params", {}), "controller.params", set(_PARAMS))
    params = {name: _param(v, name, value) for name, value in raw.items()}
    try:
        check_params(params)
    except (TypeError, ValueError) as exc:
        raise v.fail("controller.params", str(exc)) from exc
    share = v.number(ctl, "share", "controller.share", 1.0, 0.0, 1.0)
    vtypes = v.strings(ctl, "vtypes", "controller.vtypes")
    return condition, params, share, vtypes


#: Sweepable fields: a pattern per kind, checked against the base setup.
_SWEEP_HELP = (
    "sweep fields are 'vehicles.<id>.speed|start|to', 'flows.<id>.rate|begin|end', "
    "'flows.<id>.turns.<name>', 'controller.share' or 'controller.params.<name>'"
)


def _sweep(v: Validator, data: dict, base: Setup) -> tuple:
    """The [sweep] table: (field, values) pairs in file order."""
    sweep = []
    raw_sweep = data.get("sweep", {})
    if not isinstance(raw_sweep, dict):
        raise v.fail("sweep", "must be a table of field = values")
    ids = [x.id for x in base.vehicles]
    flows = {f.id: f for f in base.flows}
    for key, spec in raw_sweep.items():
        full = f"sweep.{key!r}" if "." in key else f"sweep.{key}"
        parts = key.split(".")
        if parts[0] == "vehicles":
            if len(parts) != 3 or parts[1] not in ids or parts[2] not in ("speed", "start", "to"):
                raise v.fail(
                    full,
                    "a vehicle field must be 'vehicles.<id>.speed', 'vehicles.<id>.start' "
                    f"or 'vehicles.<id>.to' (its exit edge) with id in {ids}",
                )
        elif parts[0] == "flows":
            ok = len(parts) >= 3 and (parts[1] in flows or (parts[1] == "*" and flows))
            if ok and parts[1] == "*":  # every flow at once (e.g. one demand level)
                ok = len(parts) == 3 and parts[2] in ("rate", "begin", "end")
            if ok and parts[2] == "turns":
                ok = len(parts) == 4 and parts[3] in dict(flows[parts[1]].turns)
            elif ok:
                ok = len(parts) == 3 and parts[2] in ("rate", "begin", "end")
            if not ok:
                raise v.fail(
                    full,
                    "a flow field must be 'flows.<id>.rate|begin|end' ('flows.*.rate' for "
                    "every flow) or 'flows.<id>.turns.<name>' (a turn the flow names) with "
                    f"id in {list(flows)}",
                )
        elif parts[0] == "controller":
            ok = key == "controller.share" or (
                len(parts) == 3 and parts[1] == "params" and parts[2] in _PARAMS
            )
            if not ok:
                raise v.fail(
                    full,
                    "a controller field must be 'controller.share' or "
                    f"'controller.params.<name>' with name in {sorted(_PARAMS)}",
                )
        else:
            raise v.fail(full, _SWEEP_HELP)
        sweep.append((key, _sweep_values(v, full, spec)))
    return tuple(sweep)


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


def _substitute(data: dict, key: str, value: Any) -> None:
    """Put a sweep value into the raw file data at field ``key``."""
    parts = key.split(".")
    if parts[:2] == ["flows", "*"]:
        for table in data["flows"]:
            table[parts[2]] = value
        return
    if parts[0] in ("vehicles", "flows"):
        default = "v" if parts[0] == "vehicles" else "f"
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


def _check_sweep_values(v: Validator, data: dict, sweep: tuple) -> None:
    """Every value a sweep substitutes, validated like the field it replaces
    (type, finiteness, range), one at a time on the file's other values."""
    for key, values in sweep:
        full = f"sweep.{key!r}" if "." in key else f"sweep.{key}"
        for i, val in enumerate(values):
            trial = copy.deepcopy(data)
            _substitute(trial, key, val)
            try:
                _setup(v, trial)
            except ScenarioError as exc:
                raise v.fail(f"{full}[{i}]", f"value {val!r}: {exc.key}: {exc.reason}") from exc


def swept_values(sc: Scenario, key: str) -> tuple[Any, ...]:
    """The values a sweep gives field ``key`` (empty if it is not swept)."""
    return next((vals for k, vals in sc.sweep if k == key), ())
