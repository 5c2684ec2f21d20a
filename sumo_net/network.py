"""A network of junctions: every junction a run braid-controls, read from one
SUMO network, and the way a vehicle's route crosses them.

A vehicle's *legs* are the movements its route makes at the controlled
junctions, in driving order (a route that crosses no controlled junction has
none). Each junction's movements carry its own indices (``Movement.index`` is
local to ``Movement.junction``), so that one junction's scene and decisions do
not depend on the others'. Between two junctions the exit lane of one is the
approach lane of the next: a vehicle there belongs to the next junction (it
negotiates there) and is still seen, past its exit, by the one it left.

Units: m, s, m/s.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sumolib
from shapely import STRtree
from shapely.geometry import MultiPoint, Polygon
from shapely.ops import unary_union

from .errors import NetworkError
from .junction import (
    DEFAULT_VCLASS,
    UNIT_SEP,
    Junction,
    Movement,
    is_signalized,
    movements_of,
    read_net,
    road_incoming,
    unit_movements,
)

#: The farthest (m) from a junction's centre that its scene reaches: a car there
#: is seen by the junction's braid cars (a movement's path may end nearer).
SCENE_REACH = 120.0
#: Junctions whose boxes lie closer than this (m, about a car's length) are one
#: coordination unit (:func:`sumo_net.junction.unit_movements`): a link between
#: them cannot hold a car that stops.
JOIN_GAP = 5.0


@dataclass(eq=False)
class Network:
    """The braid-controlled junctions of one SUMO network (``junctions``, in id
    order) and the network itself (sumolib, internal lanes included)."""

    net_path: Path
    source_path: Path
    junctions: tuple[Junction, ...]
    net: sumolib.net.Net = field(repr=False)
    vclass: str = DEFAULT_VCLASS
    #: signalized junctions left to SUMO (their vehicles obey the signal)
    signalized: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        self.by_id = {j.id: j for j in self.junctions}
        self._lane_nodes: dict[str, frozenset[str]] = {}
        # (from edge, to edge) -> the movements making that turn, rightmost lane first
        self._turns: dict[tuple[str, str], list[Movement]] = {}
        self._by_lane: dict[tuple[str, str], Movement] = {}
        self._ends_inside: dict[tuple[str, ...], Movement] = {}
        near: dict[str, set[str]] = {}
        self._longest = max((len(m.edges) for j in self.junctions for m in j.movements), default=2)
        #: SUMO node id -> the controlled junction (or unit) it belongs to
        self.unit_of = {n: j.id for j in self.junctions for n in j.node_ids}
        for j in self.junctions:
            for key, m in j.lane_movements().items():
                self._by_lane.setdefault(key, m)
            for m in j.movements:
                self._turns.setdefault(m.edges, []).append(m)
                # a trip may end on a link inside a unit: the part of a movement
                # up to that link (randomTrips ends trips on 0.2 m links)
                for k in range(2, len(m.edges)):
                    self._ends_inside.setdefault(m.edges[:k], m)
                for span in m.lanes:
                    near.setdefault(span.lane_id, set()).add(j.id)
                for edge in m.lead_edges:  # every lane of a lead-in, not only the path's
                    for lane in self.net.getEdge(edge).getLanes():
                        near.setdefault(lane.getID(), set()).add(j.id)
        #: lane id -> the controlled junctions whose movements run on it (an
        #: approach, an internal lane, an exit: a link is both junctions')
        self.lane_junctions = {lane: tuple(sorted(js)) for lane, js in near.items()}
        # every junction's centre (m) and the reach of its scene: as far as its
        # movements' paths go, at most SCENE_REACH (a long rural approach would
        # bring cars far away into every decision)
        centres, reach = [], []
        for j in self.junctions:
            c = j.centre(self.net)
            far = max(float(np.hypot(*(m.polyline.points - c).T).max()) for m in j.movements)
            centres.append(c)
            reach.append(min(far, SCENE_REACH))
        self.centres = np.array(centres).reshape(-1, 2)
        self.reach = np.array(reach)

    def may_meet(self, lane_a: str, lane_b: str) -> bool:
        """Whether vehicles on two lanes can touch: the same edge, or lanes at a
        common node (an internal lane is at its junction). Two roads that cross
        in the plane without a node are at different levels (a bridge): cars
        there overlap in x, y and never meet."""
        return not self._nodes_of(lane_a).isdisjoint(self._nodes_of(lane_b))

    def _nodes_of(self, lane: str) -> frozenset[str]:
        nodes = self._lane_nodes.get(lane)
        if nodes is None:
            if lane.startswith(":"):
                nodes = frozenset((lane[1:].rsplit("_", 2)[0],))
            elif self.net.hasEdge(lane.rsplit("_", 1)[0]):
                e = self.net.getEdge(lane.rsplit("_", 1)[0])
                nodes = frozenset((e.getFromNode().getID(), e.getToNode().getID(), e.getID()))
            else:
                nodes = frozenset((lane,))
            self._lane_nodes[lane] = nodes
        return nodes

    def near_junctions(self, pos: np.ndarray) -> list[np.ndarray]:
        """Per controlled junction (in order), the indices of the positions
        ``pos`` (n, 2) m within its scene's reach."""
        if not len(pos):
            return [np.zeros(0, dtype=int) for _ in self.junctions]
        d2 = ((pos[None, :, :] - self.centres[:, None, :]) ** 2).sum(axis=-1)
        inside = d2 < (self.reach**2)[:, None]
        return [np.flatnonzero(row) for row in inside]

    def junctions_on_lane(self, lane: str) -> tuple[str, ...]:
        """The controlled junctions a vehicle on ``lane`` is near: those whose
        movements use the lane, or the junction of an internal lane."""
        found = self.lane_junctions.get(lane)
        if found is not None:
            return found
        if lane.startswith(":"):  # ":<junction>_<link>_<lane>"
            jid = self.unit_of.get(lane[1:].rsplit("_", 2)[0])
            if jid is not None:
                return (jid,)
        return ()

    @property
    def id(self) -> str:
        """A name for messages and rows: the network file's stem."""
        return self.source_path.name.split(".")[0]

    @property
    def junction_ids(self) -> tuple[str, ...]:
        return tuple(j.id for j in self.junctions)

    @property
    def node_ids(self) -> tuple[str, ...]:
        """SUMO's nodes of the controlled junctions (a unit's each), in order."""
        return tuple(n for j in self.junctions for n in j.node_ids)

    def junction(self, junction_id: str) -> Junction:
        try:
            return self.by_id[junction_id]
        except KeyError:
            raise NetworkError(
                f"{self.source_path}: junction {junction_id!r} is not braid-controlled; "
                f"controlled: {', '.join(self.junction_ids)}"
            ) from None

    def legs(self, route: Sequence[str]) -> tuple[Movement, ...]:
        """The movements ``route`` (edge ids in driving order) makes at the
        controlled junctions, in order (the rightmost lane's where several
        lanes make a turn). A route that ends on a link inside a unit has the
        unit's first movement along its last edges there as its last leg (the
        car is on that path until it arrives)."""
        out = []
        i = 0
        while i < len(route) - 1:
            inside = len(route) - i < self._longest and self._ends_inside.get(tuple(route[i:]))
            if inside:
                out.append(inside)
                break
            # a unit's movement also runs on the links inside it: the longest first
            for n in range(min(len(route) - i, self._longest), 1, -1):
                found = self._turns.get(tuple(route[i : i + n]))
                if found:
                    out.append(found[0])
                    i += n - 1
                    break
            else:
                i += 1
        return tuple(out)

    def movement_on_lane(self, lane: str, to_edge: str) -> Movement | None:
        """The movement from approach lane ``lane`` to ``to_edge`` (None if that
        lane does not make the turn)."""
        return self._by_lane.get((lane, to_edge))

    def route(self, origin: str, to: str, via: Sequence[str] = ()) -> tuple[str, ...]:
        """The fastest route (edge ids) from edge ``origin`` to edge ``to``
        through the ``via`` edges in order, for the network's vehicle class
        (sumolib's router on the lanes' limits); NetworkError if there is none."""
        for e in (origin, *via, to):
            if not self.net.hasEdge(e):
                raise NetworkError(f"{self.source_path}: no edge {e!r}")
        stops = [origin, *via, to]
        route: list[str] = [origin]
        for a, b in zip(stops, stops[1:], strict=False):
            path, _ = self.net.getFastestPath(
                self.net.getEdge(a), self.net.getEdge(b), vClass=self.vclass
            )
            if path is None:
                raise NetworkError(
                    f"{self.source_path}: no route from {a} to {b} for vehicle class "
                    f"{self.vclass!r}"
                )
            route += [e.getID() for e in path[1:]]
        return tuple(route)

    def entries(self) -> list[str]:
        """Edges where traffic can enter: those leaving a node without incoming
        roads other than its own turnaround (the fringe), by id."""
        out = []
        for e in self.net.getEdges():
            if e.getFunction() != "" or not any(ln.allows(self.vclass) for ln in e.getLanes()):
                continue
            node = e.getFromNode()
            back = {x.getFromNode().getID() for x in road_incoming(node, self.vclass)}
            if back <= {e.getToNode().getID()}:
                out.append(e.getID())
        return sorted(out)

    def exits(self) -> list[str]:
        """Edges where traffic can leave: those ending at a node whose only
        outgoing road (if any) turns back, by id."""
        out = []
        for e in self.net.getEdges():
            if e.getFunction() != "" or not any(ln.allows(self.vclass) for ln in e.getLanes()):
                continue
            node = e.getToNode()
            onward = {x.getToNode().getID() for x in node.getOutgoing() if x.getFunction() == ""}
            if onward <= {e.getFromNode().getID()}:
                out.append(e.getID())
        return sorted(out)


