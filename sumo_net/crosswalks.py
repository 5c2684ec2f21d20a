"""Pedestrian crossings of a SUMO network, read from its ``.net.xml``.

SUMO models a crossing as an internal edge of function ``crossing`` at a
junction, its one lane's shape the crossing's centre line, walked between the
junction's walking areas (``function="walkingarea"``), which join it to the
sidewalks (lanes that allow only pedestrians). A crossing has priority (a zebra:
vehicles yield to people on or stepping onto it) when its entering connections
are major (``state="M"``); otherwise people wait for a gap.

The net is read with ElementTree rather than sumolib: sumolib does not keep a
crossing's crossed edges nor its connections' states.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import NetworkError


@dataclass(frozen=True)
class Crossing:
    """One pedestrian crossing: SUMO's edge id (``:C_c0``), its junction, the
    road edges it crosses, whether people have priority on it (a zebra), its
    width (m) and centre line ((k, 2) m, network coordinates, from ``start_area``
    to ``end_area``, the walking areas at its two ends), and the sidewalk edges
    that meet each walking area."""

    id: str
    node: str
    crossed: tuple[str, ...]
    priority: bool
    width: float
    centre: np.ndarray
    start_area: str
    end_area: str
    start_edges: tuple[str, ...] = ()
    end_edges: tuple[str, ...] = ()

    @property
    def length(self) -> float:
        """Length (m) of the centre line."""
        return float(np.sum(np.hypot(*np.diff(self.centre, axis=0).T)))


def _shape(text: str) -> np.ndarray:
    return np.array([[float(c) for c in p.split(",")[:2]] for p in text.split()], dtype=float)


def _walking_edges(root: ET.Element) -> dict[str, set[str]]:
    """Walking area -> the normal edges whose sidewalks meet it (connections in
    either direction)."""
    normal = {
        e.get("id")
        for e in root.iter("edge")
        if e.get("function") is None
        and any("pedestrian" in (ln.get("allow") or "").split() for ln in e.iter("lane"))
    }
    meets: dict[str, set[str]] = {}
    for c in root.iter("connection"):
        a, b = c.get("from", ""), c.get("to", "")
        if b.startswith(":") and a in normal:
            meets.setdefault(b, set()).add(a)
        if a.startswith(":") and b in normal:
            meets.setdefault(a, set()).add(b)
    return meets


def read_crossings(
    net_path: str | Path, nodes: tuple[str, ...] | None = None
) -> tuple[Crossing, ...]:
    """Every pedestrian crossing of the network (of ``nodes`` only, when given),
    sorted by id."""
    try:
        root = ET.parse(net_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise NetworkError(f"{net_path}: cannot read the network: {exc}") from exc
    into: dict[str, tuple[str, str]] = {}  # crossing -> (walking area before it, state)
    out_of: dict[str, str] = {}
    for c in root.iter("connection"):
        a, b = c.get("from", ""), c.get("to", "")
        if "_c" in b and b.startswith(":"):
            into[b] = (a, c.get("state", ""))
        if "_c" in a and a.startswith(":"):
            out_of[a] = b
    meets = _walking_edges(root)
    found = []
    for e in root.iter("edge"):
        if e.get("function") != "crossing":
            continue
        cid = e.get("id", "")
        lane = e.find("lane")
        if lane is None or cid not in into or cid not in out_of:
            continue
        node = cid[1:].rsplit("_c", 1)[0]
        if nodes is not None and node not in nodes:
            continue
        start, state = into[cid]
        end = out_of[cid]
        found.append(
            Crossing(
                id=cid,
                node=node,
                crossed=tuple((e.get("crossingEdges") or "").split()),
                priority=state == "M",
                width=float(lane.get("width", "4")),
                centre=_shape(lane.get("shape", "")),
                start_area=start,
                end_area=end,
                start_edges=tuple(sorted(meets.get(start, ()))),
                end_edges=tuple(sorted(meets.get(end, ()))),
            )
        )
    return tuple(sorted(found, key=lambda c: c.id))


def crossing_named(crossings: tuple[Crossing, ...], name: str, where: str) -> Crossing:
    """The crossing ``name`` names: its SUMO id (``:C_c0``) or, on a built
    junction, an arm's name (the crossing over ``<arm>2C`` and ``C2<arm>``).
    Unknown: NetworkError listing what there is (``where``: the file and key)."""
    for c in crossings:
        if c.id == name or set(c.crossed) == {f"{name}2C", f"C2{name}"}:
            return c
    have = ", ".join(c.id for c in crossings) or "none"
    raise NetworkError(f"{where}: no pedestrian crossing {name!r}; the network has: {have}")


def walk_across(c: Crossing) -> tuple[str, str]:
    """Sidewalk edges (from, to) of a walk across ``c`` from its start to its
    end: the ones along the crossed road where there are (a person walks up the
    road to the zebra and on along it), else the first of each end's."""
    if not c.start_edges or not c.end_edges:
        raise NetworkError(f"crossing {c.id}: a walking area at its ends has no sidewalk")

    def pick(edges: tuple[str, ...]) -> str:
        along = [e for e in edges if e in c.crossed]
        return (along or list(edges))[0]

    return pick(c.start_edges), pick(c.end_edges)
