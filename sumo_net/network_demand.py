"""Demand on a network of junctions: flows between any two edges (routed on the
network) and random trips for a town (SUMO's ``randomTrips.py``).

A flow is drawn as on one junction (:mod:`sumo_net.demand`: our own seeded
draw of departure times, destinations and desired speeds), but each vehicle
gets a whole route: the fastest one from its entry edge to its destination,
through the flow's ``via`` edges (sumolib's router). Random trips are SUMO's:
randomTrips.py draws them from the experiment's seed and checks that each can
be routed (``--validate``, duarouter); SUMO routes each trip when it departs.

Units: s, m/s, veh/h.
"""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .demand import arrivals, vtype_element
from .errors import NetworkError
from .network import Network
from .specs import VehicleType
from .sumo_home import sumo_binary, sumo_roots

TURN_CLASSES = ("left", "straight", "right")


@dataclass(frozen=True)
class NetworkFlow:
    """One flow on a network: ``routes`` (edge ids) with their shares (summing
    to 1), ``rate`` veh/h from ``begin`` to ``end`` s, ``arrivals`` and desired
    speeds uniform in ``speed`` (m/s; None: the entry lane's limit)."""

    id: str
    routes: tuple[tuple[tuple[str, ...], float], ...]
    rate: float
    begin: float
    end: float
    arrivals: str = "poisson"
    speed: tuple[float, float] | None = None
    vtype: VehicleType = VehicleType()


@dataclass(frozen=True)
class RoutedVehicle:
    """One vehicle of a network flow: when it is due (s), its route, its
    desired speed (m/s), its type and the speed limit of its entry (m/s)."""

    id: str
    flow: str
    depart: float
    route: tuple[str, ...]
    speed: float
    vtype: VehicleType
    entry_limit: float


def flow_routes(
    network: Network,
    origin: str,
    to: str | None,
    turns: Sequence[tuple[str, float]],
    via: Sequence[str] = (),
) -> tuple[tuple[tuple[str, ...], float], ...]:
    """The routes of a flow entering at edge ``origin``: to the one edge ``to``
    or split by ``turns`` ((edge id, share), or left / straight / right at the
    first junction on the way, ending on that junction's exit edge), through
    ``via``; NetworkError names the edge that is missing or cannot be reached."""
    if not network.net.hasEdge(origin):
        raise NetworkError(f"{network.source_path}: no edge {origin!r} to enter from")
    wanted = [(to, 1.0)] if to is not None else [(n, x) for n, x in turns if x > 0]
    total = sum(x for _, x in wanted)
    out: list[tuple[tuple[str, ...], float]] = []
    for name, share in wanted:
        if name in TURN_CLASSES:
            exits = _turn_exits(network, origin, name)
            out += [(network.route(origin, e, via), share / total / len(exits)) for e in exits]
        else:
            out.append((network.route(origin, name, via), share / total))
    return tuple(out)


def _turn_exits(network: Network, origin: str, turn: str) -> list[str]:
    """Exit edges of the turn class ``turn`` at the junction ``origin`` leads to."""
    node = network.net.getEdge(origin).getToNode().getID()
    j = network.by_id.get(node)
    if j is None:
        raise NetworkError(
            f"edge {origin} does not lead to a braid-controlled junction; give the "
            "destination as an edge id (to = '...' or turns = {{ edge = share }})"
        )
    exits = sorted({m.to_edge for m in j.movements if m.from_edge == origin and m.turn == turn})
    if not exits:
        have = sorted({f"{m.turn} ({m.to_edge})" for m in j.movements if m.from_edge == origin})
        raise NetworkError(
            f"no movement {turn!r} from {origin} at junction {node!r}; it has: {', '.join(have)}"
        )
    return exits


def draw_network_flow(flow: NetworkFlow, network: Network, seed: int) -> list[RoutedVehicle]:
    """The vehicles of one flow, reproducible from ``seed`` and the flow's id
    (the same draw as :func:`sumo_net.demand.draw_flow`, routes for movements)."""
    times, pick, u = arrivals(
        flow.id,
        rate=flow.rate,
        begin=flow.begin,
        end=flow.end,
        process=flow.arrivals,
        shares=[p for _, p in flow.routes],
        seed=seed,
    )
    out = []
    for k, (t, ri, uk) in enumerate(zip(times, pick, u, strict=True)):
        route = flow.routes[ri][0]
        limit = float(network.net.getEdge(route[0]).getSpeed())
        lo, hi = flow.speed if flow.speed else (limit, limit)
        speed = lo + (hi - lo) * uk
        out.append(RoutedVehicle(f"{flow.id}.{k}", flow.id, t, route, speed, flow.vtype, limit))
    return out


