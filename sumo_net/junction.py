"""Reading a junction of any SUMO network as movement geometry.

A *movement* is one SUMO connection through the junction (incoming lane ->
outgoing lane); its path runs from the start of the approach lane through every
internal ("via") lane, split internal lanes included, to the end of the exit
lane. Arc length ``s`` (m) is measured along that path; ``entry_s`` / ``exit_s``
are where it enters and leaves the junction (the paper's negotiation / execution
boundary is ``entry_s``).

Angles: ``heading`` in rad, counter-clockwise from +x (east); SUMO's vehicle angle
is degrees clockwise from north (``heading = radians(90 - angle)``). The
``lateral_axis`` of an approach points to the driver's right, so for a car driving
north it is +x, as in the paper (the braid projection axis of a vehicle on it).
"""

from __future__ import annotations

import gzip
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd
import sumolib
from shapely.geometry import LineString, Polygon
from shapely.ops import substring

from braid_controller.geometry import Polyline, lateral_axis, movements_from, projection_angle

from .errors import NetworkError

#: |heading change| below this (deg) is "straight"; above, left (CCW) or right.
STRAIGHT_LIMIT_DEG = 45.0
#: ``Movement.turn`` of a turnaround (SUMO's connection direction "t")
UTURN = "uturn"
#: joins the node ids of a coordination unit into its id
UNIT_SEP = "+"
#: Paths closer than this (m, a car width) conflict.
CAR_WIDTH = 1.7
#: SUMO's vehicle class of a passenger car (what movements are for by default).
DEFAULT_VCLASS = "passenger"
#: In a network, a movement whose approach lane is shorter than this (m) starts
#: further back, across the nodes before it where nothing crosses (one road in: a
#: split or a shape point), up to the previous junction (:func:`lead_in`): a car
#: coming off a short link is on the junction's path model, and in its scene,
#: before it is too close to stop (60 m: stopping from 13.9 m/s at 2 m/s^2, with
#: a margin).
LEAD_IN_REACH = 60.0
#: Node types a lead-in passes through: what netconvert gives a split or a shape
#: point (a signal, a stop sign or a rail crossing ends it: SUMO's rules apply there)
PASS_THROUGH = ("priority", "unregulated")


@dataclass(frozen=True)
class LaneSpan:
    """One SUMO lane of a movement's path: it starts at arc length ``start_s``
    (m) and covers ``geom_length`` m of the path; SUMO measures it as
    ``sumo_length`` m (the two differ when a lane's length is not its shape's)."""

    lane_id: str
    start_s: float
    geom_length: float
    sumo_length: float
    #: the lane's speed limit (m/s)
    speed: float = math.inf


