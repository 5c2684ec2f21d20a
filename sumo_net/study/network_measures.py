"""The measures of a run on a network of junctions: per junction what a
single-junction run measures (throughput, delay and its level of service,
queues, collisions), and for the whole network travel time, delay, trips
completed and not, collisions per 1,000 vehicles and per million vehicle-km.

A junction's delay is each crossing's time from first reaching the junction's
movement (its approach lane) until its rear has left the box, minus that
distance at the vehicle's free speed (the lane's limit times its speed factor),
for the crossings that cleared the box in the measurement window. Collisions
are put at the controlled junction nearest to where they happened.

Units: s, veh/h, s/veh, vehicles, km; a measure that cannot be computed is NaN.
"""

from __future__ import annotations

import math
from array import array

import numpy as np
import pandas as pd

from ..collisions import KINDS, Collision
from ..monitors import monitor_measures
from ..network import Network
from ..network_run import NetworkLog
from ..session import SSM_THRESHOLDS
from .measures import RunRecord, decision_measures, safety_measures, sumo_delays
from .pedestrian_measures import pedestrian_measures
from .window import Window, level_of_service


def network_measures(rec: RunRecord) -> dict:
    """Every measure of one network run: the network's (flat, the sweep's
    columns) and, under ``junctions``, a dict per junction."""
    result, window = rec.result, rec.window
    network: Network = rec.junction  # type: ignore[assignment]
    log: NetworkLog = result.network  # type: ignore[assignment]
    entered = [v for v, t in result.depart_time.items() if window.holds(t)]
    arrived = [v for v, t in result.arrival_time.items() if window.holds(t)]
    n = len(entered)
    out: dict = {
        "window_start_s": window.start,
        "window_end_s": window.end,
        "junctions_controlled": len(network.junctions),
        "demand_veh_h": rec.demand_veh_h,
        "vehicles_entered": n,
        "vehicles_arrived": len(arrived),
        "trips_completed": len(arrived),
        "trips_not_completed": len(result.unfinished) + len(result.waiting),
        "in_network_end": len(result.unfinished),
        "waiting_to_enter_end": len(result.waiting),
        "throughput_veh_h": 3600.0 * len(arrived) / window.duration
        if window.duration
        else math.nan,
    }
    trips = rec.tripinfo[rec.tripinfo.id.isin(arrived)]
    out["travel_time_mean_s"] = float(trips.duration.mean()) if len(trips) else math.nan
    out.update(sumo_delays(rec.tripinfo, arrived))
    out.pop("los", None)  # a level of service is a junction's, not a network's
    out["teleports"] = sum(1 for t, _ in log.teleports if window.holds(t))
    km = _vehicle_km(log, window)
    out["vehicle_km"] = km
    out.update(safety_measures(rec, n))
    inside = [c for c in result.collisions if window.holds(c.time)]
    out["collisions_per_million_veh_km"] = 1e6 * len(inside) / km if km > 0 else math.nan
    kinds = [rec.drivers.get(v, "sumo") for v in result.depart_time]
    out["braid_vehicles"] = sum(k.startswith("braid") for k in kinds)
    out["sumo_vehicles"] = len(kinds) - out["braid_vehicles"]
    out.update(decision_measures(rec))
    out.update(monitor_measures(result.monitors, per_edge=False))
    if rec.personinfo is not None:
        out.update(pedestrian_measures(result.people, rec.personinfo, window))
    per = junction_measures(
        network, log, result.collisions, result.sumo_collisions, window, ssm=rec.ssm
    )
    worst = max(per, key=lambda j: _finite(per[j]["delay_mean_s"]), default=None)
    out["junction_delay_worst_s"] = per[worst]["delay_mean_s"] if worst else math.nan
    out["junction_worst"] = worst or ""
    out["junctions"] = per
    return out


def _finite(x: float) -> float:
    return x if math.isfinite(x) else -math.inf


