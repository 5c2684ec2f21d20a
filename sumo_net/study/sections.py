"""Every section of a scenario file but the sweep, each read and validated by
its own function (the allowed keys of each beside it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from braid_controller.catalogue import check_params, parameter_fields

from ..build import JUNCTION_TYPES
from . import conditions
from .scenario_types import (
    ARRIVALS,
    VCLASSES,
    FlowEntry,
    NetworkSpec,
    PedestrianEntry,
    RandomTrips,
    Setup,
    VehicleEntry,
    VehicleTypeSpec,
)
from .validation import Validator

TOP = {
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
    "demand",
    "pedestrians",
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
    "junctions",
    "rows",
    "columns",
    "spacing",
    "lanes",
    "crossings",
}


_VTYPE = {"length", "width", "vclass"}


_VEHICLE = {"id", "from", "to", "start", "speed", "inattentive", "lane"}


_FLOW = {
    "id",
    "from",
    "to",
    "turns",
    "rate",
    "arrivals",
    "begin",
    "end",
    "speed",
    "vtype",
    "lane",
    "via",
}


_PEDESTRIANS = {"id", "across", "from", "to", "rate", "arrivals", "begin", "end", "speed"}


_DEMAND = {"trips_per_hour", "period", "begin", "end", "seed", "min_distance", "fringe_factor"}


_CONTROLLER = {"condition", "params", "share", "vtypes"}


_RUN = {"seed", "time_limit", "step_length", "warmup", "duration", "repeats"}


_OUTPUTS = {"trajectories", "fcd", "tripinfo", "ssm", "parquet"}


PARAMETERS = {name: f for name, (_, f) in parameter_fields().items()}


def setup_of(v: Validator, data: dict) -> Setup:
    """Every section but the sweep."""
    network = _network(v, data)
    vtypes = _vtypes(v, data)
    vehicles = _vehicles(
        v,
        data,
        bool(data.get("flows") or data.get("demand")) or bool(network.routes or network.sumocfg),
    )
    flows = _flows(v, data, vtypes)
    trips = _random_trips(v, data, network)
    people = _pedestrians(v, data)
    condition, params, share, control_vtypes = _controller(v, data)
    run = v.table(data.get("run", {}), "run", _RUN)
    demand = bool(flows or trips or network.routes or network.sumocfg or people)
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
        # SUMO's SSM device is on by default where there is demand (its conflicts
        # are measures); it is what grows a long run's memory, so it can be turned off
        outputs={
            k: v.boolean(out, k, f"outputs.{k}", demand and k == "ssm") for k in sorted(_OUTPUTS)
        },
        random_trips=trips,
        pedestrians=people,
    )


def _pedestrians(v: Validator, data: dict) -> tuple[PedestrianEntry, ...]:
    """The [[pedestrians]] tables (their crossings and edges are checked on
    the network, when the experiment is built)."""
    raw = data.get("pedestrians", [])
    if not isinstance(raw, list):
        raise v.fail("pedestrians", "must be an array of tables ([[pedestrians]])")
    out = []
    for k, rp in enumerate(raw):
        key = f"pedestrians[{k}]"
        v.table(rp, key, _PEDESTRIANS)
        pid = v.string(rp, "id", f"{key}.id", f"p{k + 1}")
        if not pid.replace("_", "").replace("-", "").isalnum():
            raise v.fail(f"{key}.id", f"{pid!r}: use letters, digits, '_' and '-' only")
        if ("across" in rp) == ("from" in rp or "to" in rp):
            raise v.fail(key, "give either 'across' (a crossing) or 'from' and 'to' (edges)")
        if "across" not in rp and not ("from" in rp and "to" in rp):
            raise v.fail(key, "a walk between edges needs both 'from' and 'to'")
        begin = v.number(rp, "begin", f"{key}.begin", 0.0, 0, 86_400)
        end = v.optional_number(rp, "end", f"{key}.end", lo=0, hi=86_400)
        if end is not None and end <= begin:
            raise v.fail(f"{key}.end", f"{end:g} s is not after begin {begin:g} s")
        speed = _flow_speed(v, rp, key, top=3.0)
        out.append(
            PedestrianEntry(
                id=pid,
                across=v.string(rp, "across", f"{key}.across", ""),
                origin=v.string(rp, "from", f"{key}.from", ""),
                destination=v.string(rp, "to", f"{key}.to", ""),
                rate=v.number(rp, "rate", f"{key}.rate", None, 0, 20_000),
                arrivals=v.string(rp, "arrivals", f"{key}.arrivals", "poisson", ARRIVALS),
                begin=begin,
                end=end,
                speed=speed or PedestrianEntry.speed,
            )
        )
    ids = [p.id for p in out]
    if len(set(ids)) != len(ids):
        raise v.fail("pedestrians", f"pedestrian flow ids must be unique, got {ids}")
    return tuple(out)


def _random_trips(v: Validator, data: dict, network: NetworkSpec) -> RandomTrips | None:
    """The [demand] table: random trips over the network (SUMO's randomTrips.py)."""
    if "demand" not in data:
        return None
    d = v.table(data["demand"], "demand", _DEMAND)
    if ("trips_per_hour" in d) == ("period" in d):
        raise v.fail("demand", "give either 'trips_per_hour' or 'period' (s between trips)")
    if "period" in d:
        rate = 3600.0 / v.number(d, "period", "demand.period", None, 0, 86_400, lo_open=True)
    else:
        rate = v.number(d, "trips_per_hour", "demand.trips_per_hour", None, 0, 1e6, lo_open=True)
    begin = v.number(d, "begin", "demand.begin", 0.0, 0, 86_400)
    end = v.optional_number(d, "end", "demand.end", lo=0, hi=86_400)
    if end is not None and end <= begin:
        raise v.fail("demand.end", f"{end:g} s is not after begin {begin:g} s")
    return RandomTrips(
        trips_per_hour=rate,
        begin=begin,
        end=end,
        seed=v.integer(d, "seed", "demand.seed", 0) if "seed" in d else None,
        min_distance=v.number(d, "min_distance", "demand.min_distance", 0.0, 0, 1e6),
        fringe_factor=v.number(d, "fringe_factor", "demand.fringe_factor", 1.0, 0, 1e6),
    )


def _network(v: Validator, data: dict) -> NetworkSpec:
    """The [network] table."""
    net = v.table(data.get("network", {}), "network", _NETWORK)
    kind = v.string(
        net, "kind", "network.kind", "four_way", ("four_way", "junction", "grid", "file")
    )
    arms: tuple = ()
    if kind == "junction":
        arms = _arms(v, net.get("arms"))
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
        junctions=_junctions(v, net, kind),
        **_grid(v, net, kind),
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
        crossings=_crossings(v, net, kind),
    )