@dataclass(frozen=True, eq=False)
class Movement:
    """One way through the junction (see module docstring for conventions)."""

    index: int
    from_edge: str
    from_lane: str
    to_edge: str
    to_lane: str
    via_lanes: tuple[str, ...]
    turn: str
    sumo_dir: str
    path: LineString
    polyline: Polyline = field(repr=False)
    lanes: tuple[LaneSpan, ...] = field(repr=False)
    entry_s: float
    exit_s: float
    heading: float
    lateral_axis: np.ndarray = field(repr=False)
    max_gap: float = 0.0
    #: speed limit (m/s) of the approach lane
    speed_limit: float = math.inf
    #: id of the junction it crosses
    junction: str = ""
    #: how many of ``lanes`` lie before the approach lane (its lead-in, see
    #: :func:`lead_in`; 0: the path starts on the approach lane)
    lead_spans: int = 0

    @property
    def turnaround(self) -> bool:
        """A U-turn (SUMO's direction "t"): a path of the junction, so that a car
        whose route turns back is placed and seen on it, but no observer's guess
        of another car's movement (see :func:`braid_controller.geometry.movements_from`)."""
        return "t" in self.sumo_dir

    @property
    def id(self) -> str:
        return f"{self.from_lane}>{self.to_lane}"

    @property
    def edges(self) -> tuple[str, ...]:
        """The roads it drives, in order: its approach, the links inside a
        coordination unit, its exit (a route makes it where it holds them)."""
        spans = self.lanes[self.lead_spans :]
        return tuple(sp.lane_id.rsplit("_", 1)[0] for sp in spans if sp.lane_id[0] != ":")

    @cached_property
    def lead_edges(self) -> tuple[str, ...]:
        """The roads of its lead-in (before the approach; internal lanes of the
        nodes it passes left out): a car on any lane of them is on its way to
        this movement, though the path runs on one lane of each. (Cached: the
        network loop asks for every car every step.)"""
        spans = self.lanes[: self.lead_spans]
        return tuple(sp.lane_id.rsplit("_", 1)[0] for sp in spans if sp.lane_id[0] != ":")

    @property
    def approach_span(self) -> LaneSpan:
        """The approach lane's part of the path (after any lead-in)."""
        return self.lanes[self.lead_spans]

    @property
    def length(self) -> float:
        """Path length (m)."""
        return self.polyline.length

    @property
    def limits(self) -> tuple[tuple[float, float], ...]:
        """Per SUMO lane of the path, in driving order: (arc length m where it
        starts, its speed limit m/s); internal lanes of the turn included."""
        return tuple((sp.start_s, sp.speed) for sp in self.lanes)

    @property
    def end_direction(self) -> np.ndarray:
        """Unit direction (2,) of the path's last segment."""
        return self.polyline.end_direction

    @property
    def projection_angle(self) -> float:
        """Angle (rad) of ``lateral_axis``: the ``angle`` for braid projection."""
        return projection_angle(self.lateral_axis)

    def point_at(self, s: np.ndarray | float) -> np.ndarray:
        """Points (m) at arc lengths ``s`` (numpy array, vectorised)."""
        return self.polyline.point_at(s)

    def heading_at(self, s: np.ndarray | float) -> np.ndarray:
        """Headings (rad, CCW from east) at arc lengths ``s``."""
        return self.polyline.heading_at(s)

    @cached_property
    def lane_scale(self) -> dict[str, tuple[float, float, float]]:
        """Per SUMO lane of the path: (start_s, path metres per SUMO metre, SUMO
        length), the map from SUMO lane positions to arc length."""
        return {
            sp.lane_id: (
                sp.start_s,
                sp.geom_length / sp.sumo_length if sp.sumo_length > 0 else 1.0,
                sp.sumo_length,
            )
            for sp in self.lanes
        }

    def arc_length(self, lane_id: str, lane_pos: float, xy: np.ndarray | None = None) -> float:
        """Arc length (m) of SUMO lane position ``lane_pos`` (m) on ``lane_id``.

        A lane that is not on the path (a vehicle pushed off it) is answered with
        the nearest point of the path to ``xy`` (m) when given, else refused."""
        s = arc_lengths((self,), (lane_id,), (lane_pos,), None if xy is None else xy[None])[0]
        if math.isnan(s):
            raise NetworkError(f"lane {lane_id!r} is not on movement {self.id}")
        return s


def arc_lengths(
    movements: Sequence[Movement | None],
    lanes: Sequence[str],
    lane_pos: Sequence[float],
    xy: np.ndarray | None = None,
) -> list[float]:
    """Arc lengths (m) of many vehicles at once (the co-simulation loop's
    per-step call): vehicle k is at SUMO lane position ``lane_pos[k]`` (m) on
    ``lanes[k]`` and follows ``movements[k]``. NaN for a vehicle without a
    movement, and for one whose lane is not on its path unless its position
    ``xy[k]`` (m) is given (then: the nearest point of the path)."""
    out = []
    for k, (m, lane, lp) in enumerate(zip(movements, lanes, lane_pos, strict=True)):
        span = m.lane_scale.get(lane) if m is not None else None
        if span is not None:
            start, scale, sumo_length = span
            out.append(start + min(max(lp, 0.0), sumo_length) * scale)
        elif m is not None and xy is not None:
            out.append(float(m.polyline.project(xy[k])))  # off its path: nearest point
        else:
            out.append(math.nan)
    return out


