"""A scenario's network: built (netconvert) or loaded once per process, and the
scenario's vehicles checked against its movements."""

from __future__ import annotations

from pathlib import Path

from ..build import Arm, build_four_way, build_grid, build_junction
from ..demand import flow_movements
from ..errors import NetworkError
from ..junction import Junction, load_junction, read_net
from ..network import Network, controllable, load_network
from ..network_demand import flow_routes
from ..unsignalize import unsignalize_net
from .scenario import Scenario
from .scenario_types import ScenarioError
from .validation import Validator

# Process-local cache keyed by (scenario file, network spec, junction type): a
# Junction is read-only once loaded, and the nets behind it are cached on disk
# by their parameters, so a worker process reuses one per key for all its runs.
_JUNCTIONS: dict[tuple, Junction] = {}


def junction_of(sc: Scenario, junction_type: str | None = None) -> Junction:
    """Build or load the scenario's network (cached); ``junction_type``
    overrides the type (SUMO's own right-of-way models switch it)."""
    key = (sc.source, sc.network, junction_type)
    j = _JUNCTIONS.get(key)
    if j is None:
        j = _JUNCTIONS[key] = _build(sc, junction_type)
    return j


def _build(sc: Scenario, junction_type: str | None) -> Junction:
    net = sc.network
    jt = junction_type or net.junction_type
    vclass = sc.vtype.vclass
    if net.kind == "four_way":
        return load_junction(
            build_four_way(
                approach_length=net.approach_length,
                lane_width=net.lane_width,
                junction_type=jt,
                lanes=net.lanes,
                crossings=net.crossings,
            ),
            vclass=vclass,
        )
    if net.kind == "junction":
        return load_junction(
            build_junction(
                [_arm(a, net.lanes) for a in net.arms],
                lane_width=net.lane_width,
                junction_type=jt,
                crossings=net.crossings,
            ),
            vclass=vclass,
        )
    unsig: bool | str = net.unsignalize
    if junction_type is not None:
        unsig = junction_type
    return load_junction(net.path, net.junction or None, unsignalize=unsig, vclass=vclass)


def _arm(spec: tuple, lanes: int) -> Arm:
    """A scenario's arm (heading deg, length m[, lanes each way]) to build."""
    n = int(spec[2]) if len(spec) > 2 else lanes
    return Arm(spec[0], spec[1], n, n)


_NETWORKS: dict[tuple, Network] = {}


def is_network(sc: Scenario) -> bool:
    """Whether the scenario runs on a network of junctions: a grid, junctions
    listed, or a file with several junctions and none named."""
    net = sc.network
    if net.is_network or sc.base.random_trips is not None:
        return True  # random trips run on the network loop, one junction or many
    if net.kind != "file" or net.junction:
        return False
    key = ("candidates", net.path, sc.vtype.vclass)
    found = _NETWORKS.get(key)
    if found is None:
        found = _NETWORKS[key] = controllable(read_net(Path(net.path)), sc.vtype.vclass)
    return len(found) > 1


def network_of(sc: Scenario, junction_type: str | None = None) -> Network:
    """Build or load the scenario's network of junctions (cached per process);
    ``junction_type`` (SUMO's own models) sets every controlled junction's type."""
    key = (sc.source, sc.network, junction_type)
    n = _NETWORKS.get(key)
    if n is None:
        n = _NETWORKS[key] = _build_network(sc, junction_type)
    return n


def _build_network(sc: Scenario, junction_type: str | None) -> Network:
    net = sc.network
    vclass = sc.vtype.vclass
    if net.kind == "grid":
        path = build_grid(
            rows=net.rows,
            columns=net.columns,
            spacing=net.spacing,
            approach_length=net.approach_length,
            lanes=net.lanes,
            lane_width=net.lane_width,
            junction_type=junction_type or net.junction_type,
            crossings=net.crossings,
        )
        return load_network(path, vclass=vclass)
    if net.kind in ("four_way", "junction"):  # random trips on a built junction
        return load_network(junction_of(sc, junction_type).net_path, vclass=vclass)
    junctions = net.junctions or ((net.junction,) if net.junction else None)
    network = load_network(net.path, junctions, unsignalize=net.unsignalize, vclass=vclass)
    if junction_type is None:
        return network
    # SUMO's own model at every junction the braid condition controls
    nodes = network.node_ids  # a coordination unit's nodes, each retyped
    retyped = unsignalize_net(network.net_path, nodes, junction_type=junction_type)
    return load_network(retyped, nodes, vclass=vclass)


