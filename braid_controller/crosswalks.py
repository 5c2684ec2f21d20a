"""People on and near pedestrian crossings, as a braid car's command filter.

What a car sees: the crossings of its junction (the map: centre line, width,
whether people have priority) and every person's position and velocity (no
message, no intent: where they walk is read from how they move). What it does,
every step, whatever its decision said (:class:`YieldToPeople`):

- at a crossing with priority (a zebra) it stops before the crossing while a
  person is on it, or at its kerb and not walking away from it (standing,
  stepping on, walking past its end), or walking so that they are on it
  within :data:`STEP_ON` s, and has not yet passed the
  band the car's body sweeps across it; once the person is
  beyond that band and walking away, the car goes on behind them;
- at a crossing without priority it stops for a person on it (or stepping onto
  it) who has not passed its band, and does not wait for people at the kerb;
- a car that can no longer stop before a crossing (braking at
  :data:`KERB_DECEL` for a person at the kerb, at :data:`BRAKE` for one on the
  crossing) goes on across it rather than stopping on it, but for a person
  walking beyond a zebra's end in line with it (within :data:`KERB_TURN`) who
  could reach its band before its body has cleared the crossing at the speed
  it drives (walking at least :data:`WALK_FAST`): for them it brakes at up to
  :data:`BRAKE` where it still can;
- it does not enter a crossing it cannot clear, nor wait on one: while the
  car ahead on its path, if it braked now, would stand with its body less
  than the car's length plus :data:`CLEAR_ROOM` beyond the crossing (and the
  standstill gap the car keeps behind it,
  :data:`~braid_controller.rollouts.FOLLOW_GAP`), while it
  would have to stop for a next crossing that close beyond it, or while
  the rest of its decision holds it (the order of passage's hold line is the
  box's entry, and SUMO lays crossings inside the box), it waits before the
  crossing (a car stopped on a zebra blocks the people, and SUMO's people wait
  for it: it and they would wait for each other);
- a car that stands in the box before a zebra, held only by people standing
  still at its kerb, takes their wait as letting it go after
  :data:`WAVE_AFTER` s (SUMO's people wait for a car already in the junction:
  each would wait for the other) and goes on across that zebra while they
  stand (anyone who moves holds it again);
- it never drives into a person in its way: anyone walking whose disc is
  within its half width plus :data:`CLEARANCE` of its path ahead (a person
  standing: plus :data:`STILL_CLEARANCE`) is a standing obstacle to stop
  behind (the safe speed of :func:`braid_controller.following.safe_speed`).

Conventions: m, s, m/s; a crossing's axis ``t`` runs from its centre line's
first point (0) to its last (``length``), its offset ``w`` to the left of that.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .config import BraidConfig
from .decision import Decision
from .following import FOLLOW_DECEL, body_ahead, safe_speed
from .geometry import PathGeometry
from .observation import Observation
from .rollouts import FOLLOW_GAP

#: Half the width (m) of the car's body swept along its path (a 1.8 m car).
HALF_WIDTH = 0.9
#: Room (m) a person keeps from the car's body before it counts as in the way,
#: and a person's radius (m; SUMO's pedestrian type is 0.48 m wide).
CLEARANCE = 0.5
PERSON_RADIUS = 0.24
#: The room (m) a standing person keeps from the body.
STILL_CLEARANCE = 0.2
#: A person within this (m) beyond a crossing's end, on its walking area, is at its kerb.
KERB = 2.0
#: Out to this (m) beyond a zebra's end, a person walking along the sidewalk
#: towards the zebra's axis holds a car as one at the kerb: SUMO's people walk
#: in stripes across the whole sidewalk (3 m on the built junctions; netconvert
#: guesses 2 m) and turn onto the zebra from the outer stripe without slowing.
KERB_TURN = 3.0
#: Such a walker holds a car moving off if they are within the zebra's width
#: (plus :data:`CLEARANCE` each side) or will be within this (s): a car moving
#: off passes :data:`QUEUED` in about 0.4 s and then can no longer wait.
TURN_LOOK = 1.0
#: ... and if they are within this (m), along the zebra, of the stretch the
#: car's body sweeps: one turning at the far end gets there after a car moving
#: off has cleared the zebra (a 3 m zebra and its length in about 2.5 s;
#: people walk 1.3 m/s).
TURN_REACH = 4.0
#: A car's front standing up to this (m) past the zone's edge, where it stops
#: for a crossing once past its stop point (SUMO's steps leave it a few cm
#: beyond), still stands before the crossing.
OVERSHOOT = 0.3
#: A person off a zebra whose walk, held straight, takes them onto it within
#: this (s) is about to step on: a car waits for them as for one at the kerb
#: (SUMO's people step onto a zebra without looking, so a car that waits only
#: for the kerb is seconds late).
STEP_ON = 3.0
_STEP_TIMES = np.arange(0.5, STEP_ON + 1e-9, 0.5)
#: Where (m before the crossing, front bumper) a car stops for it.
STOP_GAP = 1.0
#: Beyond the band (m) a person who walks away from it has passed the car.
PASSED = 0.5
#: Braking (m/s^2) a car accepts to stop for a person at a kerb; for one on the
#: crossing, up to its emergency braking BRAKE.
KERB_DECEL = 4.5
BRAKE = 9.0
#: The walking speed (m/s) a car assumes at least for someone beyond a zebra's end
#: when it asks whether it clears the crossing before they reach its band (the fast end
#: of the walking speeds people are given; SUMO's default pedestrian: 1.39).
WALK_FAST = 1.5
#: A person moving slower than this (m/s) stands; faster along the axis, walks that way.
STANDING = 0.2
#: A command below this (m/s) holds a car; the room (m) a car needs beyond a
#: crossing behind the car ahead, besides its own length.
QUEUED = 1.0
CLEAR_ROOM = 1.0
#: A car standing in the box before a zebra whose only hold is someone
#: standing still at its kerb, for this long (s) while the car stands too,
#: takes the wait as theirs and goes: SUMO's people wait at a kerb for a car
#: already in the junction, and a car that waits for them there waits for
#: each other (a person stood 15.5 s at RiLSA1's kerb so).
WAVE_AFTER = 2.0
#: How far ahead (m) people in the car's way are looked for.
LOOK_AHEAD = 40.0
#: Path sample spacing (m) for where a path meets a crossing.
_STEP = 0.25


@dataclass(frozen=True)
class CrossingMap:
    """A crossing as a driver knows it from the map: id, centre line from
    ``a`` to ``b`` (m), width (m), whether people have priority (a zebra)."""

    id: str
    a: tuple[float, float]
    b: tuple[float, float]
    width: float
    priority: bool

    @cached_property
    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """Its first point, unit axis, unit left normal ((2,) each) and length
        (m), worked out once (read-only: every car's check of every step
        reads them)."""
        a, b = np.asarray(self.a, dtype=float), np.asarray(self.b, dtype=float)
        length = float(np.hypot(*(b - a)))
        u = (b - a) / length if length > 0 else np.array([1.0, 0.0])
        return a, u, np.array([-u[1], u[0]]), length


@dataclass(frozen=True)
class Zone:
    """Where a path meets a crossing: the front bumper's arc lengths (m) from
    first touching its strip to leaving it, and the band ``[t_lo, t_hi]`` (m on
    the crossing's axis) the car's body sweeps."""

    crossing: int
    s_in: float
    s_out: float
    t_lo: float
    t_hi: float


@dataclass
class Crosswalks:
    """The crossings of a junction and, per path, where it meets them (worked
    out once per path and kept: the map does not change)."""

    crossings: tuple[CrossingMap, ...]
    _zones: dict[int, tuple[Zone, ...]] = field(default_factory=dict, repr=False)
    _samples: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, repr=False)

    def samples(self, path: PathGeometry) -> tuple[np.ndarray, np.ndarray]:
        """Arc lengths (k,) and points (k, 2) every :data:`_STEP` m along a path."""
        got = self._samples.get(path.index)
        if got is None:
            s = np.arange(0.0, path.length + _STEP, _STEP)
            got = self._samples[path.index] = (s, np.asarray(path.point_at(s), dtype=float))
        return got

    def zones(self, path: PathGeometry) -> tuple[Zone, ...]:
        """Where ``path`` meets each crossing, in order along it."""
        got = self._zones.get(path.index)
        if got is None:
            s, pts = self.samples(path)
            found = [z for k, c in enumerate(self.crossings) if (z := _zone(k, c, s, pts))]
            got = self._zones[path.index] = tuple(sorted(found, key=lambda z: z.s_in))
        return got


def _axes(c: CrossingMap) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    return c.axes


def _frame(c: CrossingMap, people: People) -> tuple[np.ndarray, ...]:
    """Everyone's position (t, w) (m) and velocity (vt, vw) (m/s) in the axes
    of crossing ``c`` (the conventions above)."""
    a, u, n, _ = _axes(c)
    d = people.position - a
    return d @ u, d @ n, people.velocity @ u, people.velocity @ n


def _zone(k: int, c: CrossingMap, s: np.ndarray, pts: np.ndarray) -> Zone | None:
    a, u, n, length = _axes(c)
    d = pts - a
    t, w = d @ u, d @ n
    inside = (np.abs(w) <= 0.5 * c.width + HALF_WIDTH) & (t >= -HALF_WIDTH)
    inside &= t <= length + HALF_WIDTH
    if not inside.any():
        return None
    hit = np.flatnonzero(inside)
    tt = t[hit]
    return Zone(
        k,
        float(s[hit[0]]),
        float(s[hit[-1]]),
        float(tt.min()) - HALF_WIDTH,
        float(tt.max()) + HALF_WIDTH,
    )


@dataclass(slots=True)
class People:
    """The people of one step as every car sees them: positions (m, 2) m,
    velocities (m, 2) m/s, and the junction's :class:`Crosswalks`."""

    position: np.ndarray
    velocity: np.ndarray
    walks: Crosswalks


def people_seen(obs: Observation) -> tuple[People, PathGeometry, float] | None:
    """The step's people, the ego's path and its front's arc length on it
    (m), or None when nobody is in the scene or the ego has no place on its
    path (NaN): what every check of the people by a car starts from."""
    people = obs.scene.people
    if people is None or not len(people.position):
        return None
    s_me = float(obs.s[obs.ego])
    if s_me != s_me:
        return None
    return people, obs.movements[obs.own_movement], s_me


@dataclass
class Waved:
    """One car's memory of the people who wait for it: how long (s) it has
    stood in the box held only by people standing still at a zebra's kerb
    (``mutual``), and the zebras (ids) at which it took their wait as letting it
    go (it goes on across those while they stand)."""

    mutual: float = 0.0
    crossings: set[str] = field(default_factory=set)


def _blocking(c: CrossingMap, z: Zone, people: People) -> tuple[bool, bool, bool, bool]:
    """(anyone on the crossing who has not passed the band, anyone at its kerb
    the car must wait for who moves, anyone beyond the kerb who may turn onto
    the zebra: a car about to move off waits for them too, anyone standing
    still at a zebra's kerb: the car waits for them unless they wait for it)."""
    length = _axes(c)[3]
    t, w, vt, vw = _frame(c, people)
    near = (np.abs(w) <= 0.5 * c.width + CLEARANCE) & (t >= -KERB) & (t <= length + KERB)
    if not near.any():
        turning = c.priority and _turning(c, z, (t, w), (vt, vw))
        return False, c.priority and _stepping_on(c, t, w, people), turning, False
    on = near & (t >= 0.0) & (t <= length)
    away = ((t > z.t_hi + PASSED) & (vt > STANDING)) | ((t < z.t_lo - PASSED) & (vt < -STANDING))
    # a walk on a crossing that has passed the band (or has not reached it, walking away)
    on_crossing = bool((on & ~away).any())
    kerb = near & ~on
    stepping = ((t < 0.0) & (vt > STANDING)) | ((t > length) & (vt < -STANDING))
    if not c.priority:
        return on_crossing, bool((kerb & stepping).any()), False, False
    # at a zebra's kerb anyone but a person walking away from it holds the car:
    # standing, stepping on, or walking past its end (SUMO's people turn onto a
    # zebra from the sidewalk without slowing, and a straight-line look sees
    # the turn only when the car can no longer stop)
    leaving = ((t < 0.0) & (vt < -STANDING)) | ((t > length) & (vt > STANDING))
    still = np.hypot(vt, vw) < STANDING
    at_kerb = bool((kerb & ~leaving & ~still).any())
    turning = _turning(c, z, (t, w), (vt, vw))
    standing = bool((kerb & still).any())
    return on_crossing, at_kerb or _stepping_on(c, t, w, people), turning, standing


def _turning(c: CrossingMap, z: Zone, at: tuple, vel: tuple) -> bool:
    """Anyone off a zebra, within :data:`KERB_TURN` beyond an end and
    :data:`TURN_REACH` of the car's band ``z``, walking along the sidewalk
    towards the zebra's axis and in (or within :data:`TURN_LOOK` s of) its
    width, and not walking away from the zebra (off it just now): a turn onto
    the zebra may still come. ``at``: everyone's axis coordinates (t, w) (m),
    ``vel``: their velocities along them (m/s), as :func:`_blocking` has them."""
    (t, w), (vt, vw) = at, vel
    length = _axes(c)[3]
    before, beyond = (t >= -KERB_TURN) & (t < 0.0), (t > length) & (t <= length + KERB_TURN)
    ends = (before & (vt >= -STANDING) & (z.t_lo - t <= TURN_REACH)) | (
        beyond & (vt <= STANDING) & (t - z.t_hi <= TURN_REACH)
    )
    towards = (w * vw < 0.0) & (np.abs(vw) > STANDING)
    band = np.abs(w) - np.abs(vw) * TURN_LOOK <= 0.5 * c.width + CLEARANCE
    return bool((ends & towards & band).any())


def _reaches_band(c: CrossingMap, z: Zone, people: People, clear: float) -> bool:
    """Whether anyone walking beyond an end of a zebra, in line with it (within
    :data:`KERB_TURN` of the end, in its width plus :data:`CLEARANCE`; not
    walking away from it), can reach the band ``z`` the car's body sweeps
    (their disc within :data:`CLEARANCE` of it) within ``clear`` s, walking at
    their speed or :data:`WALK_FAST`, whichever is more. Only those in line:
    counting those beside it walking towards its axis too made the brake
    flip-flop as cars slowed, and they crept onto the strip where people
    walked into them (RiLSA1, three seeds: 10 people touched against 3); kept
    until they passed, it held cars for every walker near a zebra's end
    (RiLSA1 61.8 s against 46.8, as many touches)."""
    if not c.priority:
        return False
    length = _axes(c)[3]
    t, w, vt, _ = _frame(c, people)
    speed = np.hypot(people.velocity[:, 0], people.velocity[:, 1])
    half = 0.5 * c.width
    off = ~((t >= 0.0) & (t <= length) & (np.abs(w) <= half))
    ends = ((t >= -KERB_TURN) & (t < 0.0) & (vt >= -STANDING)) | (
        (t > length) & (t <= length + KERB_TURN) & (vt <= STANDING)
    )
    walking = off & ends & (speed >= STANDING) & (np.abs(w) <= half + CLEARANCE)
    if not walking.any():
        return False
    # distance from each walker to the band's rectangle on the crossing
    dt_ = np.maximum(np.maximum(z.t_lo - t, t - z.t_hi), 0.0)[walking]
    dw = np.maximum(np.abs(w) - half, 0.0)[walking]
    gap = np.hypot(dt_, dw) - PERSON_RADIUS - CLEARANCE
    return bool((gap <= np.maximum(speed[walking], WALK_FAST) * clear).any())


def _stepping_on(c: CrossingMap, t: np.ndarray, w: np.ndarray, people: People) -> bool:
    """Anyone off the crossing (axis coordinates ``t``, ``w``) whose walk held
    straight reaches it within :data:`STEP_ON` s."""
    _, u, n, length = _axes(c)
    half = 0.5 * c.width
    off = ~((t >= 0.0) & (t <= length) & (np.abs(w) <= half))
    if not off.any():
        return False
    vt, vw = people.velocity[off] @ u, people.velocity[off] @ n
    tt = t[off][:, None] + vt[:, None] * _STEP_TIMES
    ww = w[off][:, None] + vw[:, None] * _STEP_TIMES
    return bool(((tt >= 0.0) & (tt <= length) & (np.abs(ww) <= half)).any())


def _in_the_way(
    s_me: float, length: float, path: PathGeometry, walks: Crosswalks, people: People
) -> float:
    """Distance (m) along the path from the front bumper to the first person
    in the car's way ahead (inf: nobody within :data:`LOOK_AHEAD`). A person
    whose nearest point of the path is beside the car's body (behind its
    front) is beside it, not in its way."""
    s, pts = walks.samples(path)
    ahead = (s > s_me - length) & (s < s_me + LOOK_AHEAD)
    if not ahead.any():
        return math.inf
    sa, pa = s[ahead], pts[ahead]
    reach = HALF_WIDTH + CLEARANCE + PERSON_RADIUS
    # only people within reach of the stretch ahead (a town has many elsewhere)
    lo, hi = pa.min(axis=0) - reach, pa.max(axis=0) + reach
    pos = people.position
    box = (pos[:, 0] >= lo[0]) & (pos[:, 0] <= hi[0]) & (pos[:, 1] >= lo[1]) & (pos[:, 1] <= hi[1])
    near = pos[box]
    if not len(near):
        return math.inf
    # a person standing beside the path, clear of the body, stays there: only
    # one walking keeps the clearance (SUMO's people stand beside a car that
    # blocks their crossing, waiting for it to go)
    vel = people.velocity[box]
    still = np.hypot(vel[:, 0], vel[:, 1]) < STANDING
    limit = np.where(still, HALF_WIDTH + STILL_CLEARANCE + PERSON_RADIUS, reach)
    # each person's nearest sample of the stretch (one table for all of them)
    dd = np.hypot(pa[None, :, 0] - near[:, None, 0], pa[None, :, 1] - near[:, None, 1])
    k = np.argmin(dd, axis=1)
    hit = (dd[np.arange(len(near)), k] < limit) & (sa[k] > s_me)
    return float(sa[k[hit]].min()) - s_me if hit.any() else math.inf


def _room(s_me: float, z: Zone, slow: bool) -> float | None:
    """Room (m) the front at ``s_me`` has to stop before zone ``z`` (None: it is
    at the crossing). It stops STOP_GAP before the zone; past that point, at
    the zone's edge (the strip widened by half the car's width): a car only
    creeping past its stop point can still stop short of the strip. A front
    standing a few cm past either still stands before the crossing (room 0),
    and a ``slow`` car's (below :data:`QUEUED`) up to :data:`HALF_WIDTH` past
    the zone's edge: short of the strip itself where the path meets it square
    (the order of passage stops cars at the box's entry, which can lie there)."""
    if s_me <= z.s_in - STOP_GAP + 0.5:
        return max(z.s_in - STOP_GAP - s_me, 0.0)
    if s_me <= z.s_in + (HALF_WIDTH if slow else OVERSHOOT):
        return max(z.s_in - s_me, 0.0)
    return None


def _chain(i: int, zones: tuple[Zone, ...], length: float) -> range:
    """Zone ``i`` and every zone after it so soon that a car stopping for that
    one would stand on this one (a right turn between two zebras at a tight
    corner): indices into ``zones``."""
    j = i + 1
    while j < len(zones) and zones[j].s_in - STOP_GAP - zones[i].s_out < length + CLEAR_ROOM:
        j += 1
    return range(i, j)


def _chained(i: int, zones: tuple[Zone, ...], blocking: Callable, length: float) -> tuple:
    """What holds a car at crossing ``i`` (on, kerb, turning, standing at the
    kerb; see :func:`_blocking`), with every crossing so soon after it that a
    car stopping for that one would stand on this one (a right turn between
    two zebras at a tight corner): those hold the car before this one too, as
    it would not clear it; and the zones (indices) whose people stand still."""
    on, kerb, turn, still = blocking(i)
    standing = [i] if still else []
    for j in _chain(i, zones, length)[1:]:
        on_j, kerb_j, turn_j, still_j = blocking(j)
        on, kerb, turn = on or on_j, kerb or kerb_j, turn or turn_j
        standing += [j] if still_j else []
    return on, kerb, turn, standing


def _loses_race(i: int, zones: tuple[Zone, ...], people: People, car: tuple) -> bool:
    """Whether someone beyond an end of zebra ``i``, or of one chained to it
    (:func:`_chained`), can reach the car's band there before its body has
    cleared that crossing driving on at its speed (:func:`_reaches_band`);
    ``car``: its front's arc length (m), speed (m/s) and length (m)."""
    s_me, v_me, length = car
    for j in _chain(i, zones, length):
        z = zones[j]
        clear = (z.s_out + length - s_me) / max(v_me, STANDING)
        if _reaches_band(people.walks.crossings[z.crossing], z, people, clear):
            return True
    return False


def _waited(wave: Waved | None, ids: set[str], v_me: float, dt: float) -> None:
    """Count the step in ``wave`` (:class:`Waved`): the car stands in the box
    held only by people standing still at the kerbs of zebras ``ids``; after
    :data:`WAVE_AFTER` s of that, those zebras no longer hold it."""
    if wave is None:
        return
    if not ids or v_me >= STANDING:
        wave.mutual = 0.0
        return
    wave.mutual += dt
    if wave.mutual >= WAVE_AFTER - 1e-9:
        wave.crossings |= ids
        wave.mutual = 0.0


def yield_speed(
    s_me: float,
    v_me: float,
    length: float,
    path: PathGeometry,
    people: People,
    dt: float,
    *,
    queue: float = math.inf,
    held: bool = False,
    wave: Waved | None = None,
    limit: float = math.inf,
) -> float:
    """The highest speed (m/s) at which a car at arc length ``s_me`` (m, front
    bumper) on ``path``, driving ``v_me`` m/s, keeps the rules above (inf: none
    binds); ``length``: its body (m); ``queue``: how far (m) ahead of its front
    the body of the car ahead would begin if it braked now (inf: none); ``held``:
    whether the rest of its decision holds it (below :data:`QUEUED`): it then
    waits before the next crossing, not on it (the order of passage holds cars
    at the box's entry, and SUMO lays crossings inside the box); ``wave``: the
    car's :class:`Waved` (None: people standing at a kerb always hold it),
    updated; ``limit``: a stop allowing at least this (m/s) is not worked out (inf)."""
    cap, car = math.inf, (s_me, v_me, length)
    walks = people.walks
    zones = walks.zones(path)
    found: dict[int, tuple[bool, bool, bool, bool]] = {}
    waiting: set[str] = set()

    def blocking(k: int) -> tuple[bool, bool, bool, bool]:
        if k not in found:  # people standing at a kerb who wait for the car do not hold it
            c = walks.crossings[zones[k].crossing]
            on, kerb, turn, still = _blocking(c, zones[k], people)
            found[k] = on, kerb, turn, still and not (wave and c.id in wave.crossings)
        return found[k]

    for i, z in enumerate(zones):
        if s_me - length > z.s_out:
            continue  # the whole body is past this crossing
        room = _room(s_me, z, v_me < QUEUED)
        if room is None or (bound := safe_speed(room, 0.0, dt)) >= limit:
            continue  # its front is at the crossing (clear it), or it is far yet
        # behind the car ahead it stands FOLLOW_GAP off its rear (how it follows)
        blocked = held or s_me + queue - FOLLOW_GAP < z.s_out + length + CLEAR_ROOM
        if blocked and v_me * v_me <= 2.0 * BRAKE * (room + 0.5):
            cap = min(cap, bound)  # it could not clear it
            continue
        on, kerb, turn, standing = _chained(i, zones, blocking, length)
        stop, gentle = (v_me * v_me / (2.0 * d) <= room + 0.5 for d in (BRAKE, KERB_DECEL))
        # a car moving off (below QUEUED) is on the zebra before a walker
        # turning the corner can see it slow: it waits for them
        kerb = kerb or (turn and v_me < QUEUED)
        held_here = (on and stop) or ((kerb or standing) and gentle)
        # too late to stop gently for someone beyond an end who would reach it first
        if held_here or (stop and not gentle and _loses_race(i, zones, people, car)):
            cap = min(cap, bound)
        # waiting for each other: standing at its stop point, held there by them only
        if standing and not (on or kerb) and bound < QUEUED and s_me > path.entry_s:
            waiting |= {walks.crossings[zones[j].crossing].id for j in standing}
    _waited(wave, waiting, v_me, dt)
    return min(cap, _way_cap(s_me, length, path, people, dt=dt, limit=limit))


def _way_cap(
    s_me: float, length: float, path: PathGeometry, people: People, *, dt: float, limit: float
) -> float:
    """The speed (m/s) that stops the car before the first person in its way
    (:func:`_in_the_way`; inf: nobody), or inf when nobody is near enough for
    that speed to be below ``limit``: a person at distance d from the front is
    at least d minus their reach along the path from it."""
    if not len(people.position):
        return math.inf
    s, pts = people.walks.samples(path)
    k = min(max(int(s_me / _STEP), 0), len(s) - 1)  # a sample within _STEP of the front
    d = people.position - pts[k]
    near = math.sqrt(float(np.min(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])))
    reach = HALF_WIDTH + CLEARANCE + PERSON_RADIUS
    if safe_speed(near - _STEP - reach - STOP_GAP, 0.0, dt) >= limit:
        return math.inf
    gap = _in_the_way(s_me, length, path, people.walks, people)
    return safe_speed(gap - STOP_GAP, 0.0, dt) if gap < math.inf else math.inf


