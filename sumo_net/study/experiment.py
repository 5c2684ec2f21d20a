"""One experiment: a scenario's sweep point under one condition, run on SUMO."""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from braid_controller.braids import BraidError, braid_from_trajectories
from braid_controller.observation import ReportsStats

from ..junction import Junction
from ..result import RunResult
from ..runtime import RunConfig, run
from ..session import SessionOptions
from ..vehicles import VehicleSpec, VehicleType
from .conditions import VehicleContext, condition
from .networks import junction_of
from .scenario import Experiment

#: Controller statistics summed over an experiment's vehicles, and their row column.
SUMMED_STATS = {
    "decisions": "decisions",
    "chose_low": "chose_low",
    "unclassified": "unclassified_rollouts",
    "rollouts": "rollouts",
}


@dataclass
class Outcome:
    """What an experiment produced: ``row``, its plain-data record (inputs and
    metrics: what a sweep stores); ``trajectories`` when the scenario asks to
    store them (``outputs.trajectories``); ``result`` and ``junction`` when the
    caller asked to keep them (``keep_result``: the ``run`` command's summary)."""

    row: dict
    trajectories: pd.DataFrame | None = None
    result: RunResult | None = None
    junction: Junction | None = None

    @property
    def failed(self) -> bool:
        return bool(self.row.get("error"))


def build_vehicles(exp: Experiment, condition_name: str) -> tuple[list[VehicleSpec], list]:
    """Vehicle specs and their drivers for a registered condition (P(v_high) of a
    braid controller is drawn per vehicle from the experiment's seed)."""
    sc = exp.scenario
    cond = condition(condition_name)
    vtype = VehicleType(length=sc.vehicle_length, width=sc.vehicle_width)
    cfg = sc.braid_config(exp.params)
    specs, drivers = [], []
    for k, v in enumerate(exp.vehicles):
        d = cond.make(VehicleContext(v.speed, v.inattentive, k, exp.seed, cfg))
        drivers.append(d)
        specs.append(
            VehicleSpec(
                v.id, (v.origin, v.destination), d, v.speed, depart_pos=v.start, vtype=vtype
            )
        )
    return specs, drivers


def experiment_junction(exp: Experiment, condition_name: str) -> Junction:
    """The junction an experiment runs on under a condition (SUMO's models
    rebuild it with their junction type)."""
    return junction_of(exp.scenario, condition(condition_name).junction_type)


def executed_braid(result: RunResult, junction: Junction, ego_id: str, tilt: float = 1e-3) -> str:
    """Braid word of the executed joint trajectory (:meth:`RunResult.joint_xy`)
    from ``ego_id``'s perspective: its approach's lateral axis, tilted like the
    controller's."""
    if result.trajectories.empty:
        return ""
    _, _, xy = result.joint_xy()
    ego = junction.movement_by_id(result.movement_id(ego_id))
    try:
        b = braid_from_trajectories(xy, ego.projection_angle + tilt)
    except BraidError as exc:
        return f"unclassifiable ({type(exc).__name__})"
    return " ".join(str(g) for g in b.word) or "e"


def controller_columns(drivers: list) -> dict:
    """Row columns from the drivers' :class:`ReportsStats`: counts summed over
    the vehicles, ``p_high`` listed in vehicle order."""
    stats = [d.stats() for d in drivers if isinstance(d, ReportsStats)]
    cols = {col: sum(int(s.get(key, 0)) for s in stats) for key, col in SUMMED_STATS.items()}
    cols["p_high"] = ",".join(f"{s['p_high']:.4f}" for s in stats if "p_high" in s)
    return cols


def _inputs(exp: Experiment, condition_name: str) -> dict:
    row = {
        "scenario": exp.scenario.name,
        "condition": condition_name,
        "index": exp.index,
        "seed": exp.seed,
        "inattentive": ",".join(v.id for v in exp.vehicles if v.inattentive),
        "n_vehicles": len(exp.vehicles),
    }
    for v in exp.vehicles:
        row[f"speed_{v.id}"] = v.speed
    for k, val in exp.values.items():
        if k.startswith("controller."):
            row[k] = val
    return row


def run_experiment(
    exp: Experiment,
    condition_name: str,
    out_dir: Path | None = None,
    keep_result: bool = False,
    gui: bool = False,
) -> Outcome:
    """Run one experiment and return its :class:`Outcome`. A SUMO or controller
    failure is recorded in the row's ``error``; it does not raise."""
    sc = exp.scenario
    row = _inputs(exp, condition_name)
    out = Outcome(row)
    t0 = time.perf_counter()
    try:
        j = experiment_junction(exp, condition_name)
        specs, drivers = build_vehicles(exp, condition_name)
        opts = SessionOptions(
            step_length=sc.step_length,
            seed=exp.seed,
            out_dir=out_dir,
            gui=gui,
            fcd_output=sc.fcd and out_dir is not None,
            tripinfo_output=sc.tripinfo and out_dir is not None,
        )
        res = run(
            j, specs, RunConfig(time_limit=sc.time_limit, options=opts, record_trajectories=True)
        )
        row.update(
            {
                "collided": bool(res.collisions),
                "collisions": len(res.collisions),
                "sumo_collisions": len(res.sumo_collisions),
                "sumo_agrees": res.sumo_agrees,
                "max_time_to_destination": res.max_time_to_destination,
                "timeout": res.timeout,
                "faults": len(res.faults),
                "braid": executed_braid(res, j, exp.vehicles[0].id),
                **controller_columns(drivers),
                "error": "",
            }
        )
        for vid, ttd in res.time_to_destination.items():
            row[f"ttd_{vid}"] = ttd
        if sc.trajectories:  # stored beside the row by the sweep (outputs.trajectories)
            out.trajectories = res.trajectories
        if keep_result:
            out.result, out.junction = res, j
    except Exception as exc:  # recorded, the sweep goes on
        row.update(
            {
                "collided": None,
                "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(limit=3),
            }
        )
    row["wall_time"] = time.perf_counter() - t0
    return out