def check_demand_network(sc: Scenario) -> Network:
    """Build or load a network scenario's network and check its demand: no
    one-shot cars, every flow's edges exist and its routes can be driven."""
    v = Validator(sc.source)
    try:
        n = network_of(sc)
    except NetworkError as exc:
        raise v.fail("network", str(exc)) from exc
    if sc.vehicles:
        raise v.fail(
            "vehicles",
            "one-shot cars ([[vehicles]]) are for a single junction; on a network give "
            "[[flows]], [demand] or route files",
        )
    if not sc.base.has_demand:
        raise v.fail("flows", "a network scenario needs demand: [[flows]], [demand] or routes")
    for k, f in enumerate(sc.flows):
        try:
            routes = flow_routes(n, f.origin, f.to, f.turns, f.via)
        except NetworkError as exc:
            raise v.fail(f"flows[{k}]", str(exc)) from exc
        for route, _ in routes:
            # from = to: a one-edge trip reaches no junction yet counted as traffic
            # (a flow through signalized junctions only is SUMO's background traffic)
            if len(route) < 2:
                raise v.fail(
                    f"flows[{k}]",
                    f"its route is the one edge {route[0]}: it reaches no junction "
                    "(give a 'to' beyond one)",
                )
    check_people(v, sc, n.net_path, None)
    return n


def check_people(
    v: Validator, sc: Scenario, net_path: str | Path, nodes: tuple[str, ...] | None
) -> None:
    """Every ``[[pedestrians]]`` table's crossing or sidewalk edges exist on
    the network at ``net_path`` (crossings of ``nodes``; None: any)."""
    from .pedestrian_demand import pedestrian_flows

    try:
        pedestrian_flows(sc.base, net_path, nodes)
    except NetworkError as exc:
        key, _, reason = str(exc).partition(": ")
        raise v.fail(key, reason) from exc


def check_network(sc: Scenario) -> Junction | Network:
    """Build or load the scenario's network and check everything that needs it:
    the junction is not signalized (or is unsignalized), every vehicle's
    movement, lane and start position exist, every flow's turns and lane, and no
    speed (the swept ones included) is above its approach lane's limit.
    :class:`ScenarioError` names the key."""
    if is_network(sc):
        return check_demand_network(sc)
    v = Validator(sc.source)
    try:
        j = junction_of(sc)
    except NetworkError as exc:
        raise v.fail("network", str(exc)) from exc
    if j.signalized:
        raise v.fail(
            "network.unsignalize",
            f"junction {j.id!r} is controlled by a traffic light (type {j.type}); braid "
            "cars would drive through its signals: set unsignalize = true",
        )
    have = {(m.from_edge, m.to_edge) for m in j.movements}
    for k, x in enumerate(sc.vehicles):
        key = f"vehicles[{k}]"
        for dest in (x.destination, *sc.swept(f"vehicles.{x.id}.to")):
            if (x.origin, dest) not in have:
                raise v.fail(
                    key,
                    f"junction {j.id} has no movement {x.origin}->{dest} for vehicle "
                    f"class {j.vclass!r}; it has: "
                    f"{', '.join(sorted(f'{a}->{b}' for a, b in have))}",
                )
            try:
                m = j.movement(x.origin, dest, lane=x.lane)
            except NetworkError as exc:
                raise v.fail(f"{key}.lane", str(exc)) from exc
            starts = (x.start, *sc.swept(f"vehicles.{x.id}.start"))
            if max(starts) > m.approach_span.sumo_length:
                raise v.fail(
                    f"{key}.start",
                    f"{max(starts)} m is beyond the approach lane "
                    f"(allowed: 0 to {m.approach_span.sumo_length:g} m)",
                )
            speeds = (x.speed, *sc.swept(f"vehicles.{x.id}.speed"))
            _check_speed(v, f"{key}.speed", speeds, m)
    for k, f in enumerate(sc.flows):
        key = f"flows[{k}]"
        try:
            moves = flow_movements(j, f.origin, f.to, f.turns, f.lane)
        except NetworkError as exc:
            hint = ""
            if sc.network.kind == "file":
                hint = (
                    "; to route flows through several junctions of the network, list them "
                    f"(network.junctions = [{j.id!r}, ...]) instead of network.junction"
                )
            raise v.fail(key, str(exc) + hint) from exc
        if f.speed is not None:
            for m, _ in moves:
                _check_speed(v, f"{key}.speed", f.speed, m)
    check_people(v, sc, j.net_path, j.node_ids)
    return j


def _check_speed(v: Validator, key: str, speeds, m) -> None:
    top = max(float(s) for s in speeds)
    if top > m.speed_limit + 1e-9:
        raise v.fail(
            key,
            f"{top:g} m/s is above the speed limit {m.speed_limit:g} m/s of approach "
            f"lane {m.from_lane}",
        )


__all__ = ["ScenarioError", "check_network", "is_network", "junction_of", "network_of"]
