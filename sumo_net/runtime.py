"""The co-simulation loop: SUMO steps the vehicles, each vehicle's controller
decides its speed.

Each step (after SUMO's step): the :class:`~sumo_net.fleet.Fleet` attaches
controllers to departed vehicles (from their :class:`VehicleSpec`, else from
``controller_factory``) and detaches arrived ones; all states are read from
subscriptions into arrays; the footprint test counts collisions; every
controller is asked for its speed (a controller decides itself how often it
thinks, e.g. ``BraidConfig.decision_period``), and speeds are applied with speed
mode 32 (SUMO's right of way and limits off) before the next step. A vehicle
under :class:`SumoNative` keeps SUMO's own driver model (speed mode 31). Every
call into SUMO goes through :class:`~sumo_net.session.SumoSession`.

Clock: run time ``t = sim_time - step_length``, so a vehicle departing at 0 is
first observed at t = 0 (SUMO reports an inserted vehicle one step after its
depart time, at its depart position and speed).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from braid_controller.crosswalks import CrossingMap, Crosswalks, People
from braid_controller.observation import Observation, Scene
from braid_controller.thresholds import STANDING_SPEED

from .collisions import Collision, CollisionLog
from .fleet import Driven, Fleet, LiveVehicle, Roster
from .junction import Junction, arc_lengths
from .monitors import Monitors, MonitorSettings
from .people import PeopleWatch
from .recorder import Recorder
from .result import RunResult
from .session import SessionOptions, SumoSession
from .specs import ControllerFactory, SumoNative, VehicleSpec, VehicleType

#: progress(run time s, vehicles in the network, vehicles arrived)
Progress = Callable[[float, int, int], None]


@dataclass
class RunConfig:
    """Loop settings: ``time_limit`` (s of run time: a run with vehicles left
    then is a timeout), ``end_time`` (s: a scheduled end, e.g. the end of a
    measurement window; vehicles still in then are no timeout), whether to record
    trajectories, the SUMO ``options``, and ``progress``, called about every
    ``progress_every`` s of wall time."""

    time_limit: float = 60.0
    record_trajectories: bool = True
    options: SessionOptions = field(default_factory=SessionOptions)
    end_time: float | None = None
    progress: Progress | None = None
    progress_every: float = 2.0
    #: stream the trajectory table to this file in chunks instead of keeping it
    #: in memory (RunResult.trajectory_file; long runs)
    spool: Path | None = None
    #: thresholds of the monitors every run keeps (RunResult.monitors)
    monitors: MonitorSettings = field(default_factory=MonitorSettings)


def run(
    junction: Junction,
    vehicles: Sequence[VehicleSpec],
    config: RunConfig | None = None,
    *,
    controller_factory: ControllerFactory | None = None,
) -> RunResult:
    """Run one co-simulation on ``junction``'s network and return its result.

    ``vehicles`` are inserted at their depart times; vehicles SUMO inserts on its
    own (``extra_args`` route files) get ``controller_factory(id, type_id)`` or, if
    that returns None, stay SUMO-driven. The run ends when every vehicle has
    arrived, or at ``config.time_limit`` (a timeout).
    """
    cfg = config or RunConfig()
    if not (cfg.time_limit > 0):
        raise ValueError(f"time_limit must be > 0 s, got {cfg.time_limit}")
    fleet = Fleet(junction, vehicles, controller_factory)
    loop = _Loop(
        junction, float(cfg.options.step_length), Recorder(cfg.record_trajectories, cfg.spool)
    )
    return loop.simulate(junction.net_path, fleet, cfg, _inputs(junction, cfg, fleet))


def _inputs(junction: Junction, cfg: RunConfig, fleet: Fleet) -> dict:
    """What the run was asked to do, as plain data (kept with the result)."""
    return {
        "net": str(junction.net_path),
        "junction": junction.id,
        "seed": cfg.options.seed,
        "step_length": float(cfg.options.step_length),
        "time_limit": cfg.time_limit,
        "vehicles": [
            {
                "id": v.id,
                "movement": m.id,
                "depart_pos": v.depart_pos,
                "depart_speed": v.depart_speed,
                "depart": v.depart,
                "controller": getattr(v.controller, "name", type(v.controller).__name__),
            }
            for v, m in fleet.specs.values()
        ],
    }


class StepLoop:
    """The step loop of a run, shared by one junction's (:class:`_Loop`) and a
    network's (:mod:`sumo_net.network_run`): SUMO's step, the fleet's update,
    the work of the step (:meth:`step_once`, which builds the step's scenes and
    uses the one decide step :meth:`decide_all` and the one collision
    classifier :meth:`collision_kind`), timings, progress and the end. What it
    accumulates: collisions, faults, the recorder."""

    def __init__(self, dt: float, recorder: Recorder) -> None:
        self.dt = dt
        self.recorder = recorder
        self.collisions = CollisionLog()
        self.faults: list[dict] = []
        #: (run time s, vehicle) of every teleport SUMO started (RunResult.teleports)
        self.teleports: list[tuple[float, str]] = []
        # the step's headings (rad) and speeds (m/s) in roster order (step_once sets them)
        self.heading = self.speed = np.zeros(0)
        self.braid = np.zeros(0, dtype=bool)  # which roster vehicles braid controllers drive
        #: vehicle id -> s it has stood (below STANDING_SPEED) at the head of its
        #: approach lane's queue, added up (Scene.waited)
        self.waited: dict[str, float] = {}
        self.people = PeopleWatch(dt)

    def step_once(self, ses: SumoSession, roster: Roster, codes: np.ndarray, t: float) -> float:
        """The step's work with vehicles in; returns the time spent in decide."""
        raise NotImplementedError

    def roster_changed(self, roster: Roster) -> None:
        """A vehicle departed or arrived (a hook: nothing here)."""

    def idle(self, t: float) -> None:
        """A step with no vehicle in the network (a hook: nothing here)."""

    def simulate(
        self, net_path: Path, fleet: Fleet, cfg: RunConfig, inputs: dict, **extra: object
    ) -> RunResult:
        """Open SUMO on ``net_path``, insert the fleet's specs, step to the end
        (:meth:`run`), close SUMO and return the run's result (``inputs``: what
        it was asked to do; ``extra``: further RunResult fields)."""
        wall0 = time.perf_counter()
        with SumoSession(net_path, cfg.options) as ses:
            self.monitors = Monitors(self.dt, cfg.monitors, ses.lane_max_speed)
            fleet.insert(ses)
            t, timeout = self.run(ses, fleet, cfg)
            unfinished, waiting = ses.unfinished()
        return RunResult(
            trajectories=self.recorder.table(),
            depart_time=fleet.depart_time,
            arrival_time=fleet.arrival_time,
            collisions=self.collisions.ours,
            sumo_collisions=self.collisions.sumo,
            timeout=timeout,
            faults=self.faults,
            inputs=inputs,
            end_time=t,
            wall_time=time.perf_counter() - wall0,
            timing=self.recorder.timing(),
            movement_of=fleet.movement_of,
            unfinished=unfinished,
            waiting=waiting,
            teleports=self.teleports,
            trajectory_file=cfg.spool if self.recorder.spool is not None else None,
            monitors=self.monitors.finish(t),
            people=self.people.log if self.people.log.seen else None,
            **extra,
        )

    def watch(
        self,
        t: float,
        roster: Roster,
        *,
        pos: np.ndarray,
        speed: np.ndarray,
        lanes: Sequence[str],
        current: Sequence,
        s: np.ndarray,
    ) -> None:
        """The monitors' share of the step, from the states it has read (roster
        order): fronts (m), speeds (m/s), lanes, each vehicle's movement now
        (None: none) and its arc length on it (m)."""
        mon = self.monitors
        mon.step(t, roster.ids, speed, lanes, self.braid)
        if mon.due_for_locks(t):
            mon.locks(t, roster.ids, pos, current, s)
        self._count_waits(roster.ids, speed, current, s)

    def _count_waits(self, ids: Sequence[str], speed: np.ndarray, current: Sequence, s) -> None:
        """Add the step to the waiting time of every car standing at the head of
        its approach lane's queue (no car ahead of it before the box); forget it
        once the car is in the box, behind another or on no path."""
        heads: dict[str, int] = {}
        for k, m in enumerate(current):
            if m is not None and s[k] < m.entry_s:
                h = heads.get(m.from_lane)
                if h is None or s[k] > s[h]:
                    heads[m.from_lane] = k
        waited = self.waited
        for k, m in enumerate(current):
            if m is None or heads.get(m.from_lane) != k:
                waited.pop(ids[k], None)
            elif speed[k] < STANDING_SPEED:
                waited[ids[k]] = waited.get(ids[k], 0.0) + self.dt

    def watch_people(
        self, ses: SumoSession, roster: Roster, t: float, states: tuple
    ) -> list[tuple[str, str]]:
        """The people's share of the step: read them, look for vehicles
        touching them (``states``: the vehicles' fronts, headings, speeds in
        roster order); returns SUMO's collision records between vehicles
        (those with a person are logged with the people)."""
        people = ses.read_people()
        pos, heading, speed = states
        if people[0] or self.people.ids:
            vehicles = (roster.ids, pos, heading, speed, roster.length, roster.width)
            self.people.step(t, people, vehicles)
        records = ses.collisions()
        return self.people.sumo_records(t, records) if records and self.people.log.seen else records

    def people_of(self, walks: Crosswalks) -> People | None:
        """The step's people as a scene shows them (None: nobody)."""
        w = self.people
        if not w.ids:
            return None
        return People(w.position, w.velocity, walks)

    def waits(self, ids: Sequence[str]) -> np.ndarray:
        """The waiting times (s) of vehicles ``ids`` (see :attr:`waited`)."""
        return np.array([self.waited.get(v, 0.0) for v in ids])

    def decide_all(
        self,
        ses: SumoSession,
        roster: Roster,
        scene: Scene,
        deciding: Sequence[tuple[int, Driven, int]],
        true_movement: np.ndarray,
    ) -> float:
        """Ask every deciding vehicle for its speed in one ``scene`` and set it
        in SUMO (a command outside [0, limit] is a fault; the last one is held).
        ``deciding``: (index in the scene, the vehicle, its movement's index
        there); ``true_movement``: every scene vehicle's movement index, shown to
        controllers that see the true paths. Returns the time spent in
        ``decide`` (s). The one decide step of both loops."""
        t = scene.time
        spent = 0.0
        clock = time.perf_counter
        heading, speed = self.heading, self.speed
        for local, d, movement_index in deciding:
            x = d.vehicle
            obs = Observation(
                scene=scene,
                ego=local,
                own_movement=movement_index,
                true_movement=true_movement if d.sees_true_paths else None,
                ahead=roster.ahead(ses, d.k, heading, speed) if d.senses_leader else None,
            )
            c0 = clock()
            u = d.controller.decide(obs)
            spent += clock() - c0
            if type(u) is not float or not (0.0 <= u <= d.limit):
                u = checked_command(self.faults, x, u, d.limit, t)
            if u != x.command:  # SUMO keeps a set speed until it is changed
                x.command = u
                ses.set_speed(x.id, u)
        return spent

    def collision_kind(
        self, roster: Roster, lanes: Sequence[str], current: Sequence, s: np.ndarray, t: float
    ) -> Callable[[int, int], str]:
        """Classifier of a colliding pair (roster indices) by where it happened:
        at insertion (one of them entered the network this step), rear-end (one
        behind the other on one lane outside the boxes, or both before one
        junction on one approach lane, or both past it on one exit), else in a
        junction. ``current``: each vehicle's movement now (None: none); ``s``:
        its arc length on it (m)."""
        depart = self.fleet.depart_time

        def kind(i: int, j: int) -> str:
            a, b = roster.vehicles[i], roster.vehicles[j]
            if depart.get(a.id) == t or depart.get(b.id) == t:
                return "insertion"
            if lanes[i] == lanes[j] and lanes[i] and not lanes[i].startswith(":"):
                return "rear_end"
            ma, mb = current[i], current[j]
            if ma is not None and mb is not None and ma.junction == mb.junction:
                if s[i] < ma.entry_s and s[j] < mb.entry_s and ma.from_lane == mb.from_lane:
                    return "rear_end"
                if s[i] >= ma.exit_s and s[j] >= mb.exit_s and ma.to_edge == mb.to_edge:
                    return "rear_end"
            return "junction"

        return kind

    def run(self, ses: SumoSession, fleet: Fleet, cfg: RunConfig) -> tuple[float, bool]:
        """Step until every vehicle has arrived, ``cfg.end_time`` or
        ``cfg.time_limit`` (s); returns the last run time (s) and whether it
        timed out."""
        clock = time.perf_counter
        roster: Roster | None = None
        codes = np.zeros(0, dtype=np.int32)
        step, t = 0, 0.0
        self.fleet = fleet
        end = min(cfg.time_limit, cfg.end_time) if cfg.end_time is not None else cfg.time_limit
        next_report = clock() + cfg.progress_every
        while True:
            c0 = clock()
            ses.step()
            c1 = clock()
            step += 1
            t = round((step - 1) * self.dt, 9)  # = sim time - step length (begin is 0)
            self.teleports += [(t, v) for v in ses.teleported()]
            new = fleet.update(ses, t)
            if new is not roster:
                roster, codes = new, self.recorder.codes(new.ids)
                self.braid = np.zeros(roster.n, dtype=bool)
                self.braid[[d.k for d in roster.driven]] = True
                self.roster_changed(roster)
            if roster.n:
                decide_time = self.step_once(ses, roster, codes, t)
            else:
                decide_time = 0.0
                # people walk while no vehicle is in: their counts and waits go on
                self.watch_people(ses, roster, t, (np.zeros((0, 2)), np.zeros(0), np.zeros(0)))
                self.idle(t)
            c2 = clock()
            self.recorder.time_step(c1 - c0, c2 - c1 - decide_time)
            if cfg.progress is not None and c2 >= next_report:
                cfg.progress(t, roster.n, len(fleet.arrival_time))
                next_report = c2 + cfg.progress_every
            if fleet.done and ses.expected() == 0:
                return t, False
            if t >= end - 1e-9:
                scheduled = cfg.end_time is not None and cfg.end_time <= cfg.time_limit
                return t, not scheduled and not fleet.done


