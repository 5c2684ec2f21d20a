"""The people of a run, watched every step: their states for the controllers,
collisions with vehicles (each vehicle's body against the person's disc), the
closest approach of a vehicle to each person, and how long each stood at a
kerb.

A person is a disc of :data:`PERSON_RADIUS` m around SUMO's position; a vehicle
is its ``length`` x ``width`` rectangle behind the front bumper (as in
:mod:`sumo_net.collisions`). A person stands at a kerb while its speed is below
:data:`STANDING` m/s on a walking area (where SUMO's people wait for a
crossing).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

#: Every touch of a person is logged as a warning when it happens (as the
#: monitors' findings are), warm-up included.
logger = logging.getLogger(__name__)

#: Radius (m) of a person's disc: half the width of SUMO's pedestrian type (0.48 m).
PERSON_RADIUS = 0.24
#: Below this speed (m/s) a person stands.
STANDING = 0.1
#: People this close (m) to a vehicle's body count for the closest approach;
#: farther ones are not looked at (the cost stays a few numpy calls a step).
NEAR = 10.0
#: Post-encroachment time: the cell size (m) of the grid on which a person and
#: a vehicle's body meet, and how long (s) after one left a cell the other's
#: arrival still counts (longer is no conflict).
PET_CELL = 0.5
PET_WINDOW = 5.0
#: Points of a vehicle's body, as (fraction of its length back from the front,
#: fraction of its width to the left of the centre): where it covers cells.
_BODY = [(a, b) for a in (0.0, 0.25, 0.5, 0.75, 1.0) for b in (-0.5, -0.17, 0.17, 0.5)]
_BODY_A = np.array([a for a, _ in _BODY])[None, :]
_BODY_B = np.array([b for _, b in _BODY])[None, :]
#: Every this many s of run time the people's positions are kept (``people.csv``
#: of ``run``, what ``animate`` draws): an hour of 100 people is 720,000 rows.
TRACK_EVERY = 0.5


@dataclass(frozen=True)
class PersonHit:
    """A vehicle's body first touching a person's disc at ``time`` (s), at the
    person's position ``x``, ``y`` (m); ``speed``: the vehicle's (m/s)."""

    vehicle: str
    person: str
    time: float
    x: float
    y: float
    speed: float
    source: str = "ours"  # "ours" (the geometric test) or "sumo" (SUMO's own report)


@dataclass
class PeopleLog:
    """What the watch found in a run: hits (ours and SUMO's), each person's
    closest approach (m, between the body and the disc; absent: no vehicle
    within :data:`NEAR`), its longest stand at a kerb (s) and when it was first
    and last seen (s)."""

    hits: list[PersonHit] = field(default_factory=list)
    closest: dict[str, float] = field(default_factory=dict)
    kerb_wait: dict[str, float] = field(default_factory=dict)
    seen: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: (time s, person, x m, y m, speed m/s) every :data:`TRACK_EVERY` s
    track: list[tuple[float, str, float, float, float]] = field(default_factory=list)
    #: person -> the shortest post-encroachment time (s) of a vehicle with them
    #: (absent: none within PET_WINDOW)
    pet: dict[str, float] = field(default_factory=dict)

    def ours(self) -> list[PersonHit]:
        return [h for h in self.hits if h.source == "ours"]

    def sumo(self) -> list[PersonHit]:
        return [h for h in self.hits if h.source == "sumo"]


def body_distance(
    point: np.ndarray, front: np.ndarray, heading: np.ndarray, length: np.ndarray, width: np.ndarray
) -> np.ndarray:
    """Distance (m) from ``point`` (2,), or from each of ``point`` (n, 2), to
    each vehicle's rectangle (0 inside): ``front`` (n, 2) m, ``heading`` (n,)
    rad CCW from east, ``length`` / ``width`` (n,) m."""
    d = np.asarray(point) - front
    c, s = np.cos(heading), np.sin(heading)
    along = d[:, 0] * c + d[:, 1] * s  # forward from the front bumper
    side = -d[:, 0] * s + d[:, 1] * c
    ex = np.maximum(np.maximum(along, -length - along), 0.0)  # outside [-length, 0]
    ey = np.maximum(np.abs(side) - 0.5 * width, 0.0)
    return np.hypot(ex, ey)


class PeopleWatch:
    """Reads the people every step and keeps their :class:`PeopleLog`."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.log = PeopleLog()
        self._touching: set[tuple[str, str]] = set()
        self._standing: dict[str, float] = {}
        self._sumo_seen: set[frozenset[str]] = set()
        self._next_track = 0.0
        # grid cell -> (last time s a vehicle's body covered it, which); -> a person
        self._cell_vehicle: dict[tuple[int, int], tuple[float, str]] = {}
        self._cell_person: dict[tuple[int, int], tuple[float, str]] = {}
        #: the step's people: ids, positions (m, 2) m, velocities (m, 2) m/s
        self.ids: tuple[str, ...] = ()
        self.position = np.zeros((0, 2))
        self.velocity = np.zeros((0, 2))

    def step(
        self,
        t: float,
        people: tuple,
        vehicles: tuple[Sequence[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """One step: ``people`` = (ids, positions (m, 2), headings (m,) rad,
        speeds (m,), road ids) from SUMO; ``vehicles`` = (ids, fronts (n, 2),
        headings, speeds, lengths, widths)."""
        ids, pos, heading, speed, roads = people
        self.ids = tuple(ids)
        self.position = pos
        self.velocity = np.stack([speed * np.cos(heading), speed * np.sin(heading)], axis=-1)
        for k, pid in enumerate(ids):
            first = self.log.seen.get(pid, (t, t))[0]
            self.log.seen[pid] = (first, t)
            self._stand(pid, roads[k], float(speed[k]))
        if t >= self._next_track - 1e-9 and len(ids):
            self._next_track = t + TRACK_EVERY
            xy, v = pos.tolist(), speed.tolist()
            self.log.track += [(t, p, *xy[k], v[k]) for k, p in enumerate(ids)]
        if len(ids) and len(vehicles[0]):
            self._contacts(t, vehicles)

    def _stand(self, pid: str, road: str, v: float) -> None:
        """Count a step a person stands on a walking area (its longest stand kept)."""
        if v < STANDING and road.startswith(":") and "_w" in road:
            w = self._standing.get(pid, 0.0) + self.dt
            self._standing[pid] = w
            if w > self.log.kerb_wait.get(pid, 0.0):
                self.log.kerb_wait[pid] = w
        else:
            self._standing.pop(pid, None)
            self.log.kerb_wait.setdefault(pid, 0.0)

    def _contacts(self, t: float, vehicles: tuple) -> None:
        """Closest approaches and touches of the step, over every person and
        vehicle pair whose front is within reach (one table for all pairs)."""
        vids, front, heading, speed, length, width = vehicles
        reach = NEAR + length  # a front within this of a person can bring the body near
        pos = self.position
        fronts = np.hypot(front[None, :, 0] - pos[:, None, 0], front[None, :, 1] - pos[:, None, 1])
        pk, vi = np.nonzero(fronts < reach[None, :])  # by person, then vehicle
        if len(pk):
            dist = body_distance(pos[pk], front[vi], heading[vi], length[vi], width[vi])
            starts = np.flatnonzero(np.r_[True, pk[1:] != pk[:-1]])
            least = np.minimum.reduceat(dist, starts).tolist()
            for k, d in zip(pk[starts].tolist(), least, strict=True):
                pid = self.ids[k]
                gap = d - PERSON_RADIUS
                if gap < self.log.closest.get(pid, math.inf):
                    self.log.closest[pid] = max(gap, 0.0)
            self._touches(t, vehicles, pk, vi, dist)
        self._encroachments(t, vehicles, np.unique(vi))

    def _touches(self, t: float, vehicles: tuple, pk, vi, dist: np.ndarray) -> None:
        """Log each pair (person ``pk``, vehicle ``vi``) whose body distance
        ``dist`` is below a person's radius, once per contact."""
        vids, speed = vehicles[0], vehicles[3]
        touching = dist < PERSON_RADIUS
        if not touching.any() and not self._touching:
            return
        for k, i, now in zip(pk.tolist(), vi.tolist(), touching.tolist(), strict=True):
            key = (vids[i], self.ids[k])
            if not now:
                self._touching.discard(key)
            elif key not in self._touching:
                self._touching.add(key)
                x, y = self.position[k]
                self.log.hits.append(
                    PersonHit(vids[i], key[1], t, float(x), float(y), float(speed[i]))
                )
                logger.warning(
                    "t = %.1f s: %s touched %s at %.1f m/s", t, vids[i], key[1], speed[i]
                )

    def _encroachments(self, t: float, vehicles: tuple, idx: np.ndarray) -> None:
        """Post-encroachment times on a grid of PET_CELL: a person entering a
        cell a vehicle's body left less than PET_WINDOW s ago, or a body
        covering a cell a person left that recently (the vehicles near people)."""
        vids, front, heading, _, length, width = vehicles
        mine: dict[tuple[int, int], str] = {}
        if len(idx):
            # every body point of every vehicle near people in one table, in the
            # order (vehicle, point) a loop would visit them (a later write wins)
            rows = idx.tolist()
            c = np.array([math.cos(heading[i]) for i in rows])[:, None]
            s_ = np.array([math.sin(heading[i]) for i in rows])[:, None]
            lng, wid = length[idx][:, None], width[idx][:, None]
            x = front[idx, 0][:, None] - _BODY_A * lng * c - _BODY_B * wid * s_
            y = front[idx, 1][:, None] - _BODY_A * lng * s_ + _BODY_B * wid * c
            cx = np.floor_divide(x, PET_CELL).astype(np.int64).ravel().tolist()
            cy = np.floor_divide(y, PET_CELL).astype(np.int64).ravel().tolist()
            owners = [vids[i] for i in rows for _ in range(len(_BODY))]
            mine = dict(zip(zip(cx, cy, strict=True), owners, strict=True))
        for cell, vid in mine.items():
            seen = self._cell_person.get(cell)
            if seen is not None and 0.0 < t - seen[0] <= PET_WINDOW:
                self._encroached(seen[1], t - seen[0])
            self._cell_vehicle[cell] = (t, vid)
        cells = np.floor_divide(self.position, PET_CELL).astype(np.int64).tolist()
        for (i, j), pid in zip(cells, self.ids, strict=True):
            cell = (i, j)
            seen = self._cell_vehicle.get(cell)
            if seen is not None and cell not in mine and 0.0 < t - seen[0] <= PET_WINDOW:
                self._encroached(pid, t - seen[0])
            self._cell_person[cell] = (t, pid)

    def _encroached(self, pid: str, pet: float) -> None:
        if pet < self.log.pet.get(pid, math.inf):
            self.log.pet[pid] = pet

    def sumo_records(self, t: float, records: list[tuple[str, str]]) -> list[tuple[str, str]]:
        """SUMO's collision records of the step: those with a person logged
        (once per pair), the vehicles' own returned."""
        people = set(self.log.seen)
        rest = []
        for collider, victim in records:
            if collider in people or victim in people:
                key = frozenset((collider, victim))
                if key not in self._sumo_seen:
                    self._sumo_seen.add(key)
                    pid, vid = (collider, victim) if collider in people else (victim, collider)
                    self.log.hits.append(
                        PersonHit(vid, pid, t, math.nan, math.nan, math.nan, "sumo")
                    )
                    logger.warning("t = %.1f s: SUMO reports %s touching %s", t, vid, pid)
            else:
                rest.append((collider, victim))
        return rest
