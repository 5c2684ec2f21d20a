"""One experiment: a scenario's sweep point under one condition, run on SUMO.

An experiment's vehicles are the scenario's one-shot cars (inserted exactly
where and when the file says) and its demand: our flows (drawn from the
experiment's seed into a route file) and the user's own route files or SUMO
configuration. Under a braid condition, a share of the demand vehicles
(``controller.share``, drawn per vehicle; or those of ``controller.vtypes``) is
braid-controlled, the rest keep SUMO's driver model; under a SUMO condition every
vehicle does.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
import traceback
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from braid_controller.braids import BraidError, braid_from_trajectories
from braid_controller.observation import ReportsStats

from ..demand import DemandVehicle, Flow, draw_flow, flow_movements, write_routes
from ..junction import Junction
from ..network import Network
from ..network_demand import (
    NetworkFlow,
    draw_network_flow,
    flow_routes,
    random_trips,
    write_network_routes,
)
from ..network_run import run_network
from ..result import RunResult
from ..runtime import Progress, RunConfig, run
from ..session import SessionOptions, SumoInputError
from ..specs import SumoNative, VehicleSpec, VehicleType
from ..spool import spool_suffix
from .conditions import Condition, VehicleContext, condition, version_of
from .measures import RunRecord, measures, queue_table, read_ssm, read_tripinfo
from .network_measures import junction_table, network_measures
from .networks import is_network, junction_of, network_of
from .pedestrian_demand import people_demand, people_routes
from .pedestrian_measures import hits_table, read_personinfo, track_table
from .scenario import Experiment
from .scenario_types import Setup, VehicleTypeSpec
from .window import Window

#: Controller statistics summed over an experiment's vehicles, and their row column.
SUMMED_STATS = {
    "decisions": "decisions",
    "chose_low": "chose_low",
    "unclassified": "unclassified_rollouts",
    "rollouts": "rollouts",
    "approximate": "approximate_decisions",
    "held": "held_decisions",  # due calls on which a schedule kept the command
}
#: Runs with demand stream their trajectory table to disk (False: keep it in
#: memory, as one-shot experiments do).
STREAM_TRAJECTORIES = True
#: SUMO outputs a run can keep (file names in its output folder).
OUTPUT_FILES = {"fcd": "fcd.xml", "tripinfo": "tripinfo.xml", "ssm": "ssm.xml"}


@dataclass
class Outcome:
    """What an experiment produced: ``row``, its plain-data record (inputs,
    metrics and measures: what a sweep stores); ``trajectories`` when the
    scenario asks to store them (``outputs.trajectories``); ``result``,
    ``junction`` and the per-vehicle ``tables`` (tripinfo, ssm with each
    vehicle's driver) when the caller asked to keep them (``keep_result``)."""

    row: dict
    trajectories: pd.DataFrame | None = None
    result: RunResult | None = None
    junction: Junction | None = None
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    #: the run's collisions and, with people, every vehicle touching a person,
    #: one row each (few: a sweep stores them beside the row, whatever
    #: ``keep_result``)
    events: dict[str, pd.DataFrame] = field(default_factory=dict)
    measures: dict = field(default_factory=dict)
    #: vehicle id -> what drove it ("braid:<condition>" or "sumo:<model>")
    drivers: dict[str, str] = field(default_factory=dict)

    @property
    def failed(self) -> bool:
        return bool(self.row.get("error"))


def sumo_type(spec: VehicleTypeSpec, prefix: str = "bj.") -> VehicleType:
    """Our SUMO vehicle type of a scenario type (id prefixed ``bj.``; the flows'
    types, defined in our route file, ``bj.flow.``)."""
    return VehicleType(f"{prefix}{spec.id}", spec.length, spec.width, vclass=spec.vclass)


def build_vehicles(exp: Experiment, condition_name: str) -> tuple[list[VehicleSpec], list]:
    """The one-shot vehicles' specs and drivers for a registered condition
    (P(v_high) of a braid controller is drawn per vehicle from the seed)."""
    cond = condition(condition_name)
    j = experiment_junction(exp, condition_name)
    vtype = sumo_type(exp.setup.vtypes["car"])
    specs, drivers = [], []
    for k, v in enumerate(exp.vehicles):
        d = cond.make(VehicleContext(v.speed, v.inattentive, k, exp.seed, exp.params))
        drivers.append(d)
        specs.append(
            VehicleSpec(
                v.id,
                _spec_movement(j, v),
                d,
                v.speed,
                depart_pos=v.start,
                vtype=vtype,
            )
        )
    return specs, drivers


def _spec_movement(j: Junction, v):
    """A one-shot car's movement: on its ``lane`` when the file names one."""
    if v.lane is None:
        return (v.origin, v.destination)
    return j.movement(v.origin, v.destination, lane=v.lane)


def experiment_junction(exp: Experiment, condition_name: str) -> Junction:
    """The junction an experiment runs on under a condition (SUMO's models
    rebuild it with their junction type)."""
    return junction_of(exp.scenario, condition(condition_name).junction_type)


def _flows_with(setup: Setup, make, resolve) -> list:
    """The scenario's flows as ``make(id, resolve(flow), rate, begin, end,
    arrivals, speed, type)``; a flow without ``end`` runs until the
    measurement window closes."""
    end = setup.warmup + (setup.duration or 0.0)
    return [
        make(
            f.id,
            resolve(f),
            f.rate,
            f.begin,
            min(f.end, end) if f.end is not None else end,
            f.arrivals,
            f.speed,
            sumo_type(setup.vtypes[f.vtype], "bj.flow."),
        )
        for f in setup.flows
    ]


def flows_of(setup: Setup, junction: Junction) -> list[Flow]:
    """The scenario's flows resolved on the junction (movements and shares)."""
    return _flows_with(
        setup, Flow, lambda f: flow_movements(junction, f.origin, f.to, f.turns, f.lane)
    )


def demand_offered(flows: list[Flow], window: Window) -> float:
    """Demand (veh/h) the flows offer during the window, over all approaches."""
    if window.duration <= 0:
        return 0.0
    total = 0.0
    for f in flows:
        overlap = max(0.0, min(f.end, window.end) - max(f.begin, window.start))
        total += f.rate * overlap / window.duration
    return total


def share_draw(seed: int, vid: str) -> float:
    """A vehicle's uniform draw in [0, 1) for the penetration rate, from the
    experiment's seed and its id (independent of insertion order)."""
    return float(np.random.default_rng([int(seed), zlib.crc32(vid.encode()), 0x5A]).random())


class DemandDrivers:
    """The controller factory of an experiment's demand vehicles (ours and the
    user's): which are braid-controlled (``controller.vtypes``, else a
    ``controller.share`` of them), their controllers, and what drove whom."""

    def __init__(self, exp: Experiment, cond: Condition, ours: dict[str, DemandVehicle]) -> None:
        self.exp, self.cond, self.ours = exp, cond, ours
        self.native = cond.junction_type is not None
        self.drivers: list = []
        #: vehicle id -> "braid:<condition>" or "sumo:<model>"
        self.labels: dict[str, str] = {}
        self._count = len(exp.vehicles)

    def __call__(self, vid: str, type_id: str, desired: float):
        v = self.ours.get(vid)
        speed = v.speed if v is not None else desired
        setup = self.exp.setup
        if setup.control_vtypes:
            braid = (
                type_id in setup.control_vtypes
                or type_id.removeprefix("bj.") in setup.control_vtypes
            )
        else:
            braid = share_draw(self.exp.seed, vid) < setup.share
        if self.native or not braid:
            self.labels[vid] = f"sumo:{self.cond.junction_type or 'driver'}"
            if v is None:
                return None  # the user's own traffic stays exactly as their files say
            return SumoNative(speed)  # ours: SUMO's driver, at most its drawn speed
        ctx = VehicleContext(speed, False, self._count, self.exp.seed, self.exp.params)
        self._count += 1
        d = self.cond.make(ctx)
        self.drivers.append(d)
        self.labels[vid] = f"braid:{self.cond.name}"
        return d


def executed_braid(result: RunResult, junction: Junction, ego_id: str, tilt: float = 1e-3) -> str:
    """Braid word of the executed joint trajectory (:meth:`RunResult.joint_xy`)
    from ``ego_id``'s perspective: its approach's lateral axis, tilted like the
    controller's."""
    if not result.movement_of.get(ego_id):
        return ""
    table = result.load_trajectories()
    if table.empty:
        return ""
    _, _, xy = result.joint_xy(table)
    ego = junction.movement_by_id(result.movement_id(ego_id))
    try:
        b = braid_from_trajectories(xy, ego.projection_angle + tilt)
    except BraidError as exc:
        return f"unclassifiable ({type(exc).__name__})"
    return " ".join(str(g) for g in b.word) or "e"


def driver_stats(drivers: list) -> list[dict]:
    """The statistics of every driver that reports them (read once: a long run's
    decision logs are large)."""
    return [d.stats() for d in drivers if isinstance(d, ReportsStats)]


def controller_columns(stats: list[dict]) -> tuple[dict, list[float]]:
    """Row columns from the drivers' statistics (:func:`driver_stats`: counts
    summed over the vehicles, ``p_high`` listed in vehicle order) and all their decision
    times (ms)."""
    cols = {col: sum(int(s.get(key, 0)) for s in stats) for key, col in SUMMED_STATS.items()}
    cols["p_high"] = ",".join(f"{s['p_high']:.4f}" for s in stats if "p_high" in s)
    modelled = sum(int(s.get("modelled_sum", 0)) for s in stats)
    cols["vehicles_modelled_mean"] = modelled / cols["decisions"] if cols["decisions"] else math.nan
    cols["vehicles_modelled_max"] = max((int(s.get("modelled_max", 0)) for s in stats), default=0)
    times = [np.asarray(s["decision_time_ms"], float) for s in stats if "decision_time_ms" in s]
    return cols, np.concatenate(times) if times else np.empty(0)


#: Columns of the per-decision table (``decisions.csv`` of ``run``).
DECISION_COLUMNS = ["vehicle", "time", "wall_ms", "vehicles_modelled", "rollouts", "exact"]


def decision_table(stats: list[dict]) -> pd.DataFrame:
    """One row per braid decision of the run: the deciding vehicle, the
    simulation time (s), its wall time (ms), the vehicles it modelled (the ego
    included), the rollouts it built (when approximated: the core's rollouts
    plus the pair factors' option pairs) and whether every option combination
    was enumerated."""
    # column arrays joined, not a tuple per decision (an hour has ~170,000)
    logs = [(s.get("vehicle", ""), s["decision_columns"]) for s in stats if "decision_columns" in s]
    if not logs:
        return pd.DataFrame({c: [] for c in DECISION_COLUMNS})
    ids = np.array([v for v, _ in logs], dtype=object)
    data = {"vehicle": np.repeat(ids, [len(c[0]) for _, c in logs])}
    for k, name in enumerate(DECISION_COLUMNS[1:]):
        data[name] = np.concatenate([c[k] for _, c in logs])
    table = pd.DataFrame(data)
    return table.sort_values(["time", "vehicle"], kind="stable", ignore_index=True)


def _inputs(exp: Experiment, condition_name: str) -> dict:
    row = {
        "scenario": exp.scenario.name,
        "condition": condition_name,
        "condition_version": version_of(condition_name),
        "index": exp.index,
        "seed": exp.seed,
        "inattentive": ",".join(v.id for v in exp.vehicles if v.inattentive),
        "n_vehicles": len(exp.vehicles),
        "repeat": exp.index % exp.scenario.repeats,
    }
    for v in exp.vehicles:
        row[f"speed_{v.id}"] = v.speed
    for k, val in exp.values.items():
        if k.startswith(("controller.", "flows.")) or k.endswith(".to"):
            row[k] = val
    return row


def time_limit(setup: Setup, junction: Junction) -> float:
    """The run's time limit (s): the file's, else from the network: three times
    the slowest one-shot car's path time plus its start, at least 60 s; with
    demand, the end of the measurement window plus that margin."""
    if setup.time_limit is not None:
        return setup.time_limit
    need = 0.0
    for v in setup.vehicles:
        m = junction.movement(v.origin, v.destination)
        need = max(need, 3.0 * (m.length - v.start) / v.speed)
    base = max(60.0, need)
    if setup.has_demand:
        return setup.warmup + (setup.duration or 0.0) + base
    return base


def run_experiment(
    exp: Experiment,
    condition_name: str,
    out_dir: Path | None = None,
    keep_result: bool = False,
    gui: bool = False,
    progress: Progress | None = None,
) -> Outcome:
    """Run one experiment and return its :class:`Outcome`. A SUMO or controller
    failure is recorded in the row's ``error``; it does not raise (an interrupt
    does, after SUMO is closed). With ``keep_result`` and demand, the streamed
    trajectory table is kept in a temporary file (``result.trajectory_file``)
    that the caller removes."""
    row = _inputs(exp, condition_name)
    out = Outcome(row)
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="bj-run-") as work:
            _run(
                exp,
                condition_name,
                Path(work),
                out,
                keep_result=keep_result,
                gui=gui,
                progress=progress,
            )
            if out_dir is not None:
                _keep_outputs(exp.setup, Path(work), Path(out_dir))
    except BaseException as exc:
        _drop_trajectory_file(out)  # kept for the caller, who will not get it
        if isinstance(exc, SumoInputError) or not isinstance(exc, Exception):
            raise  # wrong inputs for every experiment, or an interrupt: the caller stops
        row.update(
            {
                "collided": None,
                "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(limit=3),
            }
        )
    row["wall_time"] = time.perf_counter() - t0
    return out


