"""Pedestrian demand: flows of people walking across crossings or between
sidewalk edges, drawn reproducibly and written as SUMO ``<person>`` elements
(SUMO walks them with its striping model).

A walk across a crossing starts on a sidewalk :data:`WALK_UP` m before the
crossing's walking area (a person walks up to the kerb in sight of the cars)
and ends as far beyond it; a flow across a crossing sends each person one way or
the other with equal chance.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .crosswalks import Crossing, walk_across
from .demand import arrivals
from .errors import NetworkError

#: How far (m) before and beyond a crossing a walk across it starts and ends.
WALK_UP = 20.0
#: Walking speeds (m/s) of a flow that gives none (HCM's 3.5 ft/s design speed
#: to a brisk 1.5 m/s).
DEFAULT_WALKING_SPEED = (1.07, 1.5)
#: SUMO's pedestrian type, every person ours walks as.
PEDESTRIAN_TYPE = "DEFAULT_PEDTYPE"


@dataclass(frozen=True)
class Leg:
    """Where a person walks: from sidewalk edge ``origin`` at ``depart_pos``
    to edge ``destination`` at ``arrival_pos`` (m from each edge's start; None:
    SUMO's default), across ``crossing`` (its id, "" when not one walk across)."""

    origin: str
    destination: str
    depart_pos: float | None = None
    arrival_pos: float | None = None
    crossing: str = ""


@dataclass(frozen=True)
class PedestrianFlow:
    """People per hour (``rate``) from ``begin`` to ``end`` s, each taking one
    of ``legs`` with equal chance, at a walking speed drawn uniformly from
    ``speed`` (m/s)."""

    id: str
    legs: tuple[Leg, ...]
    rate: float
    arrivals: str = "poisson"
    begin: float = 0.0
    end: float = 3600.0
    speed: tuple[float, float] = DEFAULT_WALKING_SPEED


@dataclass(frozen=True)
class Walker:
    """One person of a flow: id, depart time (s), leg and walking speed (m/s)."""

    id: str
    flow: str
    depart: float
    leg: Leg
    speed: float


def _position(length: float, ends_at_node: bool) -> float:
    """A position :data:`WALK_UP` m from the junction end of an edge of
    ``length`` m (its end when the edge ends at the junction, else its start)."""
    d = min(WALK_UP, 0.5 * length)
    return length - d if ends_at_node else d


def legs_across(c: Crossing, edges: dict[str, tuple[float, str, str]]) -> tuple[Leg, Leg]:
    """Both directions of a walk across ``c``; ``edges``: edge id -> (length m,
    from node, to node) of the network."""
    a, b = walk_across(c)
    for e in (a, b):
        if e not in edges:
            raise NetworkError(f"crossing {c.id}: its sidewalk edge {e} is not in the network")
    la, _, ta = edges[a]
    lb, _, tb = edges[b]
    pa, pb = _position(la, ta == c.node), _position(lb, tb == c.node)
    return Leg(a, b, pa, pb, c.id), Leg(b, a, pb, pa, c.id)


def draw_people(flow: PedestrianFlow, seed: int) -> list[Walker]:
    """The people of one flow, reproducible from ``seed`` and the flow's id
    (the same arrival process as a vehicle flow's)."""
    shares = [1.0 / len(flow.legs)] * len(flow.legs)
    times, pick, u = arrivals(
        f"ped:{flow.id}",
        rate=flow.rate,
        begin=flow.begin,
        end=flow.end,
        process=flow.arrivals,
        shares=shares,
        seed=seed,
    )
    lo, hi = flow.speed
    return [
        Walker(f"ped.{flow.id}.{k}", flow.id, t, flow.legs[i], lo + (hi - lo) * uk)
        for k, (t, i, uk) in enumerate(zip(times, pick, u, strict=True))
    ]


def write_people(path: Path, walkers: Sequence[Walker]) -> Path:
    """A SUMO route file with the people in departure order (SUMO wants them
    sorted), each one walk at its own speed."""
    root = ET.Element("routes")
    for w in sorted(walkers, key=lambda w: (w.depart, w.id)):
        attrs = {"id": w.id, "depart": f"{w.depart:.2f}", "type": PEDESTRIAN_TYPE}
        if w.leg.depart_pos is not None:
            attrs["departPos"] = f"{w.leg.depart_pos:.2f}"
        person = ET.SubElement(root, "person", attrs)
        walk = {"from": w.leg.origin, "to": w.leg.destination, "speed": f"{w.speed:.3f}"}
        if w.leg.arrival_pos is not None:
            walk["arrivalPos"] = f"{w.leg.arrival_pos:.2f}"
        ET.SubElement(person, "walk", walk)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path
