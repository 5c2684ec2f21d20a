"""Monitors that every run keeps on: starvation, locks, speeding and cars a
junction does not see.

A run's monitors watch the states the step loop has read anyway and say, in
the run's measures and as a warning the moment it happens, what a reviewer
signing off "no lock, no starvation, within the limits" needs to know:

- **standing** (starvation): each vehicle's longest time standing (below
  :data:`STANDING` m/s, SUMO's own waiting threshold) and where it stood; a car
  standing longer than ``starved_after`` s (default 120 s) is *starved*;
- **locks**: two or more cars that have all stood at least ``lock_after`` s
  (default 10 s), each with its front on the path ahead of another (within
  :data:`ON_PATH` m of its centre line, at most :data:`LOOK_AHEAD` m ahead), in
  a cycle: nobody can move first. Checked every :data:`LOCK_CHECK` s, so a lock
  is reported within ``lock_after + LOCK_CHECK`` s of its start;
- **speeding**: per vehicle, the steps above its lane's legal speed (SUMO's lane
  speed, internal lanes included) by more than ``over_limit`` m/s (default
  0.5) and the worst excess; braid and SUMO-driven vehicles apart (a SUMO vType
  with speedFactor > 1 speeds by design);
- **unobserved**: a car whose lane is inside a junction's box while that
  junction has a deciding braid car and the car is not in its scene
  (``unobserved``), or is in it without a position on any of its paths
  (``unlocated``).

Monitors cover the whole run, warm-up included. Units: s, m, m/s.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

log = logging.getLogger(__name__)

#: Below this speed (m/s) a vehicle stands (SUMO counts waiting time below it).
STANDING = 0.1
#: A front within this distance (m) of a path's centre line is on it (two half widths).
ON_PATH = 1.8
#: A front is on the path *ahead* of a car when at most this far ahead (m).
LOOK_AHEAD = 30.0
#: How often (s of run time) the lock detector looks.
LOCK_CHECK = 1.0


@dataclass(frozen=True)
class MonitorSettings:
    """Thresholds of the monitors: ``starved_after`` (s standing), ``lock_after``
    (s every car of a lock has stood), ``over_limit`` (m/s above the lane's speed)."""

    starved_after: float = 120.0
    lock_after: float = 10.0
    over_limit: float = 0.5

    def __post_init__(self) -> None:
        for name in ("starved_after", "lock_after", "over_limit"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"monitors: {name} must be a finite number >= 0, got {v!r}")


@dataclass
class MonitorLog:
    """What the monitors found in one run.

    ``stands``: vehicle -> (longest standing s, its start s, lane where it
    stood); ``locks``: one dict per lock (``start``, ``detected``, ``end``
    s; ``unresolved`` when still locked at the run's end, ``vehicles``,
    ``junction``);
    ``speeding``: vehicle -> [steps over the limit, steps seen, worst excess
    m/s, braid or not]; ``unseen``: (time s, vehicle, junction, "unobserved" or
    "unlocated") the first step of each (vehicle, junction, kind).
    """

    settings: MonitorSettings
    dt: float
    stands: dict[str, tuple[float, float, str]] = field(default_factory=dict)
    locks: list[dict] = field(default_factory=list)
    speeding: dict[str, list] = field(default_factory=dict)
    unseen: list[tuple[float, str, str, str]] = field(default_factory=list)


class Monitors:
    """The monitors of one run, fed by the step loop every step.

    ``limit_of(lane)``: a lane's legal speed (m/s)."""

    def __init__(self, dt: float, settings: MonitorSettings, limit_of: Callable[[str], float]):
        self.log = MonitorLog(settings, dt)
        self.s = settings
        self._limit_of = limit_of
        self._limits: dict[str, float] = {}
        self._since: dict[str, tuple[float, str]] = {}  # standing now: since (s), lane
        self._warned: set[str] = set()
        self._open: dict[frozenset, dict] = {}  # locks not yet resolved
        self._next_check = 0.0
        self._seen_unseen: set[tuple[str, str, str]] = set()

    # -- every step ---------------------------------------------------------------

    def step(
        self,
        t: float,
        ids: Sequence[str],
        speed: np.ndarray,
        lanes: Sequence[str],
        braid: np.ndarray,
    ) -> None:
        """One step's states (roster order): ids, speeds (m/s), lanes and which
        vehicles a braid controller drives."""
        self._speeding(ids, speed, lanes, braid)
        self._standing(t, ids, speed, lanes)

    def _speeding(self, ids, speed, lanes, braid) -> None:
        limits = self._limits
        lim = []
        for lane in lanes:
            v = limits.get(lane)
            if v is None:
                v = limits[lane] = self._limit_of(lane) if lane else math.inf
            lim.append(v)
        excess = speed - np.array(lim)
        table = self.log.speeding
        over = self.s.over_limit
        for k, e in enumerate(excess.tolist()):
            row = table.get(ids[k])
            if row is None:
                row = table[ids[k]] = [0, 0, 0.0, bool(braid[k])]
            row[1] += 1
            if e > over:
                row[0] += 1
                if e > row[2]:
                    row[2] = e

    def _standing(self, t, ids, speed, lanes) -> None:
        since = self._since
        now = set()
        for k in np.flatnonzero(speed < STANDING).tolist():
            vid = ids[k]
            now.add(vid)
            if vid not in since:
                since[vid] = (t, lanes[k])
            elif vid not in self._warned and t - since[vid][0] > self.s.starved_after:
                self._warned.add(vid)
                log.warning(
                    "t = %.1f s: %s has stood %.0f s on %s (starved)",
                    t,
                    vid,
                    t - since[vid][0],
                    since[vid][1],
                )
        for vid in [v for v in since if v not in now]:
            self._close_stand(vid, t)

    def _close_stand(self, vid: str, t: float) -> None:
        start, lane = self._since.pop(vid)
        length = t - start
        best = self.log.stands.get(vid)
        if best is None or length > best[0]:
            self.log.stands[vid] = (length, start, lane)

    # -- locks ----------------------------------------------------------------------

    def due_for_locks(self, t: float) -> bool:
        """Whether the lock detector looks at this step (every LOCK_CHECK s and
        only when at least two cars have stood ``lock_after`` s)."""
        if t < self._next_check - 1e-9:
            return False
        self._next_check = t + LOCK_CHECK
        old = t - self.s.lock_after
        return sum(1 for s0, _ in self._since.values() if s0 <= old + 1e-9) >= 2 or bool(self._open)

    def locks(
        self,
        t: float,
        ids: Sequence[str],
        pos: np.ndarray,
        movements: Sequence,
        s: np.ndarray,
    ) -> None:
        """Look for locks among the cars that have stood ``lock_after`` s:
        ``pos`` their fronts (m), ``movements`` each car's movement now (None:
        none) and ``s`` its arc length on it (m)."""
        old = t - self.s.lock_after
        long = [
            k
            for k, vid in enumerate(ids)
            if vid in self._since
            and self._since[vid][0] <= old + 1e-9
            and movements[k] is not None
            and math.isfinite(s[k])
        ]
        waits = {
            k: [j for j in long if j != k and _on_path_ahead(movements[k], s[k], pos[j])]
            for k in long
        }
        found = {frozenset(ids[k] for k in c): c for c in _cycles(waits)}
        for key in [key for key in self._open if key not in found]:
            self._open.pop(key)["end"] = t
        for key, cyc in found.items():
            if key in self._open:
                continue
            start = max(self._since[ids[k]][0] for k in cyc)
            lock = {
                "start": start,
                "detected": t,
                "end": None,
                "vehicles": sorted(key),
                "junction": getattr(movements[cyc[0]], "junction", ""),
            }
            self._open[key] = lock
            self.log.locks.append(lock)
            log.warning(
                "t = %.1f s: lock at junction %s since %.1f s: %s each stand with the front "
                "on another's path",
                t,
                lock["junction"],
                start,
                ", ".join(lock["vehicles"]),
            )

    # -- unobserved cars ------------------------------------------------------------

    def unseen(self, t: float, vid: str, junction: str, kind: str) -> None:
        """A car in ``junction``'s box that its scene does not see (``kind``:
        "unobserved") or sees without a place on its paths ("unlocated")."""
        key = (vid, junction, kind)
        if key in self._seen_unseen:
            return
        self._seen_unseen.add(key)
        self.log.unseen.append((t, vid, junction, kind))
        log.warning("t = %.1f s: %s is in junction %s's box but %s there", t, vid, junction, kind)

    def finish(self, t: float) -> MonitorLog:
        """Close what is still open at the run's end (s) and return the log."""
        for vid in list(self._since):
            self._close_stand(vid, t)
        for lock in self._open.values():
            lock["end"], lock["unresolved"] = t, True
        self._open.clear()
        return self.log


def _on_path_ahead(m, s: float, front: np.ndarray) -> bool:
    """Whether point ``front`` lies on movement ``m``'s path ahead of arc length
    ``s`` (within ON_PATH m of the centre line, at most LOOK_AHEAD m ahead)."""
    if not np.all(np.isfinite(front)):
        return False
    along = float(m.polyline.project(front))
    if not (s < along <= s + LOOK_AHEAD):
        return False
    return float(np.hypot(*(m.polyline.point_at(along) - front))) <= ON_PATH


def _cycles(waits: dict[int, list[int]]) -> list[list[int]]:
    """The cycles of a small waits-for graph, each once (as the list of its nodes
    from its smallest)."""
    out: list[list[int]] = []
    seen: set[frozenset] = set()

    def walk(start: int, k: int, path: list[int]) -> None:
        for j in waits.get(k, ()):
            if j == start:
                key = frozenset(path)
                if key not in seen:
                    seen.add(key)
                    out.append(list(path))
            elif j > start and j not in path:
                walk(start, j, [*path, j])

    for k in sorted(waits):
        walk(k, k, [k])
    return out


def _edge_of(lane: str) -> str:
    """A lane's edge; a junction's internal lanes (``:<junction>_<link>_<lane>``)
    all count as its box, ``:<junction>``."""
    if lane.startswith(":"):
        return ":" + lane[1:].rsplit("_", 2)[0]
    return lane.rsplit("_", 1)[0] if lane else ""


def monitor_measures(mon: MonitorLog | None, per_edge: bool = True) -> dict:
    """The monitors' figures as a run's measures (flat names; none when the run
    kept no monitors); ``per_edge``: also each edge's longest stand
    (``stand_max_s.<edge>``: one junction's approaches; a network has too many
    edges for columns)."""
    if mon is None:
        return {}
    st = mon.settings
    longest = [x[0] for x in mon.stands.values()]
    by_edge: dict[str, float] = {}
    for length, _, lane in mon.stands.values():
        edge = _edge_of(lane)
        by_edge[edge] = max(by_edge.get(edge, 0.0), length)
    out: dict = {
        "stand_max_s": max(longest) if longest else 0.0,
        "starved_vehicles": sum(x > st.starved_after for x in longest),
        "locks": len(mon.locks),
        "lock_time_s": sum(lk["end"] - lk["start"] for lk in mon.locks),
        "lock_report_delay_max_s": max(
            (lk["detected"] - lk["start"] for lk in mon.locks), default=0.0
        ),
        "unobserved": sum(1 for u in mon.unseen if u[3] == "unobserved"),
        "unlocated": sum(1 for u in mon.unseen if u[3] == "unlocated"),
    }
    out["starved"] = out["starved_vehicles"] > 0
    for edge, x in sorted(by_edge.items()) if per_edge else ():
        if edge:
            out[f"stand_max_s.{edge}"] = x
    for who, braid in (("braid", True), ("sumo", False)):
        rows = [r for r in mon.speeding.values() if r[3] is braid]
        steps = sum(r[1] for r in rows)
        over = sum(r[0] for r in rows)
        out[f"speeding_share_{who}"] = over / steps if steps else 0.0
        out[f"speeding_time_{who}_s"] = over * mon.dt
        out[f"speeding_vehicles_{who}"] = sum(1 for r in rows if r[0])
        out[f"speeding_worst_{who}_mps"] = max((r[2] for r in rows), default=0.0)
    return out
