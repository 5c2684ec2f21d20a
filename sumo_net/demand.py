"""Demand flows: vehicles drawn from rates (veh/h), arrival processes and turn
shares, written as a SUMO route file.

We draw every vehicle ourselves (departure time, movement, desired speed) from the
experiment's seed instead of using SUMO's ``<flow>``: one seeded draw per flow
(independent of the other flows and of SUMO's random stream) makes a run
reproducible and lets the co-simulation know each vehicle's desired speed and
movement before SUMO inserts it. SUMO inserts them with its own insertion checks
(``departPos="base"``, ``departSpeed="max"``: never into occupied space).

Units: s, m/s, veh/h.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import NetworkError
from .junction import Junction, Movement
from .specs import VehicleType


@dataclass(frozen=True)
class Flow:
    """One flow resolved on a junction: ``movements`` with their shares (summing
    to 1), ``rate`` veh/h from ``begin`` to ``end`` s, arrivals ``poisson``
    (exponential headways) or ``uniform`` (equal headways, random phase),
    desired speeds uniform in ``speed`` (m/s; None: each approach lane's limit)."""

    id: str
    movements: tuple[tuple[Movement, float], ...]
    rate: float
    begin: float
    end: float
    arrivals: str = "poisson"
    speed: tuple[float, float] | None = None
    vtype: VehicleType = VehicleType()


@dataclass(frozen=True)
class DemandVehicle:
    """One vehicle of a flow: when it is due (s), its movement, its desired speed
    (m/s) and type."""

    id: str
    flow: str
    depart: float
    movement: Movement
    speed: float
    vtype: VehicleType


def flow_movements(
    junction: Junction,
    origin: str,
    to: str | None,
    turns: Sequence[tuple[str, float]],
    lane: int | None = None,
) -> tuple[tuple[Movement, float], ...]:
    """The movements of a flow from approach edge ``origin``: to the one exit
    ``to``, or split by ``turns`` ((left | straight | right | exit edge id,
    share)); a turn class with several exits splits its share equally. ``lane``
    (an index on ``origin``) picks the approach lane, else the rightmost lane
    that makes the movement (movements are only on lanes the junction's vehicle
    class may use)."""
    mine = [m for m in junction.movements if m.from_edge == origin]
    if not mine:
        have = ", ".join(junction.approach_edges)
        raise NetworkError(
            f"junction {junction.id!r} has no approach edge {origin!r}; it has: {have}"
        )
    wanted = [(to, 1.0)] if to is not None else list(turns)
    total = sum(share for _, share in wanted)
    out: list[tuple[Movement, float]] = []
    for name, share in wanted:
        if share <= 0:
            continue
        exits = sorted({m.to_edge for m in mine if m.turn == name or m.to_edge == name})
        if not exits:
            have = sorted({f"{m.turn} ({m.to_edge})" for m in mine})
            raise NetworkError(
                f"no movement {name!r} from {origin} at junction {junction.id!r}; "
                f"it has: {', '.join(have)}"
            )
        for exit_edge in exits:
            out.append(
                (junction.movement(origin, exit_edge, lane=lane), share / total / len(exits))
            )
    return tuple(out)


def arrivals(
    flow_id: str,
    *,
    rate: float,
    begin: float,
    end: float,
    process: str,
    shares: Sequence[float],
    seed: int,
) -> tuple[list[float], list[int], list[float]]:
    """One flow's draw, reproducible from ``seed`` and ``flow_id``: due times
    (s) of ``rate`` veh/h from ``begin`` to ``end`` (``process`` poisson or
    uniform), each vehicle's choice (an index into ``shares``) and a uniform
    number in [0, 1) for its desired speed."""
    rng = np.random.default_rng([int(seed), zlib.crc32(flow_id.encode()), 0xF10])
    span = end - begin
    if rate <= 0 or span <= 0:
        return [], [], []
    headway = 3600.0 / rate
    if process == "uniform":
        times = begin + headway * (rng.random() + np.arange(int(math.ceil(span / headway))))
    elif process == "poisson":
        n = int(span / headway * 1.5 + 10 * math.sqrt(span / headway) + 10)
        times = begin + np.cumsum(rng.exponential(headway, n))
    else:
        raise ValueError(f"arrivals must be 'poisson' or 'uniform', got {process!r}")
    times = times[times < end]
    pick = rng.choice(len(shares), size=len(times), p=list(shares))
    u = rng.random(len(times))
    return times.tolist(), pick.tolist(), u.tolist()


def draw_flow(flow: Flow, seed: int) -> list[DemandVehicle]:
    """The vehicles of one flow, reproducible from ``seed`` and the flow's id."""
    times, pick, u = arrivals(
        flow.id,
        rate=flow.rate,
        begin=flow.begin,
        end=flow.end,
        process=flow.arrivals,
        shares=[p for _, p in flow.movements],
        seed=seed,
    )
    moves = [m for m, _ in flow.movements]
    out = []
    for k, (t, mi, uk) in enumerate(zip(times, pick, u, strict=True)):
        m = moves[mi]
        lo, hi = flow.speed if flow.speed else (m.speed_limit, m.speed_limit)
        out.append(DemandVehicle(f"{flow.id}.{k}", flow.id, t, m, lo + (hi - lo) * uk, flow.vtype))
    return out


def write_routes(path: Path, vehicles: Sequence[DemandVehicle]) -> Path:
    """A SUMO route file with the vehicles' types, one route per movement and the
    vehicles in departure order (SUMO wants them sorted)."""
    root = ET.Element("routes")
    for vt in {v.vtype.id: v.vtype for v in vehicles}.values():
        vtype_element(root, vt)
    for m in sorted({v.movement for v in vehicles}, key=lambda m: m.index):
        ET.SubElement(root, "route", {"id": route_id(m), "edges": f"{m.from_edge} {m.to_edge}"})
    for v in sorted(vehicles, key=lambda v: (v.depart, v.id)):
        m = v.movement
        ET.SubElement(
            root,
            "vehicle",
            {
                "id": v.id,
                "type": v.vtype.id,
                "route": route_id(m),
                "depart": f"{v.depart:.2f}",
                "departLane": m.from_lane.rsplit("_", 1)[1],
                "departPos": "base",
                "departSpeed": "max",
                "arrivalLane": m.to_lane.rsplit("_", 1)[1],
                # SUMO's desired speed is speedFactor x the lane's limit
                "speedFactor": repr(v.speed / m.speed_limit),
            },
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def vtype_element(parent: ET.Element, vt: VehicleType) -> ET.Element:
    """A ``<vType>`` of ours under ``parent`` (no speed deviation: desired
    speeds are drawn)."""
    return ET.SubElement(
        parent,
        "vType",
        {
            "id": vt.id,
            "vClass": vt.vclass,
            "length": repr(vt.length),
            "width": repr(vt.width),
            "maxSpeed": repr(vt.max_speed),
            "accel": repr(vt.accel),
            "decel": repr(vt.decel),
            "emergencyDecel": repr(vt.emergency_decel),
            "minGap": repr(vt.min_gap),
            "speedDev": "0",
        },
    )


def route_id(m: Movement) -> str:
    """Our route id of a movement (prefixed so that it never meets a user's)."""
    return f"bj.route_{m.index}"