def _vehicle_km(log: NetworkLog, window: Window) -> float:
    """Kilometres driven by all vehicles during the window."""
    t = np.frombuffer(log.times, dtype=float) if len(log.times) else np.zeros(0)
    d = np.frombuffer(log.distance, dtype=float) if len(log.distance) else np.zeros(0)
    inside = (t > window.start) & (t <= window.end)
    return float(d[inside].sum()) / 1000.0


def nearest_junction(network: Network, x: float, y: float) -> str:
    """The controlled junction whose centre is nearest to (x, y) (m)."""
    best, d_best = "", math.inf
    for j in network.junctions:
        cx, cy = j.centre(network.net)
        d = (cx - x) ** 2 + (cy - y) ** 2
        if d < d_best:
            best, d_best = j.id, d
    return best


def junction_measures(
    network: Network,
    log: NetworkLog,
    collisions: list[Collision],
    sumo_collisions: list[Collision],
    window: Window,
    *,
    ssm: pd.DataFrame | None = None,
) -> dict[str, dict]:
    """Per controlled junction: crossings that cleared its box in the window,
    their throughput (veh/h), delay (mean, p95, s), level of service, the most
    vehicles queued on its approaches at once, collisions by kind (ours and
    SUMO's, counts) and SSM conflicts (vehicle pairs with TTC < 1.5 s or PET <
    2 s that began in the window; NaN without the SSM device)."""
    table = log.crossing_table()
    done = table[(table.cleared > window.start) & (table.cleared <= window.end)]
    t = np.frombuffer(log.times, dtype=float) if len(log.times) else np.zeros(0)
    inside = (t > window.start) & (t <= window.end)
    out: dict[str, dict] = {}
    for j in network.junctions:
        mine = done[done.junction == j.id]
        delay = mine.delay.to_numpy(dtype=float)
        mean = float(delay.mean()) if len(delay) else math.nan
        q = _series(log.queued.get(j.id))
        m: dict = {
            "crossings": len(mine),
            "throughput_veh_h": 3600.0 * len(mine) / window.duration
            if window.duration
            else math.nan,
            "delay_mean_s": mean,
            "delay_p95_s": float(np.percentile(delay, 95)) if len(delay) else math.nan,
            "los": level_of_service(mean),
            "queue_max": float(q[inside[: len(q)]].max()) if len(q) and inside.any() else 0.0,
        }
        out[j.id] = m
    for label, found in (("collisions", collisions), ("sumo_collisions", sumo_collisions)):
        for j in out.values():
            for kind in KINDS:
                j[f"{label}.{kind}"] = 0
        for c in found:
            if window.holds(c.time):
                out[nearest_junction(network, c.x, c.y)][f"{label}.{c.kind}"] += 1
    _ssm_per_junction(network, ssm, window, out)
    return out


def _ssm_per_junction(network: Network, ssm, window: Window, out: dict[str, dict]) -> None:
    """SSM conflict pairs per junction (nearest to where they were measured)."""
    for j in out.values():
        j["ssm_ttc"] = j["ssm_pet"] = 0 if ssm is not None else math.nan
    if ssm is None or not len(ssm):
        return
    seen: set = set()
    for row in ssm.itertuples(index=False):
        if not window.holds(row.begin) or not math.isfinite(row.x):
            continue
        pair = (frozenset((row.ego, row.foe)), row.begin)
        if pair in seen:  # ego and foe both log one
            continue
        seen.add(pair)
        j = out[nearest_junction(network, row.x, row.y)]
        j["ssm_ttc"] += bool(row.min_ttc < SSM_THRESHOLDS["TTC"])
        j["ssm_pet"] += bool(row.pet < SSM_THRESHOLDS["PET"])


def _series(a: array | None) -> np.ndarray:
    if a is None or not len(a):
        return np.zeros(0)
    return np.frombuffer(a, dtype=np.uint16).astype(float)


def junction_table(per: dict[str, dict]) -> pd.DataFrame:
    """The per-junction measures as a table (one row per junction)."""
    return pd.DataFrame([{"junction": j, **m} for j, m in per.items()])