@dataclass(eq=False)
class Junction:
    """A junction of a SUMO network with its movements."""

    id: str
    net_path: Path
    source_path: Path
    type: str
    shape: Polygon
    movements: list[Movement]
    vclass: str = DEFAULT_VCLASS
    _conflicts: pd.DataFrame | None = field(default=None, repr=False)
    #: SUMO's nodes of a coordination unit (``id`` joins them with ``+``; see
    #: :func:`unit_movements`); empty for one node, whose id is ``id``
    nodes: tuple[str, ...] = ()

    @property
    def node_ids(self) -> tuple[str, ...]:
        """The SUMO nodes it covers."""
        return self.nodes or (self.id,)

    def centre(self, net) -> np.ndarray:
        """Its centre (2,) m in network coordinates: its node's, or a unit's
        nodes' mean (``net``: the sumolib network)."""
        return np.mean([net.getNode(n).getCoord()[:2] for n in self.node_ids], axis=0)

    @property
    def crossings(self) -> tuple:
        """Its pedestrian crossings (:class:`sumo_net.crosswalks.Crossing`),
        read from the network once."""
        got = self.__dict__.get("_crossings")
        if got is None:
            from .crosswalks import read_crossings

            got = self.__dict__["_crossings"] = read_crossings(self.net_path, self.node_ids)
        return got

    @property
    def signalized(self) -> bool:
        """Whether a traffic light controls the junction (braid-controlled cars
        ignore signals: such a junction must be unsignalized first)."""
        return is_signalized(self.type)

    def lane_movements(self) -> dict[tuple[str, str], Movement]:
        """(lane id, exit edge) -> the movement from that approach or internal
        lane to that exit (the rightmost lane's first where one lane is on
        several: a split internal lane). A route names edges, not lanes: this is
        how a car is placed on the path of the lane it is on."""
        out: dict[tuple[str, str], Movement] = {}
        for m in self.movements:
            for lane in (m.from_lane, *m.via_lanes):
                out.setdefault((lane, m.to_edge), m)
        return out

    @property
    def lanes_share_turns(self) -> bool:
        """Whether several lanes make the same turn (a pair of edges has more
        than one movement: an approach of two lanes going straight)."""
        return len({(m.from_edge, m.to_edge) for m in self.movements}) < len(self.movements)

    @property
    def movement_tuple(self) -> tuple[Movement, ...]:
        """The movements as a tuple (cached: observations share it)."""
        mt = self.__dict__.get("_movement_tuple")
        if mt is None or len(mt) != len(self.movements):
            mt = self.__dict__["_movement_tuple"] = tuple(self.movements)
        return mt

    def movement(
        self,
        from_edge: str,
        to_edge: str,
        from_lane: str | None = None,
        *,
        lane: int | None = None,
    ) -> Movement:
        """The movement from ``from_edge`` to ``to_edge``: from approach lane
        ``from_lane`` (an id) or ``lane`` (an index on ``from_edge``) when given,
        else the rightmost lane's when several lanes make it."""
        if lane is not None:
            from_lane = f"{from_edge}_{lane}"
        found = [
            m
            for m in self.movements
            if m.from_edge == from_edge
            and m.to_edge == to_edge
            and (from_lane is None or m.from_lane == from_lane)
        ]
        if found:
            return found[0]
        lanes = sorted(
            m.from_lane.rsplit("_", 1)[1]
            for m in self.movements
            if m.from_edge == from_edge and m.to_edge == to_edge
        )
        if from_lane is not None and lanes:
            raise NetworkError(
                f"lane {from_lane} has no movement to {to_edge} for vehicle class "
                f"{self.vclass!r}; lanes of {from_edge} that have: {', '.join(lanes)}"
            )
        have = sorted({f"{m.from_edge}->{m.to_edge}" for m in self.movements})
        raise NetworkError(
            f"junction {self.id!r} has no movement {from_edge}->{to_edge}; "
            f"it has: {', '.join(have)}"
        )

    def movement_by_id(self, movement_id: str) -> Movement:
        """The movement with ``id`` "<from lane>><to lane>"."""
        for m in self.movements:
            if m.id == movement_id:
                return m
        raise NetworkError(f"junction {self.id!r} has no movement {movement_id!r}")

    def movements_from(self, from_lane: str) -> list[Movement]:
        """Movements that start on the approach lane ``from_lane``, U-turns left
        out (as an observer guesses them)."""
        return [self.movements[k] for k in movements_from(self.movements, from_lane)]

    @property
    def approach_edges(self) -> list[str]:
        return sorted({m.from_edge for m in self.movements})

    def conflicts(self, car_width: float = CAR_WIDTH) -> pd.DataFrame:
        """Pairs of movements from different approach lanes whose paths inside and
        after the junction come closer than ``car_width`` (m).

        Columns: ``a``, ``b`` (movement indices, a < b), ``a_id``, ``b_id``,
        ``kind`` ("merge" when both leave on the same edge, else "cross"),
        ``distance`` (m, minimum distance of the two execution parts).
        """
        if self._conflicts is not None and car_width == CAR_WIDTH:
            return self._conflicts
        rows = []
        parts = [substring(m.path, m.entry_s, m.length) for m in self.movements]
        for i, a in enumerate(self.movements):
            for j in range(i + 1, len(self.movements)):
                b = self.movements[j]
                if a.from_lane == b.from_lane:
                    continue
                d = parts[i].distance(parts[j])
                if d < car_width:
                    kind = "merge" if a.to_edge == b.to_edge else "cross"
                    rows.append((i, j, a.id, b.id, kind, d))
        df = pd.DataFrame(rows, columns=["a", "b", "a_id", "b_id", "kind", "distance"])
        if car_width == CAR_WIDTH:
            self._conflicts = df
        return df