def controllable(net: sumolib.net.Net, vclass: str = DEFAULT_VCLASS) -> list[str]:
    """Junctions a braid vehicle negotiates: at least two incoming roads for
    ``vclass`` and crossing movements; signalized ones included (see
    :func:`load_network` for what happens to them)."""
    return sorted(
        n.getID()
        for n in net.getNodes()
        if n.getType() not in ("internal", "dead_end", "rail_signal", "rail_crossing")
        and len(road_incoming(n, vclass)) >= 2
    )


def load_network(
    net_path: str | Path,
    junctions: Iterable[str] | None = None,
    *,
    unsignalize: bool | str = False,
    vclass: str = DEFAULT_VCLASS,
) -> Network:
    """Load every junction a run braid-controls in a ``.net.xml(.gz)``.

    ``junctions``: the ids to control (default: every junction with at least two
    incoming roads for ``vclass``, see :func:`controllable`). A signalized
    junction is left to SUMO (vehicles obey its signal) unless ``unsignalize``
    (True: priority, or a junction type) removes its traffic light first, in a
    copy of the file; one listed by id must then be unsignalized. Junctions with
    movements from fewer than two approach edges are left out.
    """
    from .unsignalize import unsignalize_net

    source = Path(net_path)
    net = read_net(source)
    candidates = controllable(net, vclass)
    if junctions is not None:
        wanted = list(dict.fromkeys(junctions))
        unknown = [j for j in wanted if j not in candidates]
        if unknown:
            raise NetworkError(
                f"{source}: no junction {', '.join(repr(j) for j in unknown)} with >= 2 "
                f"incoming roads; there are: {_listing(candidates)}"
            )
    else:
        wanted = candidates
    lights = [j for j in wanted if is_signalized(net.getNode(j).getType())]
    path = source
    if lights and unsignalize:
        jtype = "priority" if unsignalize is True else str(unsignalize)
        path = unsignalize_net(source, lights, junction_type=jtype)
        net = read_net(path)
        lights = []
    elif lights and junctions is not None:
        raise NetworkError(
            f"{source}: junction(s) {', '.join(lights)} are controlled by traffic lights, "
            "which braid cars would drive through: set unsignalize = true or leave them out"
        )
    out = []
    for jid in wanted:
        if jid in lights:
            continue
        node = net.getNode(jid)
        movements = movements_of(net, node, vclass, lead=True)
        if len({m.from_edge for m in movements}) < 2:
            continue  # nothing crosses here
        pts = node.getShape()
        shape = Polygon(pts) if len(pts) >= 3 else Polygon()
        out.append(Junction(jid, path, source, node.getType(), shape, movements, vclass=vclass))
    if not out:
        raise NetworkError(f"{source}: no unsignalized junction with crossing movements")
    return Network(path, source, tuple(_join_close(out, net)), net, vclass, tuple(lights))


