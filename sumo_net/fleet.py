"""The vehicles in the simulation with their controllers: the :class:`Fleet`
of a run (attached when SUMO inserts a vehicle, detached when it arrives) and
each step's :class:`Roster`.

Units: m, m/s, s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from braid_controller.observation import Controller

from .collisions import overlapping_pairs
from .junction import Junction, Movement
from .specs import (
    MAX_COMMAND,
    ControllerFactory,
    Driver,
    SumoNative,
    VehicleSpec,
    VehicleType,
    validate_specs,
)

if TYPE_CHECKING:
    from .session import SumoSession

#: Up to this many vehicles the per-step bumper pre-check runs in plain Python.
_PYTHON_PAIRS_MAX = 8


@dataclass
class LiveVehicle:
    """One vehicle in the simulation: its movement through the junction (None
    when its route does not cross it), what drives it and its last command (m/s)."""

    id: str
    movement: Movement | None
    controller: Driver
    vtype: VehicleType
    command: float
    #: on a network: its movements at the controlled junctions in driving order,
    #: the current one's index, and whether SUMO drives it now (between junctions)
    legs: tuple[Movement, ...] = ()
    leg: int = 0
    native_now: bool = False

    @property
    def entry_s(self) -> float:
        """Arc length (m) where it enters the junction (inf: it never does)."""
        return self.movement.entry_s if self.movement else math.inf


#: How far (m) a car's sensor looks for the car ahead on its route (SUMO may
#: return one further away).
LEADER_RANGE = 60.0
#: A car ahead heading more than this (rad) away from the ego is not followed.
ALONG = math.pi / 4


class Driven(NamedTuple):
    """A vehicle whose speed its controller decides: roster index ``k``, the
    command limit (m/s), whether it sees the others' true paths and its
    movement's index (-1: none), and whether it reads the car ahead on its route
    (``Observation.ahead``). A tuple, unpacked once per decision."""

    k: int
    vehicle: LiveVehicle
    controller: Controller
    limit: float
    sees_true_paths: bool
    movement_index: int
    senses_leader: bool = False


class Roster:
    """The vehicles in the simulation, in order of departure, and what is
    constant while none departs or arrives (rebuilt only then, so that the
    per-step work stays a few numpy calls)."""

    def __init__(self, vehicles: list[LiveVehicle]) -> None:
        self.vehicles = vehicles
        self.ids = tuple(x.id for x in vehicles)
        self.index = {vid: k for k, vid in enumerate(self.ids)}
        self.n = len(vehicles)
        self.entry = np.array([x.entry_s for x in vehicles])
        self.movements = [x.movement for x in vehicles]
        self.length = np.array([x.vtype.length for x in vehicles])
        self.width = np.array([x.vtype.width for x in vehicles])
        self.i, self.j = np.triu_indices(self.n, 1)
        # Front bumpers closer than this can have overlapping footprints
        # (circumscribed circles around the centres, plus the half lengths).
        radius = 0.5 * np.hypot(self.length, self.width) + 0.5 * self.length
        self.reach = radius[:, None] + radius[None, :]
        np.fill_diagonal(self.reach, -1.0)
        self.reach2_pairs = [
            (i, j, float(self.reach[i, j]) ** 2)
            for i, j in zip(self.i.tolist(), self.j.tolist(), strict=True)
        ]
        self.true_movement = np.array([x.movement.index if x.movement else -1 for x in vehicles])
        self._revealed: tuple[bytes, np.ndarray] | None = None
        self.approach = tuple(x.movement.from_lane if x.movement else "" for x in vehicles)
        self.driven = [
            Driven(
                k,
                x,
                x.controller,
                min(MAX_COMMAND, x.vtype.max_speed),
                bool(x.controller.sees_true_paths),
                x.movement.index if x.movement else -1,
                bool(getattr(x.controller, "senses_leader", False)),
            )
            for k, x in enumerate(vehicles)
            if x.controller is not None and not isinstance(x.controller, SumoNative)
        ]
        self.native = [
            (k, x)
            for k, x in enumerate(vehicles)
            if x.controller is None or isinstance(x.controller, SumoNative)
        ]

    def ahead(
        self, ses: SumoSession, k: int, heading: np.ndarray, speed: np.ndarray
    ) -> tuple[float, float] | None:
        """What vehicle ``k``'s sensor reads of the car ahead on its route
        (SUMO's leader along the lanes the route takes, within
        :data:`LEADER_RANGE` m): (gap m from its front bumper to that car's
        rear, that car's speed m/s), or None. A car heading more than
        :data:`ALONG` rad away from it is no leader to follow (SUMO also names
        foes inside a junction as leaders; the order of passage handles them).
        ``heading`` (rad) and ``speed`` (m/s) are the step's, by roster index."""
        x = self.vehicles[k]
        lead = ses.leader(x.id, LEADER_RANGE)
        if lead is None:
            return None
        j = self.index.get(lead[0])
        if j is None:
            return None
        turn = (float(heading[j]) - float(heading[k]) + math.pi) % (2.0 * math.pi) - math.pi
        if abs(turn) > ALONG:
            return None
        # SUMO's gap is to the leader's rear less the follower's minGap
        return lead[1] + x.vtype.min_gap, float(speed[j])

    def revealed(self, executing: np.ndarray) -> np.ndarray:
        """Movement index of every vehicle in the execution zone, -1 elsewhere
        (what every observer may know). It changes only when a vehicle enters
        the junction, so the last array is reused while ``executing`` is the same
        (observations treat it as read-only)."""
        key = executing.tobytes()
        if self._revealed is None or self._revealed[0] != key:
            self._revealed = (key, np.where(executing, self.true_movement, -1))
        return self._revealed[1]

    def overlaps(self, pos: np.ndarray, heading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Overlapping footprint pairs; far pairs are rejected on the front
        bumpers' distance before the exact test."""
        if self.n < 2 or not self._any_close(pos):
            return self.i[:0], self.j[:0]
        return overlapping_pairs(pos, heading, self.length, self.width)

    def _any_close(self, pos: np.ndarray) -> bool:
        """Whether any two front bumpers are within reach of an overlap. In plain
        Python up to a few vehicles (a handful of float operations per pair
        beats four numpy calls), vectorised above."""
        if self.n > _PYTHON_PAIRS_MAX:
            front = pos.view(np.complex128)[:, 0]  # (n,) x + iy, no copy
            return bool((np.abs(np.subtract.outer(front, front)) < self.reach).any())
        xy = pos.tolist()
        for i, j, r2 in self.reach2_pairs:
            dx = xy[i][0] - xy[j][0]
            dy = xy[i][1] - xy[j][1]
            if dx * dx + dy * dy < r2:
                return True
        return False


class Fleet:
    """Every vehicle of a run: the specs to insert, the vehicles in the
    simulation (attached on departure, detached on arrival) and their depart and
    arrival times (s of run time)."""

    def __init__(
        self,
        junction: Junction,
        specs: Sequence[VehicleSpec],
        factory: ControllerFactory | None = None,
        default_type: VehicleType | None = None,
    ) -> None:
        self.junction = junction
        self.movements = validate_specs(junction, specs)
        self.specs = {v.id: (v, m) for v, m in zip(specs, self.movements, strict=True)}
        self.factory = factory
        self.default_type = default_type or VehicleType()
        self.pending = set(self.specs)
        self.live: dict[str, LiveVehicle] = {}  # in order of departure
        self.depart_time: dict[str, float] = {}
        self.arrival_time: dict[str, float] = {}
        #: every vehicle seen: its movement id ("" when it does not cross the junction)
        self.movement_of: dict[str, str] = {}
        self._roster: Roster | None = None
        # only where lanes share a turn can a car be on another lane's movement
        self._by_lane = junction.lane_movements() if junction.lanes_share_turns else {}
        if junction.signalized:
            for v, _ in self.specs.values():
                self._refuse_signal(v.id, v.controller)

    def insert(self, session: SumoSession) -> None:
        """Create the types and routes of the specs and add their vehicles."""
        specs = [v for v, _ in self.specs.values()]
        for vt in {v.vtype or self.default_type for v in specs}:
            session.add_vehicle_type(vt)
        for m in set(self.movements):
            session.add_route(f"bj.spec_route_{m.index}", [m.from_edge, m.to_edge])
        for v, m in self.specs.values():
            lane_limit = session.lane_max_speed(m.from_lane)
            if v.depart_speed > lane_limit + 1e-9:
                raise ValueError(
                    f"vehicle {v.id}: depart_speed {v.depart_speed} m/s is above "
                    f"the speed limit {lane_limit:g} m/s of lane {m.from_lane}"
                )
            session.add_vehicle(
                v.id,
                f"bj.spec_route_{m.index}",
                (v.vtype or self.default_type).id,
                depart=v.depart,
                depart_lane=int(m.from_lane.rsplit("_", 1)[1]),
                depart_pos=v.depart_pos,
                depart_speed=v.depart_speed,
                arrival_lane=int(m.to_lane.rsplit("_", 1)[1]),
            )

    @property
    def done(self) -> bool:
        """No vehicle is in the simulation or still to be inserted."""
        return not self.live and not self.pending

    def update(self, session: SumoSession, t: float) -> Roster:
        """Attach the vehicles SUMO inserted and detach those that arrived in the
        last step (run time ``t``, s); the roster of the vehicles now in."""
        changed = self._roster is None
        for vid in session.departed():
            self._attach(session, vid)
            self.depart_time[vid] = t
            self.pending.discard(vid)
            changed = True
        for vid in session.arrived():
            if vid in self.live:
                self.arrival_time[vid] = t
                done = getattr(self.live.pop(vid).controller, "finish", None)
                if callable(done):  # optional: let it drop what only driving needed
                    done()
                session.forget(vid)
                changed = True
        if changed:
            self._roster = Roster(list(self.live.values()))
        return self._roster

    def follow_lanes(self, lanes: Sequence[str]) -> Roster | None:
        """The roster with every vehicle on the movement of the lane it drives
        now (``lanes``: each roster vehicle's SUMO lane id). A route names edges,
        not lanes: on an approach of several lanes a car is placed on the lane
        it departed on, or changed to, and on the internal lane it took, so that
        the others see it on the path it drives (taken for the rightmost lane's,
        a car on the left lane of two crossed a path it was not on and was hit
        there). Nothing to do on a junction with one lane per movement."""
        roster = self._roster
        if not self._by_lane or roster is None:
            return roster
        changed = False
        for x, lane in zip(roster.vehicles, lanes, strict=True):
            m = x.movement
            if m is None or lane in m.lane_scale:
                continue
            alt = self._by_lane.get((lane, m.to_edge))
            if alt is not None:  # else a lane without the turn: projected on its path
                x.movement = alt
                self.movement_of[x.id] = alt.id
                changed = True
        if changed:
            self._roster = Roster(list(self.live.values()))
        return self._roster

    def _attach(self, session: SumoSession, vid: str) -> None:
        session.subscribe(vid)
        if vid in self.specs:
            spec, m = self.specs[vid]
            controller, vtype = spec.controller, spec.vtype or self.default_type
            command = spec.depart_speed
        else:
            type_id = session.vehicle_type(vid)
            controller = (
                self.factory(vid, type_id, session.desired_speed(vid)) if self.factory else None
            )
            if controller is not None and not isinstance(controller, SumoNative | Controller):
                raise ValueError(
                    f"controller_factory gave vehicle {vid} a {type(controller).__name__}; "
                    "expected None, SumoNative or a Controller (decide, name, sees_true_paths)"
                )
            m = self._movement_on(session.route(vid))
            vtype = VehicleType(type_id, *session.type_size(type_id))
            command = session.speed(vid)
        if self.junction.signalized:
            self._refuse_signal(vid, controller)
        if isinstance(controller, SumoNative):
            session.drive_natively(vid, controller.desired_speed)
        elif controller is not None:
            session.drive_exactly(vid, command)
        self.live[vid] = LiveVehicle(vid, m, controller, vtype, command)
        self.movement_of[vid] = m.id if m else ""
        self.attached(session, self.live[vid])

    def attached(self, session: SumoSession, x: LiveVehicle) -> None:
        """Called once a vehicle SUMO inserted is attached (a hook: nothing here)."""

    def _refuse_signal(self, vid: str, controller: Driver) -> None:
        """A controlled car drives with speed mode 32, which ignores red lights."""
        if controller is not None and not isinstance(controller, SumoNative):
            raise ValueError(
                f"junction {self.junction.id!r} is controlled by a traffic light, which "
                f"vehicle {vid}'s controller would ignore (it drives with SUMO's right of "
                "way off); unsignalize the junction first (load_junction(..., "
                "unsignalize=True), or unsignalize = true in a scenario)"
            )

    def _movement_on(self, route: tuple[str, ...]) -> Movement | None:
        """The junction movement a route drives through (None: it does not)."""
        pairs = set(zip(route, route[1:], strict=False))
        return next((x for x in self.junction.movements if (x.from_edge, x.to_edge) in pairs), None)