class _Loop(StepLoop):
    """The step loop of a run on one junction: every vehicle in one scene."""

    def __init__(self, junction: Junction, dt: float, recorder: Recorder) -> None:
        super().__init__(dt, recorder)
        self.movements = junction.movement_tuple
        self.box = f":{junction.id}_"  # the junction's internal lanes
        self.walks = crosswalks_of(junction)

    def _unlocated(self, t: float, lanes: Sequence[str], s: np.ndarray, ids) -> None:
        """Cars in the box with no place on the junction's paths (every car is
        in the one scene, so none is unobserved)."""
        for k, lane in enumerate(lanes):
            if lane.startswith(self.box) and s[k] != s[k]:
                self.monitors.unseen(t, ids[k], self.box[1:-1], "unlocated")

    def step_once(self, ses: SumoSession, roster: Roster, codes: np.ndarray, t: float) -> float:
        return self._step(ses, roster, codes, t)

    def _step(self, ses: SumoSession, roster: Roster, codes: np.ndarray, t: float) -> float:
        """States, collisions, decisions and recording of one step; returns the
        time spent inside controllers' ``decide``."""
        ids = roster.ids
        pos, heading, speed, lanes, lane_pos = ses.read_states(ids)
        roster = self.fleet.follow_lanes(lanes) or roster
        self.heading, self.speed = heading, speed
        s = np.array(arc_lengths(roster.movements, lanes, lane_pos, pos))
        mv = roster.movements
        self.watch(t, roster, pos=pos, speed=speed, lanes=lanes, current=mv, s=s)
        executing = s >= roster.entry  # NaN (no movement) never is
        zone = executing.view(np.int8)  # NEGOTIATION 0, EXECUTION 1
        ii, jj = roster.overlaps(pos, heading)
        sumo_now = self.watch_people(ses, roster, t, (pos, heading, speed))
        if len(ii) or sumo_now:
            kind = self.collision_kind(roster, lanes, roster.movements, s, t)
            if len(ii):
                self.collisions.add_overlaps(ii, jj, ids, pos, t, kind)
            if sumo_now:
                self.collisions.add_sumo(sumo_now, ids, pos, t, kind)
        spent = 0.0
        if roster.driven:
            scene = Scene(
                time=t,
                ids=ids,
                position=pos,
                heading=heading,
                speed=speed,
                s=s,
                zone=zone,
                approach=roster.approach,
                known_movement=roster.revealed(executing),  # paths are known in the box
                movements=self.movements,
                step_length=self.dt,
                waited=self.waits(ids),
                people=self.people_of(self.walks),
            )
            self._unlocated(t, lanes, s, ids)
            deciding = [(d.k, d, d.movement_index) for d in roster.driven]
            spent = self.decide_all(ses, roster, scene, deciding, roster.true_movement)
        for k, x in roster.native:
            x.command = float(speed[k])
        self.recorder.record(
            t,
            codes,
            [x.command for x in roster.vehicles],
            pos=pos,
            heading=heading,
            speed=speed,
            s=s,
            zone=zone,
        )
        return spent


def crosswalks_of(junction: Junction) -> Crosswalks:
    """A junction's crossings as its drivers know them from the map (none:
    people are still seen in a car's way). One per junction and run: it keeps
    where each of the junction's paths meets them."""
    maps = tuple(
        CrossingMap(c.id, tuple(c.centre[0]), tuple(c.centre[-1]), c.width, c.priority)
        for c in junction.crossings
    )
    return Crosswalks(maps)


def checked_command(faults: list[dict], x: LiveVehicle, u: object, limit: float, t: float) -> float:
    """``u`` as a speed command (m/s) if it is a valid one, else a fault
    recorded in ``faults`` and the vehicle's last command (held)."""
    try:
        v = float(u)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        v = math.nan
    if 0.0 <= v <= limit:  # also refuses NaN
        return v
    faults.append(
        {
            "time": t,
            "vehicle": x.id,
            "value": repr(v),
            "reason": f"command must be finite and in [0, {limit:g}] m/s; held {x.command:g} m/s",
        }
    )
    return x.command


__all__ = [
    "Collision",
    "RunConfig",
    "RunResult",
    "StepLoop",
    "SumoNative",
    "VehicleSpec",
    "VehicleType",
    "run",
]