def _check_file(path: Path) -> None:
    if not path.exists():
        raise NetworkError(f"network file {path} does not exist")
    if not path.is_file():
        raise NetworkError(f"network file {path} is not a file")
    try:
        opener = gzip.open if path.suffix == ".gz" else open
        with opener(path, "rb") as fh:
            head = fh.read(65536)
    except OSError as exc:
        raise NetworkError(f"network file {path} cannot be read: {exc}") from exc
    if b"<net" not in head:
        raise NetworkError(
            f"{path} is not a SUMO network (no <net> element; expected a .net.xml or .net.xml.gz)"
        )


def read_net(path: Path) -> sumolib.net.Net:
    """Read a SUMO network with internal lanes; bad files raise NetworkError."""
    _check_file(path)
    try:
        return sumolib.net.readNet(str(path), withInternal=True)
    except Exception as exc:  # sumolib raises bare SAX / attribute errors
        raise NetworkError(f"{path} could not be read as a SUMO network: {exc}") from exc


def road_incoming(node, vclass: str) -> list:
    """Incoming roads of a node that ``vclass`` may drive on: normal edges (not
    internal lanes, pedestrian crossings or walking areas) with a lane that
    allows the class (so sidewalks, bike-only and rail edges are left out)."""
    return [
        e
        for e in node.getIncoming()
        if e.getFunction() == "" and any(lane.allows(vclass) for lane in e.getLanes())
    ]


def junction_candidates(net: sumolib.net.Net, vclass: str = DEFAULT_VCLASS) -> list[str]:
    """Ids of the junctions with at least two incoming roads for ``vclass``."""
    return sorted(
        n.getID()
        for n in net.getNodes()
        if n.getType() != "internal" and len(road_incoming(n, vclass)) >= 2
    )


def is_signalized(junction_type: str) -> bool:
    """Whether a SUMO junction type is controlled by a traffic light."""
    return junction_type.startswith("traffic_light")


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _turn_class(delta: float) -> str:
    if abs(delta) < math.radians(STRAIGHT_LIMIT_DEG):
        return "straight"
    return "left" if delta > 0 else "right"


def _via_chain(net, conn) -> list:
    """Internal lanes of a connection in driving order (split lanes followed)."""
    lanes = []
    via = conn.getViaLaneID()
    target = conn.getToLane().getID()
    seen = set()
    while via:
        if via in seen:
            raise NetworkError(f"internal lanes of {conn.getFromLane().getID()} loop at {via}")
        seen.add(via)
        lane = net.getLane(via)
        lanes.append(lane)
        nxt = ""
        for c in lane.getOutgoing():
            if c.getToLane().getID() == target:
                nxt = c.getViaLaneID()
                break
        via = nxt
    return lanes


def lead_in(net, lane, vclass: str, reach: float = LEAD_IN_REACH) -> list:
    """The lanes before approach lane ``lane`` (sumolib lanes, normal and internal,
    in driving order) that its movements' paths start on, so that the stretch
    before the box is at least ``reach`` m where the road allows: back across
    nodes with one incoming road of type :data:`PASS_THROUGH` (nothing crosses
    there), never across a junction, a signal or a loop; empty when the approach
    is long enough."""
    out: list = []
    seen = {lane.getID()}
    length = float(lane.getLength())
    cur = lane
    while length < reach:
        node = cur.getEdge().getFromNode()
        roads = road_incoming(node, vclass)
        if len(roads) != 1 or node.getType() not in PASS_THROUGH:
            break
        conns = [
            c
            for ln in roads[0].getLanes()
            if ln.allows(vclass)
            for c in ln.getOutgoing()
            if c.getToLane().getID() == cur.getID()
        ]
        if not conns or conns[0].getFromLane().getID() in seen:
            break
        prev = conns[0].getFromLane()  # the rightmost lane that leads on
        via = _via_chain(net, conns[0])
        out = [prev, *via, *out]
        seen.add(prev.getID())
        length += float(prev.getLength()) + sum(float(v.getLength()) for v in via)
        cur = prev
    return out