def _crossings(v: Validator, net: dict, kind: str) -> bool:
    """network.crossings: sidewalks and zebras on a built junction or grid."""
    on = v.boolean(net, "crossings", "network.crossings", False)
    if on and kind not in ("four_way", "junction", "grid"):
        raise v.fail(
            "network.crossings",
            "builds zebras on kind = 'four_way', 'junction' or 'grid'; a network file "
            "keeps the crossings it has (netconvert --crossings.guess makes some)",
        )
    return on


def _arms(v: Validator, raw: object) -> tuple:
    """network.arms: [heading_deg, length_m] or [heading_deg, length_m, lanes]
    per arm (lanes each way on that arm, 1-4; without it network.lanes)."""

    def number(x: object) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool)

    ok = isinstance(raw, list) and len(raw) >= 3
    for a in raw if ok else ():
        ok = ok and isinstance(a, list) and len(a) in (2, 3) and all(number(x) for x in a[:2])
        if ok and len(a) == 3:
            ok = isinstance(a[2], int) and not isinstance(a[2], bool) and 1 <= a[2] <= 4
    if not ok:
        raise v.fail(
            "network.arms",
            "must be a list of at least 3 [heading_deg, length_m] or [heading_deg, "
            f"length_m, lanes] (lanes an integer 1-4) entries, got {raw!r}",
        )
    return tuple((float(a[0]), float(a[1]), *a[2:]) for a in raw)


def _junctions(v: Validator, net: dict, kind: str) -> tuple[str, ...]:
    """network.junctions: the junctions of a network file a run controls."""
    junctions = v.strings(net, "junctions", "network.junctions")
    if junctions and kind != "file":
        raise v.fail("network.junctions", "needs kind = 'file' (a grid controls all its junctions)")
    if junctions and "junction" in net:
        raise v.fail("network.junctions", "give 'junction' (one) or 'junctions' (a list), not both")
    return junctions


def _grid(v: Validator, net: dict, kind: str) -> dict:
    """The grid keys of [network] (only for kind = "grid")."""
    grid: dict = {}
    for key, default, lo, hi in (("rows", 3, 1, 20), ("columns", 3, 1, 20)):
        if key in net and kind != "grid":
            raise v.fail(f"network.{key}", "needs kind = 'grid'")
        grid[key] = v.integer(net, key, f"network.{key}", default, lo=lo, hi=hi)
    # lanes each way: on every built network (a file has its own)
    if "lanes" in net and kind == "file":
        raise v.fail("network.lanes", "needs kind = 'four_way', 'junction' or 'grid'")
    grid["lanes"] = v.integer(net, "lanes", "network.lanes", 1, lo=1, hi=4)
    if "spacing" in net and kind != "grid":
        raise v.fail("network.spacing", "needs kind = 'grid'")
    grid["spacing"] = v.number(net, "spacing", "network.spacing", 150.0, 10, 10_000)
    if kind == "grid" and grid["rows"] * grid["columns"] < 2:
        raise v.fail("network.columns", "a grid needs at least 2 junctions (rows x columns)")
    return grid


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
    flows = [_flow(v, rf, f"flows[{k}]", k, vtypes) for k, rf in enumerate(raw)]
    ids = [f.id for f in flows]
    if len(set(ids)) != len(ids):
        raise v.fail("flows", f"flow ids must be unique, got {ids}")
    return tuple(flows)