def _join_close(junctions: list[Junction], net) -> list[Junction]:
    """The junctions with every group whose boxes lie closer than JOIN_GAP (a
    chain of them) made one coordination unit, in id order. A unit's id joins
    its nodes' ids with ``+``."""
    boxes = [_box(j) for j in junctions]
    group = {j.id: {j.id} for j in junctions}
    tree = STRtree(boxes)  # a city has thousands of junctions
    for a, ja in enumerate(junctions):
        for b in tree.query(boxes[a], predicate="dwithin", distance=JOIN_GAP).tolist():
            if b > a and boxes[a].distance(boxes[b]) < JOIN_GAP:
                merged = group[ja.id] | group[junctions[b].id]
                for jid in merged:
                    group[jid] = merged
    out = []
    for j in junctions:
        ids = sorted(group[j.id])
        if len(ids) == 1:
            out.append(j)
        elif ids[0] == j.id:
            uid = UNIT_SEP.join(ids)
            nodes = [net.getNode(n) for n in ids]
            shape = unary_union([boxes[k] for k, x in enumerate(junctions) if x.id in ids])
            moves = unit_movements(net, nodes, j.vclass, uid, lead=True)
            out.append(
                Junction(uid, j.net_path, j.source_path, "unit", shape, moves, j.vclass,
                         nodes=tuple(ids))
            )  # fmt: skip
    return sorted(out, key=lambda x: x.id)


def _box(j: Junction):
    """A junction's box (shapely geometry, m): its node's shape, else the hull of
    its movements' paths inside it."""
    if not j.shape.is_empty:
        return j.shape.buffer(0)
    inside = [m.point_at(np.linspace(m.entry_s, m.exit_s, 5)) for m in j.movements]
    return MultiPoint(np.concatenate(inside)).convex_hull


def _listing(ids: Sequence[str], most: int = 20) -> str:
    if not ids:
        return "none"
    head = ", ".join(ids[:most])
    return head + (f" and {len(ids) - most} more" if len(ids) > most else "")
