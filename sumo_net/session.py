"""One SUMO run: headless ``libsumo`` by default, ``sumo-gui`` through ``traci``.

This module is the only place that calls libsumo / traci: the co-simulation loop
asks a :class:`SumoSession` for everything (types, routes, vehicles, states,
collisions, speed commands), so how SUMO is driven (options, insertion, GUI)
changes here alone. Both APIs are the same, so the loop runs one code path
either way. libsumo holds one simulation per process (a second ``start``
silently replaces the first), so a session refuses to start while another is
open; parallel experiments need one process each.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import traci.constants as tc  # plain data, shared by libsumo and traci

from .errors import NetworkError
from .specs import VehicleType
from .sumo_home import sumo_binary

SUBSCRIBED = (tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_SPEED, tc.VAR_LANE_ID, tc.VAR_LANEPOSITION)
_POS, _ANGLE, _SPEED = tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_SPEED
_LANE, _LANEPOS = tc.VAR_LANE_ID, tc.VAR_LANEPOSITION
_RAD = math.pi / 180.0
# The open session of this process (at most one: libsumo's own limit).
_ACTIVE: list[SumoSession] = []

#: Speed modes (bit field, SUMO's vehicle.setSpeedMode): 32 = only bit 5
#: (disregard right of way inside junctions): every other check off, so a set
#: speed is realised exactly; 31 = SUMO's default driver (safe speed, limits,
#: right of way).
EXACT_SPEED_MODE = 32
SUMO_SPEED_MODE = 31
#: Lane change modes (vehicle.setLaneChangeMode): SUMO's default, and strategic
#: changes only (those its route needs; bits 0-1 = 01: unless they conflict with
#: the speed we set), for braid cars on a network whose routes change lanes.
SUMO_LANE_CHANGE_MODE = 0b011001010101
STRATEGIC_LANE_CHANGES = 0b01


#: Short option names SUMO accepts for the long ones we set.
_ALIASES = {
    "-n": "--net-file",
    "-r": "--route-files",
    "-a": "--additional-files",
    "-c": "--configuration-file",
}
#: Options whose values are comma-separated lists: a user's and ours are joined.
_LISTS = ("--route-files", "--additional-files")
#: SSM device thresholds: conflicts with TTC < 1.5 s or PET < 2 s (issue measures).
SSM_THRESHOLDS = {"TTC": 1.5, "PET": 2.0}


def _option_pairs(args: list[str]) -> list[tuple[str, str | None]]:
    """A SUMO command line as (long option, value) pairs (value None for a flag
    given last or followed by another option)."""

    def is_option(a: str) -> bool:
        return a.startswith("-") and len(a) > 1 and (a[1].isalpha() or a[1] == "-")

    out: list[tuple[str, str | None]] = []
    k = 0
    while k < len(args):
        a = args[k]
        if is_option(a):
            name, _, inline = a.partition("=")
            name = _ALIASES.get(name, name)
            if inline:
                out.append((name, inline))
            elif k + 1 < len(args) and not is_option(args[k + 1]):
                out.append((name, args[k + 1]))
                k += 1
            else:
                out.append((name, None))
        else:
            out.append(("", a))
        k += 1
    return out


def merge_options(ours: list[str], theirs: list[str]) -> list[str]:
    """Our SUMO options with a user's: an option the user gives replaces ours
    (route and additional files are joined instead); the user's order is kept."""
    mine = _option_pairs(ours)
    user = _option_pairs(theirs)
    given = {n for n, _ in user if n}
    args: list[str] = []
    for name, value in mine:
        if name in given and name not in _LISTS:
            continue
        if name in _LISTS and name in given:
            extra = [v for n, v in user if n == name and v]
            value = ",".join([value or "", *extra]).strip(",")
        args += [name] + ([value] if value is not None else [])
    for name, value in user:
        if name in _LISTS and any(n == name for n, _ in mine):
            continue  # joined above
        args += ([name] if name else []) + ([value] if value is not None else [])
    return args