def _flow(v: Validator, rf: Any, key: str, k: int, vtypes: dict) -> FlowEntry:
    """One [[flows]] table (the ``k``-th, at ``key``)."""
    v.table(rf, key, _FLOW)
    fid = v.string(rf, "id", f"{key}.id", f"f{k + 1}")
    if not fid.replace("_", "").replace("-", "").isalnum():
        raise v.fail(f"{key}.id", f"{fid!r}: use letters, digits, '_' and '-' only")
    has_to, has_turns = "to" in rf, "turns" in rf
    if has_to == has_turns:
        raise v.fail(key, "give either 'to' (one exit edge) or 'turns' (shares)")
    vtype = v.string(rf, "vtype", f"{key}.vtype", "car")
    if vtype not in vtypes:
        raise v.fail(f"{key}.vtype", f"{vtype!r} is not a vehicle type; have: {', '.join(vtypes)}")
    begin = v.number(rf, "begin", f"{key}.begin", 0.0, 0, 86_400)
    end = v.optional_number(rf, "end", f"{key}.end", lo=0, hi=86_400)
    if end is not None and end <= begin:
        raise v.fail(f"{key}.end", f"{end:g} s is not after begin {begin:g} s")
    return FlowEntry(
        id=fid,
        origin=v.string(rf, "from", f"{key}.from"),
        to=v.string(rf, "to", f"{key}.to") if has_to else None,
        turns=_turns(v, rf, key) if has_turns else (),
        rate=v.number(rf, "rate", f"{key}.rate", None, 0, 20_000),
        arrivals=v.string(rf, "arrivals", f"{key}.arrivals", "poisson", ARRIVALS),
        begin=begin,
        end=end,
        speed=_flow_speed(v, rf, key),
        vtype=vtype,
        lane=_lane(v, rf, key),
        via=v.strings(rf, "via", f"{key}.via"),
    )


def _turns(v: Validator, rf: dict, key: str) -> tuple[tuple[str, float], ...]:
    """A flow's turn shares (name -> share), at least one and a positive sum."""
    t = v.table(rf["turns"], f"{key}.turns", None)
    if not t:
        raise v.fail(f"{key}.turns", "must name at least one turn or exit edge")
    turns = tuple((name, v.number(t, name, f"{key}.turns.{name}", 0.0, 0.0, 1e9)) for name in t)
    if sum(x for _, x in turns) <= 0:
        raise v.fail(f"{key}.turns", "the shares add up to 0; give positive shares")
    return turns


def _flow_speed(
    v: Validator, rf: dict, key: str, top: float = 50.0
) -> tuple[float, float] | None:
    """A flow's desired speeds (lo, hi) m/s, each in (0, ``top``]: one number
    or a [low, high] range (None: the lanes' limits)."""
    if "speed" not in rf:
        return None
    sp = rf["speed"]
    if not isinstance(sp, list):
        x = v.number(rf, "speed", f"{key}.speed", None, 0, top, lo_open=True)
        return (x, x)
    if len(sp) != 2:
        raise v.fail(f"{key}.speed", f"a range is [low, high], got {sp!r}")
    lo = v.number({"x": sp[0]}, "x", f"{key}.speed[0]", None, 0, top, lo_open=True)
    hi = v.number({"x": sp[1]}, "x", f"{key}.speed[1]", None, 0, top, lo_open=True)
    if hi < lo:
        raise v.fail(f"{key}.speed", f"low {lo:g} is above high {hi:g}")
    return (lo, hi)


def _param(v: Validator, name: str, value: Any) -> Any:
    """One controller parameter, type-checked against its field (so that a type
    error names the key instead of surfacing from inside the controller)."""
    key = f"controller.params.{name}"
    kind = PARAMETERS[name].type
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
    condition = v.string(
        ctl, "condition", "controller.condition", conditions.DEFAULT, conditions.names()
    )
    raw = v.table(ctl.get("params", {}), "controller.params", set(PARAMETERS))
    params = {name: _param(v, name, value) for name, value in raw.items()}
    try:
        check_params(params)
    except (TypeError, ValueError) as exc:
        raise v.fail("controller.params", str(exc)) from exc
    share = v.number(ctl, "share", "controller.share", 1.0, 0.0, 1.0)
    vtypes = v.strings(ctl, "vtypes", "controller.vtypes")
    return condition, params, share, vtypes