def _path_of(pieces: Sequence) -> tuple[list[tuple[float, float]], list[LaneSpan], float]:
    """The points (m) of the path along ``pieces`` (sumolib lanes in driving
    order), one span per lane, and the widest gap (m) a connecting segment closes."""
    pts: list[tuple[float, float]] = []
    spans: list[LaneSpan] = []
    s = 0.0
    max_gap = 0.0
    for lane in pieces:
        shape = [tuple(map(float, p[:2])) for p in lane.getShape()]
        if pts:
            gap = math.dist(pts[-1], shape[0])
            max_gap = max(max_gap, gap)
            if gap <= 1e-6:
                shape = shape[1:]
            else:
                s += gap  # a connecting segment closes the gap
        start = s
        prev = pts[-1] if pts else None
        for p in shape:
            if prev is not None:
                s += math.dist(prev, p)
            pts.append(p)
            prev = p
        length, limit = float(lane.getLength()), float(lane.getSpeed())
        spans.append(LaneSpan(lane.getID(), start, s - start, length, limit))
    return pts, spans, max_gap


def _build_movement(
    index: int, net, chain: Sequence, junction: str = "", lead: Sequence = ()
) -> Movement:
    """The movement of ``chain``: one connection, or (a coordination unit of
    junctions a few metres apart) consecutive connections joined by the short
    links between them, as one path from the first approach to the last exit;
    its path starts on the ``lead`` lanes (:func:`lead_in`) when given."""
    from_lane = chain[0].getFromLane()
    to_lane = chain[-1].getToLane()
    pieces = [*lead, from_lane]
    for conn in chain:
        pieces += [*_via_chain(net, conn), conn.getToLane()]
    internal = pieces[len(lead) + 1 : -1]
    dirs = "".join(conn.getDirection() for conn in chain)
    pts, spans, max_gap = _path_of(pieces)
    poly = Polyline(np.array(pts))
    entry_s = spans[len(lead)].start_s + spans[len(lead)].geom_length
    exit_s = spans[-1].start_s
    approach = np.array(from_lane.getShape()[-2:], dtype=float)[:, :2]
    exit_pts = np.array(to_lane.getShape()[:2], dtype=float)[:, :2]
    h_in = math.atan2(*(approach[1] - approach[0])[::-1])
    h_out = math.atan2(*(exit_pts[1] - exit_pts[0])[::-1])
    return Movement(
        index=index,
        from_edge=from_lane.getEdge().getID(),
        from_lane=from_lane.getID(),
        to_edge=to_lane.getEdge().getID(),
        to_lane=to_lane.getID(),
        via_lanes=tuple(lane.getID() for lane in internal),
        turn=UTURN if "t" in dirs else _turn_class(_wrap(h_out - h_in)),
        sumo_dir=dirs,
        path=LineString(poly.points),
        polyline=poly,
        lanes=tuple(spans),
        entry_s=entry_s,
        exit_s=exit_s,
        heading=h_in,
        lateral_axis=lateral_axis(h_in),
        max_gap=max_gap,
        speed_limit=float(from_lane.getSpeed()),
        junction=junction or from_lane.getEdge().getToNode().getID(),
        lead_spans=len(lead),
    )


def _junction_id(net, source: Path, junction_id: str | None, vclass: str) -> str:
    """The junction to load: ``junction_id`` if the network has it, else the only
    junction with at least two incoming roads for ``vclass`` (NetworkError
    listing the candidates otherwise)."""
    candidates = junction_candidates(net, vclass)
    if junction_id is None:
        if len(candidates) != 1:
            raise NetworkError(
                f"{source}: give a junction id; junctions with >= 2 incoming edges: "
                f"{', '.join(candidates) if candidates else 'none'}"
            )
        return candidates[0]
    if not net.hasNode(junction_id) or net.getNode(junction_id).getType() == "internal":
        raise NetworkError(
            f"{source}: no junction {junction_id!r}; junctions with >= 2 incoming edges: "
            f"{', '.join(candidates) if candidates else 'none'}"
        )
    return junction_id


def movements_of(net, node, vclass: str, lead: bool = False) -> list[Movement]:
    """Every movement a vehicle of ``vclass`` may drive through ``node``: from a
    lane that allows it to a lane that allows it, on normal roads; in order of
    incoming edge id, lane and connection, turnarounds after all the others (so
    that a network without them, as every built junction, keeps its indices).
    ``lead``: paths start on their approach's :func:`lead_in` (networks)."""
    chains = [
        (conn,)
        for edge in sorted(road_incoming(node, vclass), key=lambda e: e.getID())
        for lane in edge.getLanes()
        if lane.allows(vclass)
        for conn in lane.getOutgoing()
        if _drivable(conn, vclass)
    ]
    return _movements(net, chains, "", vclass if lead else "")