def display_available() -> bool:
    """Whether a GUI can open (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


@dataclass
class SessionOptions:
    """SUMO options of a run (docs/design.md, "SUMO facts", says why each is set):
    collisions warned and checked inside junctions with no minimum gap, no speed
    deviation, a fixed seed, quiet logs; insertion exactly where asked
    (``insertion_checks=False``, for one-shot experiments) or with SUMO's own
    checks (demand from route files: SUMO never inserts into occupied space).
    ``route_files`` and ``configuration`` (a user's .sumocfg) are passed on;
    ``extra_args`` replace any option of ours they repeat."""

    step_length: float = 0.1
    seed: int = 0
    gui: bool = False
    out_dir: Path | None = None
    fcd_output: bool = False
    tripinfo_output: bool = False
    collision_output: bool = False
    ssm_output: bool = False
    insertion_checks: bool = False
    route_files: list[Path] = field(default_factory=list)
    configuration: Path | None = None
    extra_args: list[str] = field(default_factory=list)

    def command(self, net_path: Path) -> list[str]:
        if not (0.001 <= self.step_length <= 1.0):
            raise ValueError(f"step_length must be in [0.001, 1] s, got {self.step_length!r}")
        args = ["-c", str(self.configuration)] if self.configuration else []
        args += [
            "-n",
            str(net_path),
            "--step-length",
            repr(float(self.step_length)),
            "--begin",
            "0",
            "--collision.action",
            "warn",
            "--collision.check-junctions",
            "true",
            "--collision.mingap-factor",
            "0",
            "--default.speeddev",
            "0",
            "--seed",
            str(int(self.seed)),
            "--no-step-log",
            "true",
            "--no-warnings",
            "true",
            "--duration-log.disable",
            "true",
        ]
        if not self.insertion_checks:
            args += ["--insertion-checks", "none"]
        if self.route_files:
            args += ["-r", ",".join(str(p) for p in self.route_files)]
        outputs = {
            "fcd_output": ("--fcd-output", "fcd.xml"),
            "tripinfo_output": ("--tripinfo-output", "tripinfo.xml"),
            "collision_output": ("--collision-output", "collisions.xml"),
            "ssm_output": ("--device.ssm.file", "ssm.xml"),
        }
        for attr, (flag, name) in outputs.items():
            if getattr(self, attr):
                if self.out_dir is None:
                    raise ValueError(f"{attr} needs out_dir")
                Path(self.out_dir).mkdir(parents=True, exist_ok=True)
                args += [flag, str(Path(self.out_dir) / name)]
        if self.ssm_output:
            args += [
                "--device.ssm.probability",
                "1",
                "--device.ssm.measures",
                " ".join(SSM_THRESHOLDS),
                "--device.ssm.thresholds",
                " ".join(f"{v:g}" for v in SSM_THRESHOLDS.values()),
            ]
        return merge_options(args, list(self.extra_args))


class SumoInputError(NetworkError):
    """SUMO refused to start on the run's inputs (a file it cannot read, a route
    it cannot build); the message names the inputs and gives SUMO's reason."""

    def __init__(self, inputs: str, reason: str) -> None:
        super().__init__(f"SUMO refused the run's inputs ({inputs}): {reason}")
        self.inputs = inputs
        self.reason = reason

    def __reduce__(self):
        # a sweep's worker sends it to the parent pickled: the default would
        # call __init__ with the message alone and break the process pool
        return (type(self), (self.inputs, self.reason))


def _reason(log: Path) -> str:
    """SUMO's error lines from its ``--error-log`` (warnings are off)."""
    try:
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        return ""
    errors = [ln.strip() for ln in lines if ln.strip() and not ln.startswith("Warning")]
    return " ".join(errors)


