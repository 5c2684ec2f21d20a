"""A scenario's ``[[pedestrians]]`` resolved on its network: which sidewalks
each flow's people walk between, checked against the network's crossings and
edges (an unknown crossing or an edge without a sidewalk is an error naming
the table's key and what the network has)."""

from __future__ import annotations

from pathlib import Path

from ..crosswalks import crossing_named, read_crossings
from ..errors import NetworkError
from ..junction import read_net
from ..pedestrians import Leg, PedestrianFlow, draw_people, legs_across, write_people
from .scenario_types import Setup


def _edges(net) -> dict[str, tuple[float, str, str]]:
    """Edge id -> (length m of its sidewalk or first lane, from node, to node)."""
    out = {}
    for e in net.getEdges(withInternal=False):
        lanes = e.getLanes()
        walk = [ln for ln in lanes if ln.allows("pedestrian")]
        length = (walk or lanes)[0].getLength()
        out[e.getID()] = (length, e.getFromNode().getID(), e.getToNode().getID())
    return out


def _walkable(net, edge: str, key: str) -> None:
    if not net.hasEdge(edge):
        raise NetworkError(f"{key}: edge {edge!r} is not in the network")
    if not any(ln.allows("pedestrian") for ln in net.getEdge(edge).getLanes()):
        raise NetworkError(f"{key}: edge {edge!r} has no lane people may walk on (no sidewalk)")


def pedestrian_flows(
    setup: Setup, net_path: Path, nodes: tuple[str, ...] | None
) -> list[PedestrianFlow]:
    """The scenario's pedestrian flows on the network at ``net_path``
    (``across`` looked up among the crossings of ``nodes``; None: all); a flow
    without ``end`` walks until the measurement window closes."""
    if not setup.pedestrians:
        return []
    net = read_net(Path(net_path))
    crossings = read_crossings(net_path, nodes)
    edges = _edges(net)
    window_end = setup.warmup + (setup.duration or 0.0)
    flows = []
    for k, p in enumerate(setup.pedestrians):
        key = f"pedestrians[{k}]"
        if p.across:
            c = crossing_named(crossings, p.across, f"{key}.across")
            legs = legs_across(c, edges)
        else:
            _walkable(net, p.origin, f"{key}.from")
            _walkable(net, p.destination, f"{key}.to")
            legs = (Leg(p.origin, p.destination),)
        end = min(p.end, window_end) if p.end is not None else window_end
        flows.append(PedestrianFlow(p.id, legs, p.rate, p.arrivals, p.begin, end, p.speed))
    return flows


def people_routes(
    setup: Setup, net_path: Path, nodes: tuple[str, ...] | None, seed: int, work: Path
) -> list[Path]:
    """The route file of the scenario's people, drawn from ``seed`` (none
    without pedestrians)."""
    walkers = [w for f in pedestrian_flows(setup, net_path, nodes) for w in draw_people(f, seed)]
    if not walkers:
        return []
    return [write_people(work / "people.rou.xml", walkers)]


def people_demand(setup: Setup) -> dict:
    """The row's pedestrian demand: ``ped_demand_h_per_flow``, people per hour
    of one ``[[pedestrians]]`` flow (the mean over the scenario's flows; one
    flow per crossing in the shipped scenarios), so that a study of pedestrian
    rates has its x axis; empty without pedestrians (rows of before)."""
    if not setup.pedestrians:
        return {}
    return {
        "ped_demand_h_per_flow": sum(p.rate for p in setup.pedestrians) / len(setup.pedestrians)
    }