def unit_movements(
    net, nodes: Sequence, vclass: str, unit_id: str, lead: bool = False
) -> list[Movement]:
    """The movements of a coordination unit (junctions whose boxes lie a few
    metres apart, ``nodes``): every way from a road entering the unit to a road
    leaving it, through the links inside it, each one path (a car stops before
    the unit, never on a link too short to hold it), and from each link for a
    car that starts its trip there. Order as :func:`movements_of`: by
    approach, U-turns last."""
    inside = {n.getID() for n in nodes}
    chains: list[tuple] = []

    def extend(chain: tuple) -> None:
        lane = chain[-1].getToLane()
        if lane.getEdge().getToNode().getID() not in inside or len(chain) > 2 * len(inside):
            chains.append(chain)
            return
        for conn in lane.getOutgoing():
            if _drivable(conn, vclass):
                extend((*chain, conn))

    for node in sorted(nodes, key=lambda n: n.getID()):
        for edge in sorted(road_incoming(node, vclass), key=lambda e: e.getID()):
            # a link inside the unit is an approach too, for a car that departs on
            # it (random trips start on any road); every other car comes onto it
            # on a movement from outside
            for lane in edge.getLanes():
                for conn in lane.getOutgoing() if lane.allows(vclass) else ():
                    if _drivable(conn, vclass):
                        extend((conn,))
    return _movements(net, chains, unit_id, vclass if lead else "")


def _movements(net, chains: list[tuple], junction: str = "", lead: str = "") -> list[Movement]:
    """The movements of ``chains`` (of connections) in their order, those with a
    turnaround after all the others (so that the others keep their indices);
    ``lead`` (a vehicle class): each path starts on its approach's :func:`lead_in`."""
    back = [any(x.getDirection() == "t" for x in c) for c in chains]
    ordered = [c for c, b in zip(chains, back, strict=True) if not b]
    ordered += [c for c, b in zip(chains, back, strict=True) if b]
    return [
        _build_movement(i, net, c, junction, lead_in(net, c[0].getFromLane(), lead) if lead else ())
        for i, c in enumerate(ordered)
    ]


def _drivable(conn, vclass: str) -> bool:
    """A connection to a normal road a vehicle of ``vclass`` may drive."""
    return conn.getTo().getFunction() == "" and conn.getToLane().allows(vclass)


def load_junction(
    net_path: str | Path,
    junction_id: str | None = None,
    *,
    unsignalize: bool | str = False,
    vclass: str = DEFAULT_VCLASS,
) -> Junction:
    """Load a junction of a ``.net.xml`` / ``.net.xml.gz`` with its movements.

    Movements are the connections a vehicle of SUMO class ``vclass`` may drive:
    from a lane that allows it to a lane that allows it, on normal roads (never
    crossings, walking areas, sidewalks or lanes closed to the class). With no
    ``junction_id``, take the only junction with at least two incoming roads for
    the class (else fail listing the candidates). ``unsignalize=True`` (or a junction
    type such as ``"right_before_left"``) first rebuilds a copy of the network with
    that junction's traffic light removed and its type set (see
    :func:`sumo_net.unsignalize.unsignalize_net`); the user's file is not touched and
    ``Junction.net_path`` is the copy. Turnaround connections are movements too
    (``Movement.turnaround``, last in the tuple) that no observer guesses for
    another car: the paper's agents make no U-turns, a route may.
    """
    from .unsignalize import unsignalize_net

    source = Path(net_path)
    net = read_net(source)
    junction_id = _junction_id(net, source, junction_id, vclass)
    path = source
    if unsignalize:
        jtype = "priority" if unsignalize is True else str(unsignalize)
        path = unsignalize_net(source, junction_id, junction_type=jtype)
        net = read_net(path)
    node = net.getNode(junction_id)
    movements = movements_of(net, node, vclass)
    if len({m.from_edge for m in movements}) < 2:
        raise NetworkError(
            f"{source}: junction {junction_id!r} has no crossing movements for vehicle "
            f"class {vclass!r} (movements from {len({m.from_edge for m in movements})} "
            "approach edge(s); need 2)"
        )
    shape_pts = node.getShape()
    shape = Polygon(shape_pts) if len(shape_pts) >= 3 else Polygon()
    return Junction(junction_id, path, source, node.getType(), shape, movements, vclass=vclass)