def write_network_routes(path: Path, vehicles: Sequence[RoutedVehicle]) -> Path:
    """A SUMO route file with the vehicles' types, one route per distinct edge
    list and the vehicles in departure order (SUMO inserts each on the best
    lane for its route, never into occupied space)."""
    root = ET.Element("routes")
    for vt in {v.vtype.id: v.vtype for v in vehicles}.values():
        vtype_element(root, vt)
    ids: dict[tuple[str, ...], str] = {}
    for v in vehicles:
        if v.route not in ids:
            ids[v.route] = f"bj.net_route_{len(ids)}"
            ET.SubElement(root, "route", {"id": ids[v.route], "edges": " ".join(v.route)})
    for v in sorted(vehicles, key=lambda v: (v.depart, v.id)):
        ET.SubElement(
            root,
            "vehicle",
            {
                "id": v.id,
                "type": v.vtype.id,
                "route": ids[v.route],
                "depart": f"{v.depart:.2f}",
                "departLane": "best",
                "departPos": "base",
                "departSpeed": "max",
                "speedFactor": repr(v.speed / v.entry_limit),
            },
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def random_trips(
    network: Network,
    path: Path,
    *,
    trips_per_hour: float,
    begin: float,
    end: float,
    seed: int,
    vtype: VehicleType,
    min_distance: float = 0.0,
    fringe_factor: float = 1.0,
) -> Path:
    """Random trips over ``network`` written to ``path`` by SUMO's
    randomTrips.py (validated: every trip can be routed for the vehicle
    class), with our vehicle type ``vtype`` prepended."""
    found = [r / "tools" / "randomTrips.py" for r in sumo_roots()]
    script = next((f for f in found if f.is_file()), None)
    if script is None:
        raise NetworkError(
            "SUMO's tools/randomTrips.py was not found; looked in: "
            + ", ".join(str(f) for f in found)
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = path.with_name(f".raw-{path.name}")
    args = _trip_args(
        network,
        raw,
        trips_per_hour=trips_per_hour,
        begin=begin,
        end=end,
        seed=seed,
        vtype=vtype,
        min_distance=min_distance,
        fringe_factor=fringe_factor,
    )
    # randomTrips' --validate runs duarouter, found on PATH
    env_bin = str(sumo_binary("duarouter").parent)
    env = {**os.environ, "PATH": env_bin + os.pathsep + os.environ.get("PATH", "")}
    proc = subprocess.run(
        [sys.executable, str(script), *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=path.parent,
    )
    if proc.returncode != 0 or not raw.is_file():
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-8:]
        raise NetworkError("randomTrips.py failed:\n  " + "\n  ".join(tail))
    tree = ET.parse(raw)
    root = tree.getroot()
    root.insert(0, vtype_element(ET.Element("x"), vtype))
    tree.write(path, encoding="utf-8", xml_declaration=True)
    raw.unlink()
    for extra in path.parent.glob(f".raw-{path.stem}*"):
        extra.unlink(missing_ok=True)
    return path


def _trip_args(
    network: Network,
    raw: Path,
    *,
    trips_per_hour: float,
    begin: float,
    end: float,
    seed: int,
    vtype: VehicleType,
    min_distance: float,
    fringe_factor: float,
) -> list[str]:
    """randomTrips.py's command line (the script itself not included)."""
    return [
        "-n",
        str(network.net_path),
        "-o",
        str(raw),
        "--begin",
        repr(float(begin)),
        "--end",
        repr(float(end)),
        "--insertion-rate",
        repr(float(trips_per_hour)),
        "--seed",
        str(int(seed)),
        "--vclass",
        network.vclass,
        "--fringe-factor",
        repr(float(fringe_factor)),
        "--min-distance",
        repr(float(min_distance)),
        "--prefix",
        "rt.",
        "--trip-attributes",
        f'type="{vtype.id}" departLane="best" departPos="base" departSpeed="max"',
        "--validate",
    ]