class SumoSession:
    """Owns one SUMO simulation; use as a context manager so SUMO is closed on
    every exit path (also when a controller raises)."""

    def __init__(self, net_path: str | os.PathLike, options: SessionOptions | None = None):
        self.net_path = Path(net_path)
        if not self.net_path.is_file():
            raise NetworkError(f"network file {self.net_path} does not exist")
        self.options = options or SessionOptions()
        self._api: Any = None
        self._subscribed: set[str] = set()

    def __enter__(self) -> SumoSession:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        if _ACTIVE:
            raise RuntimeError(
                "a SUMO session is already open in this process (libsumo runs one "
                "simulation per process); close it first or use one process per run"
            )
        args = self.options.command(self.net_path)
        if self.options.gui:
            if not display_available():
                raise RuntimeError(
                    "--gui needs a display (DISPLAY or WAYLAND_DISPLAY is not set); "
                    "run headless without --gui"
                )
            import traci

            traci.start([str(sumo_binary("sumo-gui")), *args, "--start", "true"])
            self._api = traci
        else:
            import libsumo

            with tempfile.TemporaryDirectory(prefix="bj-sumo-") as tmp:
                pairs = dict(_option_pairs(args))
                log = Path(pairs.get("--error-log") or Path(tmp) / "errors.log")
                if "--error-log" not in pairs:
                    args = [*args, "--error-log", str(log)]
                try:
                    libsumo.start([str(sumo_binary("sumo")), *args])
                except libsumo.TraCIException as exc:
                    # libsumo's exception carries no text: SUMO's reason is in its log
                    try:
                        libsumo.close()
                    except Exception:  # nothing was opened
                        pass
                    raise SumoInputError(self._inputs(), _reason(log) or str(exc)) from None
            self._api = libsumo
        _ACTIVE.append(self)

    def _inputs(self) -> str:
        """The files this run gives SUMO, for an error message."""
        files = [f"network {self.net_path}"]
        if self.options.configuration:
            files.append(f"configuration {self.options.configuration}")
        files += [f"routes {p}" for p in self.options.route_files]
        files += [f"{n} {v}" for n, v in _option_pairs(self.options.extra_args) if v and n]
        return ", ".join(files)

    def close(self) -> None:
        if self._api is not None:
            try:
                self._api.close()
            except Exception:  # already closed by SUMO itself
                pass
            self._api = None
        if self in _ACTIVE:
            _ACTIVE.remove(self)
        self._subscribed.clear()

    @property
    def is_open(self) -> bool:
        return self._api is not None

    @property
    def time(self) -> float:
        """SUMO's simulation time (s)."""
        return float(self._api.simulation.getTime())

    def step(self) -> None:
        self._api.simulationStep()

    # -- the network and the demand ---------------------------------------------

    def lane_max_speed(self, lane_id: str) -> float:
        """Speed limit (m/s) of a lane."""
        return float(self._api.lane.getMaxSpeed(lane_id))

    def add_vehicle_type(self, vtype: VehicleType) -> None:
        """Create ``vtype`` (a copy of SUMO's default type with its sizes and
        dynamics, speed factor 1)."""
        vt, tid = self._api.vehicletype, vtype.id
        vt.copy("DEFAULT_VEHTYPE", tid)
        vt.setLength(tid, vtype.length)
        vt.setWidth(tid, vtype.width)
        vt.setMaxSpeed(tid, vtype.max_speed)
        vt.setAccel(tid, vtype.accel)
        vt.setDecel(tid, vtype.decel)
        vt.setEmergencyDecel(tid, vtype.emergency_decel)
        vt.setMinGap(tid, vtype.min_gap)
        vt.setSpeedFactor(tid, 1.0)
        if vtype.vclass != "passenger":  # DEFAULT_VEHTYPE's own class
            vt.setVehicleClass(tid, vtype.vclass)

    def type_size(self, type_id: str) -> tuple[float, float]:
        """(length, width) in m of a vehicle type SUMO knows."""
        vt = self._api.vehicletype
        return float(vt.getLength(type_id)), float(vt.getWidth(type_id))

    def add_route(self, route_id: str, edges: list[str]) -> None:
        self._api.route.add(route_id, edges)

    def add_vehicle(
        self,
        vid: str,
        route_id: str,
        type_id: str,
        *,
        depart: float,
        depart_lane: int,
        depart_pos: float,
        depart_speed: float,
        arrival_lane: int,
    ) -> None:
        """Insert a vehicle at an exact time (s), lane index, position (m, front
        bumper on the lane) and speed (m/s)."""
        self._api.vehicle.add(
            vid,
            route_id,
            typeID=type_id,
            depart=repr(float(depart)),
            departLane=str(int(depart_lane)),
            departPos=repr(float(depart_pos)),
            departSpeed=repr(float(depart_speed)),
            arrivalLane=str(int(arrival_lane)),
        )

    # -- what happened in the last step -----------------------------------------

    def departed(self) -> tuple[str, ...]:
        """Ids of the vehicles inserted in the last step."""
        return self._api.simulation.getDepartedIDList()

    def arrived(self) -> tuple[str, ...]:
        """Ids of the vehicles that left the network in the last step."""
        return self._api.simulation.getArrivedIDList()

    def teleported(self) -> tuple[str, ...]:
        """Ids of the vehicles SUMO started to teleport in the last step (stuck
        longer than its time-to-teleport, or in a collision it resolves so)."""
        return self._api.simulation.getStartingTeleportIDList()

    def expected(self) -> int:
        """Vehicles in the network plus those still waiting to be inserted."""
        return int(self._api.simulation.getMinExpectedNumber())

    def unfinished(self) -> tuple[dict, dict]:
        """The trips not finished now, as SUMO counts them: per vehicle in the
        network (due time s, time loss so far s, wait to enter s, route edges),
        and per vehicle due but still waiting to be inserted (due time s, wait
        so far s, route edges). Due times are SUMO's intended departures."""
        v, now = self._api.vehicle, float(self._api.simulation.getTime())
        running = {}
        for vid in v.getIDList():
            wait = float(v.getDepartDelay(vid))
            due = float(v.getDeparture(vid)) - wait
            running[vid] = (due, float(v.getTimeLoss(vid)), wait, tuple(v.getRoute(vid)))
        waiting = {}
        for vid in self._api.simulation.getPendingVehicles():
            wait = float(v.getDepartDelay(vid))
            waiting[vid] = (now - wait, wait, tuple(v.getRoute(vid)))
        return running, waiting

    def collisions(self) -> list[tuple[str, str]]:
        """SUMO's collision records of the last step as (collider, victim) ids
        (SUMO repeats a record every step an overlap lasts)."""
        records = self._api.simulation.getCollisions()
        return [(c.collider, c.victim) for c in records] if records else []

    def read_people(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Every person in the simulation: ids, positions (m, 2) m, headings
        (m,) rad CCW from east, speeds (m,) m/s and the edge each is on (a
        walking area or crossing is an internal edge, ``:C_w0`` / ``:C_c0``).
        Read directly (no subscriptions): a person's first step would
        otherwise be missed, and a run without people pays one call a step."""
        p = self._api.person
        if p.getIDCount() == 0:
            return [], np.zeros((0, 2)), np.zeros(0), np.zeros(0), []
        ids = list(p.getIDList())
        xy = [p.getPosition(k) for k in ids]
        heading = [(90.0 - p.getAngle(k)) * _RAD for k in ids]
        speed = [p.getSpeed(k) for k in ids]
        roads = [p.getRoadID(k) for k in ids]
        return ids, np.array(xy, dtype=float), np.array(heading), np.array(speed), roads

    # -- one vehicle --------------------------------------------------------------

    def vehicle_type(self, vid: str) -> str:
        return self._api.vehicle.getTypeID(vid)

    def route(self, vid: str) -> tuple[str, ...]:
        return tuple(self._api.vehicle.getRoute(vid))

    def speed(self, vid: str) -> float:
        return float(self._api.vehicle.getSpeed(vid))

    def desired_speed(self, vid: str) -> float:
        """The speed (m/s) SUMO's driver would keep on the vehicle's lane: the
        lane's limit times its speed factor, at most its type's maximum."""
        v = self._api.vehicle
        return float(min(v.getAllowedSpeed(vid), v.getMaxSpeed(vid)))

    def speed_factor(self, vid: str) -> float:
        """The vehicle's speed factor (its desired speed over a lane's limit)."""
        return float(self._api.vehicle.getSpeedFactor(vid))

    def drive_exactly(
        self, vid: str, speed: float, lane_change_mode: int = 0, *, max_speed: float | None = None
    ) -> None:
        """Take the vehicle over: its speed is what :meth:`set_speed` says (speed
        mode 32: no car-following, limits or right of way); it keeps its lane
        (``lane_change_mode`` 0) or makes the changes its route needs
        (:data:`STRATEGIC_LANE_CHANGES`). ``max_speed`` (m/s): restore the
        vehicle's own maximum (its type's), which SUMO clamps every command to
        and measures its time loss against."""
        v = self._api.vehicle
        if max_speed is not None:
            v.setMaxSpeed(vid, max_speed)
        v.setSpeedMode(vid, EXACT_SPEED_MODE)
        v.setLaneChangeMode(vid, lane_change_mode)
        v.setSpeed(vid, speed)

    def drive_natively(self, vid: str, max_speed: float, *, hand_back: bool = False) -> None:
        """Leave the vehicle to SUMO's own driver model, capped at ``max_speed``;
        ``hand_back``: it was driven exactly until now (its speed command is
        released and SUMO's lane changing restored)."""
        v = self._api.vehicle
        v.setMaxSpeed(vid, max_speed)
        v.setSpeedMode(vid, SUMO_SPEED_MODE)
        if hand_back:
            v.setSpeed(vid, -1.0)  # -1: SUMO's own speed again
            v.setLaneChangeMode(vid, SUMO_LANE_CHANGE_MODE)

    def leader(self, vid: str, dist: float) -> tuple[str, float] | None:
        """SUMO's leader of ``vid`` on the lanes its route takes, looking at
        least ``dist`` m ahead: (its id, gap m from vid's front bumper to its
        rear less vid's minGap), or None."""
        lead = self._api.vehicle.getLeader(vid, dist)
        return (lead[0], float(lead[1])) if lead and lead[0] else None

    def set_speed(self, vid: str, speed: float) -> None:
        """Command a speed (m/s); SUMO keeps it until it is changed."""
        self._api.vehicle.setSpeed(vid, speed)

    def subscribe(self, vid: str) -> None:
        if vid not in self._subscribed:
            self._api.vehicle.subscribe(vid, SUBSCRIBED)
            self._subscribed.add(vid)

    def forget(self, vid: str) -> None:
        self._subscribed.discard(vid)

    def read_states(
        self, ids: list[str]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], list[float]]:
        """States of ``ids`` from the subscriptions, as arrays: position (n, 2) m
        (front bumper), heading (n,) rad CCW from east, speed (n,) m/s, lane ids
        (list), lane positions (list, m)."""
        res = self._api.vehicle.getAllSubscriptionResults()
        # plain Python lists, then one array each: at a few vehicles the cost is
        # the number of numpy calls, not the arithmetic (the heading conversion
        # is the same IEEE arithmetic either way)
        xy: list = []
        heading: list[float] = []
        speed: list[float] = []
        lanes: list[str] = []
        lane_pos: list[float] = []
        for v in ids:
            r = res[v]
            xy.append(r[_POS])
            heading.append((90.0 - r[_ANGLE]) * _RAD)
            speed.append(r[_SPEED])
            lanes.append(r[_LANE])
            lane_pos.append(r[_LANEPOS])
        pos = np.array(xy, dtype=float) if xy else np.empty((0, 2))  # (n, 2) contiguous
        return pos, np.array(heading), np.array(speed), lanes, lane_pos