def _keep_outputs(setup: Setup, work: Path, out_dir: Path) -> None:
    """Move the SUMO outputs the scenario asks for into ``out_dir``, only once
    the run has finished (so they are complete or absent, never cut)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for key, name in OUTPUT_FILES.items():
        if setup.outputs.get(key) and (work / name).is_file():
            shutil.move(str(work / name), out_dir / name)


def window_end(setup: Setup) -> float | None:
    """End of the measurement window (s of run time; None: the run's end)."""
    return setup.warmup + setup.duration if setup.duration is not None else None


def _run(
    exp: Experiment,
    condition_name: str,
    work: Path,
    out: Outcome,
    *,
    keep_result: bool,
    gui: bool,
    progress: Progress | None,
) -> None:
    if is_network(exp.scenario):
        _run_network(
            exp, condition_name, work, out, keep_result=keep_result, gui=gui, progress=progress
        )
        return
    setup = exp.setup
    cond = condition(condition_name)
    j = experiment_junction(exp, condition_name)
    specs, drivers = build_vehicles(exp, condition_name)
    flows = flows_of(setup, j)
    ours = [v for f in flows for v in draw_flow(f, exp.seed)]
    factory = DemandDrivers(exp, cond, {v.id: v for v in ours})
    cfg = _run_config(exp, j, work, ours, gui=gui, progress=progress)
    cfg.options.route_files += people_routes(setup, j.net_path, j.node_ids, exp.seed, work)
    res = run(j, specs, cfg, controller_factory=factory)
    res.inputs["vehicle_length"] = setup.vtypes["car"].length
    end = window_end(setup)
    window = Window(setup.warmup, end if end is not None else res.end_time)
    labels = {v.id: _label(cond, d) for v, d in zip(exp.vehicles, drivers, strict=True)}
    labels.update(factory.labels)
    tripinfo = read_tripinfo(work / OUTPUT_FILES["tripinfo"])
    ssm = cfg.options.ssm_output
    conflicts = read_ssm(work / OUTPUT_FILES["ssm"]) if ssm else None
    stats = driver_stats(drivers + factory.drivers)
    cols, times = controller_columns(stats)
    record = RunRecord(
        result=res,
        junction=j,
        window=window,
        tripinfo=tripinfo,
        ssm=conflicts,
        drivers=labels,
        demand_veh_h=demand_offered(flows, window),
        approaches=len({f.origin for f in setup.flows}),
        decision_times_ms=times,
        decisions=cols["decisions"],
        personinfo=read_personinfo(work / OUTPUT_FILES["tripinfo"]) if setup.pedestrians else None,
    )
    m = measures(record)
    out.row.update(_row_of(exp, res, j, cols))
    out.row.update({**m, **people_demand(setup)})
    out.measures, out.events = m, _events(res, labels)
    if exp.scenario.trajectories:  # stored beside the row by the sweep (outputs.trajectories)
        out.trajectories = res.load_trajectories()
    if keep_result:
        out.result, out.junction, out.drivers = res, j, labels
        out.tables = _tables(res, tripinfo, conflicts, labels, stats, out.events)
        if setup.has_demand:
            out.tables["queues"] = queue_table(res, j)
        _keep_trajectory_file(res)  # keep the streamed table past the work dir


def network_flows_of(setup: Setup, network: Network) -> list[NetworkFlow]:
    """The scenario's flows routed on the network (routes and shares)."""
    return _flows_with(
        setup, NetworkFlow, lambda f: flow_routes(network, f.origin, f.to, f.turns, f.via)
    )


def _run_network(
    exp: Experiment,
    condition_name: str,
    work: Path,
    out: Outcome,
    *,
    keep_result: bool,
    gui: bool,
    progress: Progress | None,
) -> None:
    """One experiment on a network of junctions (see :mod:`sumo_net.network_run`)."""
    setup = exp.setup
    cond = condition(condition_name)
    n = network_of(exp.scenario, cond.junction_type)
    flows = network_flows_of(setup, n)
    ours = [v for f in flows for v in draw_network_flow(f, n, exp.seed)]
    end = window_end(setup) or 0.0
    routes, offered = _network_routes(exp, n, flows, ours, work)
    factory = DemandDrivers(exp, cond, {v.id: v for v in ours})
    cfg = _run_config(exp, None, work, routes, gui=gui, progress=progress)
    cfg.options.route_files += people_routes(setup, n.net_path, None, exp.seed, work)
    res = run_network(n, cfg, controller_factory=factory)
    res.inputs["vehicle_length"] = setup.vtypes["car"].length
    window = Window(setup.warmup, end if end else res.end_time)
    tripinfo = read_tripinfo(work / OUTPUT_FILES["tripinfo"])
    conflicts = read_ssm(work / OUTPUT_FILES["ssm"]) if cfg.options.ssm_output else None
    stats = driver_stats(factory.drivers)
    cols, times = controller_columns(stats)
    record = RunRecord(
        result=res,
        junction=n,
        window=window,
        tripinfo=tripinfo,
        ssm=conflicts,
        drivers=factory.labels,
        demand_veh_h=demand_offered(offered, window),
        approaches=len({f.origin for f in setup.flows}),
        decision_times_ms=times,
        decisions=cols["decisions"],
        personinfo=read_personinfo(work / OUTPUT_FILES["tripinfo"]) if setup.pedestrians else None,
    )
    m = network_measures(record)
    per = m.pop("junctions")
    out.row.update(_row_of(exp, res, n, cols))
    out.row.update({**m, **people_demand(setup)})
    out.measures, out.events = {**m, "junctions": per}, _events(res, factory.labels)
    if exp.scenario.trajectories:
        out.trajectories = res.load_trajectories()
    if keep_result:
        out.result, out.junction, out.drivers = res, n, factory.labels
        out.tables = _tables(res, tripinfo, conflicts, factory.labels, stats, out.events)
        out.tables["junctions"] = junction_table(per)
        out.tables["crossings"] = res.network.crossing_table()
        out.tables["unfinished"] = unfinished_table(res, factory.labels)
        _keep_trajectory_file(res)


def _network_routes(
    exp: Experiment, n: Network, flows: list[NetworkFlow], ours: list, work: Path
) -> tuple[list[Path], list[NetworkFlow]]:
    """The route files of a network run (our flows' vehicles, the random
    trips) and the flows offered (random trips as one, for the demand measure)."""
    setup = exp.setup
    routes = [write_network_routes(work / "flows.rou.xml", ours)] if ours else []
    end = window_end(setup) or 0.0
    offered = list(flows)
    rt = setup.random_trips
    if rt is not None:
        trips_end = min(rt.end, end) if rt.end is not None else end
        routes.append(
            random_trips(
                n,
                work / "trips.rou.xml",
                trips_per_hour=rt.trips_per_hour,
                begin=rt.begin,
                end=trips_end,
                seed=exp.seed if rt.seed is None else rt.seed,
                vtype=sumo_type(setup.vtypes["car"], "bj.trip."),
                min_distance=rt.min_distance,
                fringe_factor=rt.fringe_factor,
            )
        )
        offered.append(NetworkFlow("random_trips", (), rt.trips_per_hour, rt.begin, trips_end))
    return routes, offered


def unfinished_table(res: RunResult, labels: dict) -> pd.DataFrame:
    """Every trip not completed when the run ended: in the network (``state``
    "driving": its time loss and wait so far, s) or still waiting to be inserted
    ("waiting"), with its due time (s), route and controller."""
    rows = [
        (v, "driving", due, loss, wait, " ".join(route))
        for v, (due, loss, wait, route) in res.unfinished.items()
    ]
    rows += [
        (v, "waiting", due, math.nan, wait, " ".join(r))
        for v, (due, wait, r) in res.waiting.items()
    ]
    df = pd.DataFrame(rows, columns=["vehicle", "state", "due", "time_loss", "wait", "route"])
    return df.assign(controller=df.vehicle.map(labels).fillna("sumo:driver"))


def _drop_trajectory_file(out: Outcome) -> None:
    res = out.result
    if res is not None and res.trajectory_file is not None:
        res.trajectory_file.unlink(missing_ok=True)
        res.trajectory_file = None


def _keep_trajectory_file(res: RunResult) -> None:
    """Move the streamed trajectory table out of the work folder (the caller
    removes it)."""
    if res.trajectory_file is not None and not res.trajectory_file.is_file():
        res.trajectory_file = None  # no vehicle ever drove: the spool wrote no file
    if res.trajectory_file is not None:
        suffix = res.trajectory_file.suffix
        fd, kept = tempfile.mkstemp(prefix="bj-trajectories-", suffix=suffix)
        os.close(fd)
        shutil.move(str(res.trajectory_file), kept)
        res.trajectory_file = Path(kept)


def _run_config(
    exp: Experiment,
    j: Junction | None,
    work: Path,
    ours: list,
    *,
    gui: bool,
    progress: Progress | None,
) -> RunConfig:
    """The co-simulation's settings for one experiment: SUMO's options (our
    flows' route file written into ``work`` beside the user's routes; on a
    network ``ours`` are route files already written), the time limit and the
    end of the measurement window."""
    setup = exp.setup
    if j is None:
        routes = list(ours)
    else:
        routes = [write_routes(work / "flows.rou.xml", ours)] if ours else []
    routes += [Path(r) for r in setup.network.routes]
    opts = SessionOptions(
        step_length=setup.step_length,
        seed=exp.seed,
        out_dir=work,
        gui=gui,
        fcd_output=setup.outputs["fcd"],
        tripinfo_output=True,
        ssm_output=setup.outputs["ssm"],
        insertion_checks=setup.has_demand,
        route_files=routes,
        configuration=Path(setup.network.sumocfg) if setup.network.sumocfg else None,
    )
    return RunConfig(
        time_limit=time_limit(setup, j) if j is not None else _network_time_limit(setup),
        options=opts,
        record_trajectories=True,
        end_time=window_end(setup) if setup.has_demand else None,
        progress=progress,
        # runs with demand stream their trajectories to disk: memory that does not
        # grow with the duration
        spool=work / f"trajectories{spool_suffix()}"
        if setup.has_demand and STREAM_TRAJECTORIES
        else None,
    )


def _network_time_limit(setup: Setup) -> float:
    """A network run's time limit (s): the file's, else the window's end plus
    a minute (the run ends at the window's end; this only bounds a run that
    has no window)."""
    if setup.time_limit is not None:
        return setup.time_limit
    return setup.warmup + (setup.duration or 0.0) + 60.0


def _row_of(exp: Experiment, res: RunResult, j: Junction | Network, cols: dict) -> dict:
    """The experiment's row beside its measures: collisions, times, faults, the
    executed braid from the first vehicle's view and the controller columns."""
    ego = exp.vehicles[0].id if exp.vehicles else ""
    row = {
        "collided": bool(res.collisions),
        "collisions": len(res.collisions),
        "sumo_collisions": len(res.sumo_collisions),
        "sumo_agrees": res.sumo_agrees,
        "max_time_to_destination": res.max_time_to_destination,
        "timeout": res.timeout,
        "faults": len(res.faults),
        "braid": executed_braid(res, j, ego) if ego else "",
        **cols,
        "error": "",
    }
    for vid in (v.id for v in exp.vehicles):
        row[f"ttd_{vid}"] = res.time_to_destination.get(vid, math.nan)
    return row


def _events(res: RunResult, labels: dict) -> dict[str, pd.DataFrame]:
    """The run's collisions (ours and SUMO's, with the controller that drove
    each side) and, with people, every vehicle touching a person: what a
    collision or a touch can be looked up by in the trajectories without
    running again."""
    hits = res.collisions_frame()
    events = {
        "collisions": hits.assign(
            a_controller=_controllers(hits.a, labels), b_controller=_controllers(hits.b, labels)
        )
    }
    if res.people is not None:  # every vehicle touching a person, ours and SUMO's
        events["people_hits"] = hits_table(res.people)
    return events


def _tables(
    res: RunResult, tripinfo: pd.DataFrame, conflicts, labels: dict, stats: list[dict], events: dict
) -> dict:
    """The per-vehicle tables ``run`` writes: tripinfo, SSM conflicts and
    collisions with the controller that drove each vehicle, people's touches
    (``events``, :func:`_events`) and tracks, and every braid decision."""
    tables = {"tripinfo": tripinfo.assign(controller=_controllers(tripinfo.id, labels))}
    tables.update(events)
    decisions = decision_table(stats)
    if len(decisions):
        tables["decisions"] = decisions
    if res.people is not None:
        tables["people"] = track_table(res.people)
    if conflicts is not None:
        tables["ssm"] = conflicts.assign(
            ego_controller=_controllers(conflicts.ego, labels),
            foe_controller=_controllers(conflicts.foe, labels),
        )
    return tables


def _controllers(ids: pd.Series, labels: dict) -> pd.Series:
    """What drove each vehicle of ``ids`` (SUMO's driver where we did not)."""
    return ids.map(labels).fillna("sumo:driver")


def _label(cond: Condition, driver) -> str:
    if isinstance(driver, SumoNative):
        return f"sumo:{cond.junction_type or 'driver'}"
    return f"braid:{cond.name}"


def strict(value):
    """``value`` (nested dicts, lists, numbers) with every NaN or infinite float
    as None and numpy scalars as Python ones: what strict JSON can hold (readers
    outside Python refuse NaN)."""
    if isinstance(value, dict):
        return {str(k): strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def measures_json(outcome: Outcome) -> str:
    """The run's measures as strict JSON (``measures.json`` of ``run``): null
    where a measure is undefined."""
    return json.dumps(
        strict(outcome.measures), indent=1, sort_keys=True, default=str, allow_nan=False
    )
