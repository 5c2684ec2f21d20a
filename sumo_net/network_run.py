"""The co-simulation loop on a network of junctions.

As on one junction (:mod:`sumo_net.runtime`), SUMO steps the vehicles and every
braid vehicle's controller sets its speed, but each junction has its own scene:
the vehicles whose current movement crosses it (on its approach, in its box or
on its exit lane) and, seen but not deciding there, those that have left it and
are still on its exit lane while they approach the next one, and every other car
on its lanes or within its reach (no movement there: s NaN). A braid vehicle
decides at the junction it is approaching, from that junction's scene alone
(decisions at different junctions are independent, so a decision's cost does
not grow with the network), and is handed to SUMO's own driver (car-following,
signals, right of way at junctions nobody controls) wherever its lane belongs
to no movement of a controlled junction, and once its front is past the box of
a junction with no controlled junction next on its road (the junction it left
still sees it).

What a run logs per junction (:class:`NetworkLog`): each vehicle's time from
reaching a junction's approach until its rear has left the box, the vehicles
queued on the approaches at every step, the distance driven and SUMO's
teleports.

Clock and units as in :mod:`sumo_net.runtime`: run time t = sim time - step
length; s, m, m/s.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pandas as pd

from braid_controller.crosswalks import Crosswalks
from braid_controller.observation import Scene

from .fleet import Fleet, LiveVehicle, Roster
from .junction import Movement, arc_lengths
from .network import Network
from .recorder import Recorder
from .result import RunResult
from .runtime import RunConfig, StepLoop, crosswalks_of
from .session import STRATEGIC_LANE_CHANGES, SumoSession
from .specs import ControllerFactory, SumoNative

#: A vehicle slower than this (m/s) before a junction is queued there.
QUEUE_SPEED = 0.1
#: Columns of :attr:`NetworkLog.crossings`.
CROSSING_COLUMNS = (
    "vehicle",
    "junction",
    "from_edge",
    "to_edge",
    "turn",
    "reached",
    "s_reached",
    "cleared",
    "metres",
    "free_speed",
)


@dataclass
class NetworkLog:
    """What a network run logged beside the trajectories.

    ``crossings``: per vehicle and junction crossed, when it was first seen on
    the junction's movement (``reached``, s of run time, at arc length
    ``s_reached`` m), when its rear left the box (``cleared``), the metres in
    between and its free speed (m/s: the lane's limit times its speed factor).
    ``queued[j]``: vehicles queued on junction j's approaches at each step of
    ``times``; ``distance``: metres driven by all vehicles in each step.
    """

    junctions: tuple[str, ...]
    crossings: list[tuple] = field(default_factory=list)
    times: array = field(default_factory=lambda: array("d"))
    queued: dict[str, array] = field(default_factory=dict)
    distance: array = field(default_factory=lambda: array("d"))
    #: (run time s, vehicle) of every teleport SUMO started (a stuck vehicle
    #: jumps ahead on its route: a jam the run did not resolve)
    teleports: list[tuple[float, str]] = field(default_factory=list)

    def crossing_table(self) -> pd.DataFrame:
        df = pd.DataFrame(self.crossings, columns=list(CROSSING_COLUMNS))
        df["delay"] = (df.cleared - df.reached - df.metres / df.free_speed).clip(lower=0.0)
        return df


def run_network(
    network: Network,
    config: RunConfig | None = None,
    *,
    controller_factory: ControllerFactory | None = None,
) -> RunResult:
    """Run one co-simulation on ``network`` with the vehicles its route files
    (``config.options``) insert; ``controller_factory(id, type id, desired
    speed)`` gives each its controller (None or SumoNative: SUMO drives it).
    The run ends when every vehicle has arrived, at ``config.end_time`` or at
    ``config.time_limit`` (a timeout)."""
    cfg = config or RunConfig()
    if not (cfg.time_limit > 0):
        raise ValueError(f"time_limit must be > 0 s, got {cfg.time_limit}")
    fleet = NetworkFleet(network, controller_factory)
    dt = float(cfg.options.step_length)
    loop = _NetworkLoop(network, dt, Recorder(cfg.record_trajectories, cfg.spool))
    inputs = {
        "net": str(network.net_path),
        "junctions": list(network.junction_ids),
        "seed": cfg.options.seed,
        "step_length": dt,
        "time_limit": cfg.time_limit,
    }
    return loop.simulate(network.net_path, fleet, cfg, inputs, network=loop.log)


class _States(NamedTuple):
    """One step's vehicle states (roster order): positions (n, 2) m, headings
    rad, speeds m/s, lane ids, lane positions m, and the run time t (s)."""

    pos: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    lanes: list[str]
    lane_pos: list[float]
    t: float


class NetworkFleet(Fleet):
    """The fleet of a network run: every vehicle gets the legs of its route
    (:meth:`Network.legs`) and its free speed."""

    def __init__(self, network: Network, factory: ControllerFactory | None) -> None:
        super().__init__(network.junctions[0], [], factory)
        self.network = network
        self.speed_factor: dict[str, float] = {}
        self.max_speed: dict[str, float] = {}

    def attached(self, session: SumoSession, x: LiveVehicle) -> None:
        vid = x.id
        if x.controller is not None and not isinstance(x.controller, SumoNative):
            # a network's routes may need lane changes between junctions
            session.drive_exactly(vid, x.command, STRATEGIC_LANE_CHANGES)
        x.legs = self.network.legs(session.route(vid))
        x.movement = x.legs[0] if x.legs else None
        self.movement_of[vid] = x.movement.id if x.movement else ""
        self.speed_factor[vid] = session.speed_factor(vid)
        self.max_speed[vid] = x.vtype.max_speed

    def free_speed(self, vid: str, m: Movement) -> float:
        """A vehicle's desired speed (m/s) on movement ``m``'s approach: the
        lane's limit times its speed factor, at most its type's maximum."""
        return min(m.speed_limit * self.speed_factor.get(vid, 1.0), self.max_speed.get(vid, 1e9))

    def _movement_on(self, route: tuple[str, ...]) -> Movement | None:
        legs = self.network.legs(route)
        return legs[0] if legs else None

    def _refuse_signal(self, vid, controller) -> None:
        pass  # signalized junctions of a network are SUMO's (see load_network)


class _NetworkLoop(StepLoop):
    """The step loop of one network run and what it accumulates."""

    def __init__(self, network: Network, dt: float, recorder: Recorder) -> None:
        super().__init__(dt, recorder)
        self.network = network
        self.log = NetworkLog(network.junction_ids)
        self.log.teleports = self.teleports  # the step loop records them (every step)
        for j in network.junction_ids:
            self.log.queued[j] = array("H")
        # vehicle id -> {leg index: (reached s, s at that time)} until its rear clears
        self._pending: dict[str, dict[int, tuple[float, float]]] = {}
        self._crosswalks: dict[str, Crosswalks] = {}

    def roster_changed(self, roster: Roster) -> None:
        self._driven = {d.k: d for d in roster.driven}
        for vid in list(self._pending):
            if vid not in self.fleet.live:
                del self._pending[vid]

    def idle(self, t: float) -> None:
        self._log_empty(t)

    def step_once(self, ses: SumoSession, roster: Roster, codes: np.ndarray, t: float) -> float:
        return self._step(ses, roster, codes, t)

    def _log_empty(self, t: float) -> None:
        self.log.times.append(t)
        self.log.distance.append(0.0)
        for q in self.log.queued.values():
            q.append(0)

    # -- where each vehicle is ------------------------------------------------------

    def _locate(self, x: LiveVehicle, lane: str) -> tuple[int, Movement | None]:
        """The vehicle's current leg (index) and its movement now (None: its
        lane is on no movement of its legs, SUMO drives it). Advances to the
        next leg on reaching its approach, and follows a lane change on an
        approach to the movement of the new lane."""
        legs = x.legs
        if not legs:
            return 0, None
        i = x.leg
        edge = lane.rsplit("_", 1)[0]
        if i + 1 < len(legs):
            nxt = legs[i + 1]
            if lane in nxt.lane_scale or edge == nxt.from_edge or edge in nxt.lead_edges:
                i = x.leg = i + 1
        m = legs[i]
        if lane in m.lane_scale:
            return i, m
        if edge in m.lead_edges:  # another lane of its lead-in: projected on the path
            return i, m
        if edge == m.from_edge:  # another lane of the approach
            alt = self.network.movement_on_lane(lane, m.to_edge)
            if alt is not None:
                x.legs = (*legs[:i], alt, *legs[i + 1 :])
                return i, alt
            return i, m  # a lane without the turn: projected on the movement
        if lane.startswith(f":{m.junction}_"):
            return i, m  # an internal lane of the junction not on its path
        return i, None

    def _step(self, ses: SumoSession, roster: Roster, codes: np.ndarray, t: float) -> float:
        st = _States(*ses.read_states(roster.ids), t)
        off = [k for k, lane in enumerate(st.lanes) if not lane]
        if off:  # teleporting: off the road, SUMO reports no valid position or speed
            pos, speed = st.pos.copy(), st.speed.copy()
            pos[off] = np.nan
            speed[off] = 0.0
            st = _States(pos, st.heading, speed, st.lanes, st.lane_pos, t)
        self.heading, self.speed = st.heading, st.speed
        current, members = self._members(roster, st.lanes, st.pos)
        s = np.array(arc_lengths(current, st.lanes, st.lane_pos, st.pos))
        self.watch(t, roster, pos=st.pos, speed=st.speed, lanes=st.lanes, current=current, s=s)
        self._in_box: dict[str, list[int]] = {}
        for k, lane in enumerate(st.lanes):
            if lane.startswith(":"):  # ":<junction>_<link>_<lane>"
                node = lane[1:].rsplit("_", 2)[0]
                self._in_box.setdefault(self.network.unit_of.get(node, node), []).append(k)
        executing = np.zeros(roster.n, dtype=bool)
        driving = list(current)  # the movement a braid car is driven on (None: SUMO's)
        for k, m in enumerate(current):
            if m is not None:
                executing[k] = s[k] >= m.entry_s
                if s[k] >= m.exit_s:
                    # past its last controlled junction on this road: SUMO's driver
                    # takes it to the next one (signals and right of way included);
                    # the junction it left still sees it
                    driving[k] = None
        if driving != current:
            members = {
                j: [(k, m, here and driving[k] is not None) for k, m, here in mine]
                for j, mine in members.items()
            }
        self._collisions(ses, roster, st, current, s)
        self._log_queues(members, st.speed, s, t)
        spent = 0.0
        for jid, mine in members.items():
            spent += self._junction(ses, roster, jid, mine, st)
        self._handover(ses, roster, driving, st.speed)
        self.recorder.record(
            t,
            codes,
            [x.command for x in roster.vehicles],
            pos=st.pos,
            heading=st.heading,
            speed=st.speed,
            s=s,
            zone=executing.view(np.int8),
        )
        return spent

    def _members(self, roster: Roster, lanes: list[str], pos: np.ndarray) -> tuple[list, dict]:
        """Every vehicle's current movement (None: on none) and each junction's
        members: (roster index, its movement there or None, whether it is
        current). A junction sees every car on its lanes or within its reach,
        those without a movement there as a single junction sees other roads'
        traffic (their bodies still bound the following speed)."""
        current: list[Movement | None] = [None] * roster.n
        members: dict[str, list[tuple[int, Movement, bool]]] = {}
        near = self.network.junctions_on_lane
        for k, x in enumerate(roster.vehicles):
            before = x.leg
            i, m = self._locate(x, lanes[k])
            seen: tuple[str, ...] = ()
            if m is not None:
                current[k] = m
                members.setdefault(m.junction, []).append((k, m, True))
                seen = (m.junction,)
                if i > 0:
                    prev = x.legs[i - 1]
                    if lanes[k] in prev.lane_scale:  # still on the exit lane it left by
                        members.setdefault(prev.junction, []).append((k, prev, False))
                        seen += (prev.junction,)
                if i != before:
                    reset = getattr(x.controller, "new_junction", None)
                    if callable(reset):
                        reset(self.fleet.free_speed(x.id, m))
            for jid in near(lanes[k]):
                if jid not in seen:  # on a junction's lanes without a movement there
                    members.setdefault(jid, []).append((k, None, False))
        for j, inside in zip(self.network.junctions, self.network.near_junctions(pos), strict=True):
            if not len(inside):
                continue
            mine = members.setdefault(j.id, [])
            have = {k for k, _, _ in mine}
            mine += [(k, None, False) for k in inside.tolist() if k not in have]
            if not mine:
                del members[j.id]
        return current, members

    def _log_queues(self, members: dict, speed: np.ndarray, s: np.ndarray, t: float) -> None:
        """The step's distance driven and the vehicles queued before each junction."""
        self.log.times.append(t)
        self.log.distance.append(float(speed.sum()) * self.dt)
        for jid, q in self.log.queued.items():
            n = 0
            for k, m, here in members.get(jid, ()):
                n += here and speed[k] < QUEUE_SPEED and s[k] < m.entry_s
            q.append(n)

    def _handover(self, ses, roster: Roster, current: list, speed: np.ndarray) -> None:
        """SUMO drives a braid vehicle where it is on no controlled movement; it
        is taken over again on the next one's approach."""
        for k, x in enumerate(roster.vehicles):
            d = self._driven.get(k)
            if d is None:
                x.command = float(speed[k])
                continue
            if current[k] is None and not x.native_now:
                x.native_now = True
                # SUMO's driver as it drives its own cars: its vType's maximum and
                # speed factor on every lane (a cap at the last approach's desired
                # speed held it below that on faster roads)
                ses.drive_natively(x.id, x.vtype.max_speed, hand_back=True)
            elif current[k] is not None and x.native_now:
                x.native_now = False
                reset = getattr(d.controller, "new_junction", None)
                if callable(reset):  # what it knew before SUMO drove it is stale
                    reset(self.fleet.free_speed(x.id, current[k]))
                x.command = min(float(speed[k]), d.limit)
                ses.drive_exactly(
                    x.id, x.command, STRATEGIC_LANE_CHANGES, max_speed=x.vtype.max_speed
                )
            if x.native_now:
                x.command = float(speed[k])

    def _junction(self, ses, roster: Roster, jid: str, mine: list, st: _States) -> float:
        """Build junction ``jid``'s scene from its members, log their crossings
        and ask its deciding braid vehicles for their speeds; returns the time
        spent in ``decide``."""
        idx = [k for k, _, _ in mine]
        movs = [m for _, m, _ in mine]
        lanes = [st.lanes[k] for k in idx]
        # no movement here (its route turns back, or it only passes by): s is NaN,
        # as for a single junction's traffic on other roads
        s_j = np.array(arc_lengths(movs, lanes, [st.lane_pos[k] for k in idx], None))
        for local, m in enumerate(movs):
            if m is not None and math.isnan(s_j[local]):  # off its path: nearest point
                s_j[local] = float(m.polyline.project(st.pos[idx[local]]))
        t = st.t
        self._log_crossings(roster, mine, s_j, t)
        deciding = [
            (local, k, m)
            for local, (k, m, here) in enumerate(mine)
            if here and k in self._driven and not roster.vehicles[k].native_now
        ]
        if not deciding:
            return 0.0
        self._unseen(roster, jid, mine, t)
        executing = s_j >= np.array([m.entry_s if m is not None else math.inf for m in movs])
        true_mv = np.array([m.index if m is not None else -1 for m in movs])
        ids = tuple(roster.ids[k] for k in idx)
        scene = Scene(
            time=t,
            ids=ids,
            position=st.pos[idx],
            heading=st.heading[idx],
            speed=st.speed[idx],
            s=s_j,
            zone=executing.view(np.int8),
            approach=tuple(m.from_lane if m is not None else "" for m in movs),
            known_movement=np.where(executing, true_mv, -1),
            movements=self.network.by_id[jid].movement_tuple,
            step_length=self.dt,
            # a car's waiting counts at the junction it is on its way to
            waited=np.where([here for _, _, here in mine], self.waits(ids), 0.0),
            people=self.people_of(self._walks(jid)),
        )
        jobs = [(local, self._driven[k], m.index) for local, k, m in deciding]
        return self.decide_all(ses, roster, scene, jobs, true_mv)

    def _walks(self, jid: str) -> Crosswalks:
        """Junction ``jid``'s crossings as its drivers know them (one per run)."""
        got = self._crosswalks.get(jid)
        if got is None:
            got = self._crosswalks[jid] = crosswalks_of(self.network.by_id[jid])
        return got

    def _unseen(self, roster: Roster, jid: str, mine: list, t: float) -> None:
        """Cars in junction ``jid``'s box that its scene misses or cannot place."""
        inside = self._in_box.get(jid)
        if not inside:
            return
        movement_of = {k: m for k, m, _ in mine}
        for k in inside:
            if k not in movement_of:
                self.monitors.unseen(t, roster.ids[k], jid, "unobserved")
            elif movement_of[k] is None:
                self.monitors.unseen(t, roster.ids[k], jid, "unlocated")

    def _log_crossings(self, roster: Roster, mine, s_j: np.ndarray, t: float) -> None:
        """First sight of a vehicle on a junction's movement, and the step its
        rear leaves the box."""
        for local, (k, m, _) in enumerate(mine):
            x = roster.vehicles[k]
            pending = self._pending.setdefault(x.id, {})
            leg = x.legs.index(m) if m in x.legs else -1
            if leg < 0:
                continue
            sk = float(s_j[local])
            start = pending.get(leg)
            if start is None:
                if sk < m.exit_s:  # reached before it crossed: a crossing to time
                    pending[leg] = start = (t, sk)
                else:
                    continue
            if start[0] >= 0 and sk >= m.exit_s + x.vtype.length:
                self.log.crossings.append(
                    (
                        x.id,
                        m.junction,
                        m.from_edge,
                        m.to_edge,
                        m.turn,
                        start[0],
                        start[1],
                        t,
                        m.exit_s + x.vtype.length - start[1],
                        self.fleet.free_speed(x.id, m),
                    )
                )
                pending[leg] = (-1.0, 0.0)  # logged

    # -- collisions and faults --------------------------------------------------------

    def _collisions(self, ses, roster: Roster, st: _States, current: list, s) -> None:
        """The footprint test's and SUMO's collisions of the step."""
        ids = roster.ids
        ii, jj = roster.overlaps(st.pos, st.heading)
        if len(ii):  # not across levels: roads that cross without a node
            meet = self.network.may_meet
            pairs = zip(ii.tolist(), jj.tolist(), strict=True)
            keep = [meet(st.lanes[i], st.lanes[j]) for i, j in pairs]
            ii, jj = ii[keep], jj[keep]
        sumo_now = self.watch_people(ses, roster, st.t, (st.pos, st.heading, st.speed))
        if not len(ii) and not sumo_now:
            return
        kind = self.collision_kind(roster, st.lanes, current, s, st.t)
        if len(ii):
            self.collisions.add_overlaps(ii, jj, ids, st.pos, st.t, kind)
        if sumo_now:
            self.collisions.add_sumo(sumo_now, ids, st.pos, st.t, kind)