def held_by_people(s: float, path: PathGeometry, people: People, length: float, dt: float) -> bool:
    """Whether a car standing with its front at arc length ``s`` (m) on
    ``path`` stands there for people: the rules above, whatever the car ahead
    and its decision, hold it (a speed below :data:`QUEUED`) where it stands
    (its front within about 0.2 m of where it stops for a crossing, ``dt`` s
    steps). Every car can tell this of every other from what it sees."""
    return yield_speed(s, 0.0, length, path, people, dt, limit=QUEUED) < QUEUED


def crossing_states(obs: Observation) -> list[tuple[CrossingMap, Zone, tuple]]:
    """Each crossing the ego's path meets, where (its :class:`Zone`), and what
    its people do there: (on it, at its kerb and moving, turning its corner,
    standing at its kerb), the flags :func:`yield_speed` starts from (empty:
    nobody in the scene). For reading a run (``tools/watch_cars.py``)."""
    seen = people_seen(obs)
    if seen is None:
        return []
    people, path, _ = seen
    walks = people.walks
    return [
        (walks.crossings[z.crossing], z, _blocking(walks.crossings[z.crossing], z, people))
        for z in walks.zones(path)
    ]


@dataclass(frozen=True)
class YieldToPeople:
    """The command filter of :func:`yield_speed`: the command is at most the
    speed that keeps every person safe and a zebra's priority (a scene without
    people leaves the command as it is). Its one state per car is the
    :class:`Waved` of the people who wait for it."""

    def build(self, config: BraidConfig) -> _YieldFilter:
        return _YieldFilter(config.vehicle_length)


class _YieldFilter:
    def __init__(self, length: float) -> None:
        self.length = length
        self.wave = Waved()

    def __call__(self, obs: Observation, u: float, last: Decision | None) -> float:
        seen = people_seen(obs)
        if seen is None:
            self.wave.mutual = 0.0
            return u
        people, path, s_me = seen
        ahead = body_ahead(obs, self.length, LOOK_AHEAD)
        # where the car ahead's body would stand if it braked now
        queue = math.inf if ahead is None else ahead[0] + ahead[1] ** 2 / (2.0 * FOLLOW_DECEL)
        v_me = float(obs.speed[obs.ego])
        v = yield_speed(
            s_me,
            v_me,
            self.length,
            path,
            people,
            obs.step_length,
            queue=queue,
            held=u < QUEUED,
            wave=self.wave,
            limit=u,
        )
        return u if v >= u else v
