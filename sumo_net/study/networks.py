"""A scenario's network: built (netconvert) or loaded once per process, and the
scenario's vehicles checked against its movements."""

from __future__ import annotations

from ..build import build_four_way, build_junction
from ..errors import NetworkError
from ..junction import Junction, load_junction
from .scenario import Scenario, ScenarioError, Validator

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
    if net.kind == "four_way":
        return load_junction(
            build_four_way(
                approach_length=net.approach_length, lane_width=net.lane_width, junction_type=jt
            )
        )
    if net.kind == "junction":
        return load_junction(
            build_junction(list(net.arms), lane_width=net.lane_width, junction_type=jt)
        )
    unsig: bool | str = net.unsignalize
    if junction_type is not None:
        unsig = junction_type
    return load_junction(net.path, net.junction or None, unsignalize=unsig)


def check_network(sc: Scenario) -> Junction:
    """Build or load the scenario's network and check every vehicle's movement
    and start position against it; :class:`ScenarioError` names the key."""
    v = Validator(sc.source)
    try:
        j = junction_of(sc)
    except NetworkError as exc:
        raise v.fail("network", str(exc)) from exc
    have = {(m.from_edge, m.to_edge) for m in j.movements}
    for k, x in enumerate(sc.vehicles):
        if (x.origin, x.destination) not in have:
            raise v.fail(
                f"vehicles[{k}]",
                f"junction {j.id} has no movement "
                f"{x.origin}->{x.destination}; it has: "
                f"{', '.join(sorted(f'{a}->{b}' for a, b in have))}",
            )
        m = j.movement(x.origin, x.destination)
        if x.start > m.lanes[0].sumo_length:
            raise v.fail(
                f"vehicles[{k}].start",
                f"{x.start} m is beyond the approach lane "
                f"(allowed: 0 to {m.lanes[0].sumo_length:g} m)",
            )
    return j


__all__ = ["ScenarioError", "check_network", "junction_of"]
