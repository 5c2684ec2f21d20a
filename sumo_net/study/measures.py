"""The measures a traffic engineer reads, from one run and its measurement
window: throughput against the demand offered, delay and the level of service,
queues, vehicles left in the network, collisions by kind, SSM conflicts and the
braid controllers' decision statistics. Also the per-vehicle tables (SUMO's
tripinfo and SSM conflicts, parsed) with the driver of every vehicle.

Units: s, veh/h, s/veh, vehicles; a measure that cannot be computed is NaN.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..collisions import KINDS
from ..junction import Junction
from ..monitors import monitor_measures
from ..result import RunResult
from ..session import SSM_THRESHOLDS
from .delays import approach_measures, delay_measures, trip_delays, turn_measures
from .pedestrian_measures import pedestrian_measures
from .window import Window, level_of_service

#: A vehicle slower than this (m/s) before the junction is queued.
QUEUE_SPEED = 0.1


def read_tripinfo(path: Path) -> pd.DataFrame:
    """SUMO's tripinfo output as a table: id, depart, arrival (s of simulation
    time), duration, timeLoss (s), routeLength (m), vType."""
    cols = [
        "id",
        "depart",
        "arrival",
        "duration",
        "timeLoss",
        "departDelay",
        "routeLength",
        "vType",
    ]
    if not Path(path).is_file():
        return pd.DataFrame(columns=cols)
    rows = [{c: e.get(c) for c in cols} for _, e in ET.iterparse(path) if e.tag == "tripinfo"]
    df = pd.DataFrame(rows, columns=cols)
    for c in cols[1:-1]:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    return df


def read_ssm(path: Path) -> pd.DataFrame:
    """SUMO's SSM conflicts as a table: ego, foe, begin, end (s), min_ttc,
    pet (s; NaN when not measured), x, y (m: where the PET, else the minimum
    TTC, was measured; NaN when neither was)."""
    cols = ["ego", "foe", "begin", "end", "min_ttc", "pet", "x", "y"]
    if not Path(path).is_file():
        return pd.DataFrame(columns=cols)
    rows = []
    for _, e in ET.iterparse(path):
        if e.tag != "conflict":
            continue
        ttc = e.find("minTTC")
        pet = e.find("PET")
        x, y = _position(pet)
        if math.isnan(x):
            x, y = _position(ttc)
        rows.append(
            {
                "ego": e.get("ego"),
                "foe": e.get("foe"),
                "begin": float(e.get("begin")),
                "end": float(e.get("end")),
                "min_ttc": _value(ttc),
                "pet": _value(pet),
                "x": x,
                "y": y,
            }
        )
        e.clear()
    return pd.DataFrame(rows, columns=cols)


def _position(e) -> tuple[float, float]:
    """(x, y) m of an SSM measure's ``position`` attribute (NaN when absent)."""
    text = e.get("position") if e is not None else None
    try:
        x, y = (float(v) for v in text.split(",")[:2])
    except (AttributeError, ValueError):  # absent, or "NA"
        return math.nan, math.nan
    return x, y


def _value(e) -> float:
    v = e.get("value") if e is not None else None
    try:
        return float(v)
    except (TypeError, ValueError):  # "NA" when the measure had no value
        return math.nan


def _per_1000(count: int, vehicles: int) -> float:
    return 1000.0 * count / vehicles if vehicles else math.nan


def _pairs(df: pd.DataFrame, mask: pd.Series) -> int:
    """Distinct vehicle pairs among the rows ``mask`` (ego and foe both log one)."""
    sub = df[mask]
    return len({frozenset((a, b)) for a, b in zip(sub.ego, sub.foe, strict=True)})


def _per_vehicle(t: pd.DataFrame, value_of: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """(codes, value): each row's vehicle as an integer code and the value its
    vehicle has in ``value_of`` (NaN where none); one dictionary lookup per
    vehicle, not per row."""
    codes, names = pd.factorize(t.vehicle, sort=False)
    per = np.array([value_of.get(v, math.nan) for v in names], dtype=float)
    return codes, per[codes]


def queue_counts(
    result: RunResult, junction: Junction, window: Window | None = None
) -> pd.DataFrame:
    """Vehicles queued (slower than :data:`QUEUE_SPEED` before the junction)
    per approach edge and simulation step, the steps with a queue only:
    columns ``time`` (s), ``edge``, ``queued`` (vehicles). Within ``window``
    when given, else the whole run. Read chunk by chunk (a step is never
    split between chunks)."""
    by_id = {m.id: m for m in junction.movements}
    entry_of = {v: by_id[m].entry_s for v, m in result.movement_of.items() if m in by_id}
    edge_no = {e: i for i, e in enumerate(junction.approach_edges)}
    for m in junction.movements:
        edge_no.setdefault(m.from_edge, len(edge_no))
    edge_of = {v: edge_no[by_id[m].from_edge] for v, m in result.movement_of.items() if m in by_id}
    names = np.array(list(edge_no), dtype=object)  # in code order
    parts = []
    for t in result.trajectory_chunks():
        if t.empty:
            continue
        codes, entry = _per_vehicle(t, entry_of)
        time = t.time.to_numpy(dtype=float)
        q = (t.speed.to_numpy(dtype=float) < QUEUE_SPEED) & (t.s.to_numpy(dtype=float) < entry)
        if window is not None:
            q &= (time > window.start) & (time <= window.end)
        if not q.any():
            continue
        _, edge = _per_vehicle(t[q], edge_of)
        steps, step = np.unique(time[q], return_inverse=True)
        width = len(steps)
        counted, n = np.unique(edge.astype(np.int64) * width + step.reshape(-1), return_counts=True)
        parts.append(
            pd.DataFrame(
                {"time": steps[counted % width], "edge": names[counted // width], "queued": n}
            )
        )
    if not parts:
        return pd.DataFrame({"time": [], "edge": [], "queued": []})
    return pd.concat(parts, ignore_index=True)


def queue_stats(
    result: RunResult, junction: Junction, window: Window
) -> dict[str, tuple[float, float]]:
    """Per approach edge: the most vehicles queued at once during the window,
    and the 95th percentile of the queue over the window's steps (a step
    without a queued vehicle counts 0)."""
    counts = queue_counts(result, junction, window)
    dt = float(result.inputs.get("step_length", 0.1))
    steps = max(int(round(window.duration / dt)), 1) if window.duration else 1
    out: dict[str, tuple[float, float]] = {e: (0.0, 0.0) for e in junction.approach_edges}
    for e, g in counts.groupby("edge", sort=False):
        n = g.queued.to_numpy(dtype=float)
        full = np.concatenate((n, np.zeros(max(steps - len(n), 0))))
        out[e] = (float(n.max()), float(np.percentile(full, 95)))
    return out


def queue_table(result: RunResult, junction: Junction, every: float = 1.0) -> pd.DataFrame:
    """The queue on each approach over the whole run: per ``every`` seconds
    (a bin ending at ``time``, s) the most vehicles queued at once on each
    approach edge (0 where none). Columns ``time``, then one per edge."""
    counts = queue_counts(result, junction)
    edges = list(junction.approach_edges)
    end = float(result.end_time)
    bins = np.arange(every, max(end, every) + every / 2, every)
    table = pd.DataFrame({"time": bins})
    at = np.minimum(np.ceil(counts.time.to_numpy(dtype=float) / every - 1e-9), len(bins)) - 1
    for e in edges:
        mine = (counts.edge == e).to_numpy()
        q = np.zeros(len(bins))
        np.maximum.at(q, at[mine].astype(int).clip(0), counts.queued.to_numpy()[mine])
        table[e] = q.astype(int)
    return table


def junction_exit_times(result: RunResult, junction: Junction) -> dict[str, float]:
    """Per vehicle with a movement: time (s) from its departure until its rear
    has left the junction box (front at exit_s + its length: a measure that does
    not depend on how long the exit edge is); NaN if it never did. Read chunk by
    chunk (in step order, so a vehicle's first such sample is in its first chunk
    that has one)."""
    by_id = {m.id: m for m in junction.movements}
    length = result.inputs.get("vehicle_length", 4.7)
    past_of = {v: by_id[m].exit_s + length for v, m in result.movement_of.items() if m in by_id}
    out: dict[str, float] = {}
    for t in result.trajectory_chunks():
        if t.empty:
            continue
        codes, threshold = _per_vehicle(t, past_of)
        has = ~np.isnan(threshold)
        vehicle = t.vehicle.to_numpy()
        for vid in pd.unique(vehicle[has]):
            out.setdefault(vid, math.nan)
        hit = np.flatnonzero(has & (t.s.to_numpy(dtype=float) >= threshold))
        _, first = np.unique(codes[hit], return_index=True)
        time = t.time.to_numpy(dtype=float)
        for r in hit[np.sort(first)]:
            vid = vehicle[r]
            if math.isnan(out[vid]):
                out[vid] = float(time[r] - result.depart_time[vid])
    return out


@dataclass(frozen=True, kw_only=True)
class RunRecord:
    """What the measures of one run are computed from: the run's ``result`` at
    its ``junction``, the measurement ``window``, SUMO's ``tripinfo`` and
    ``ssm`` tables (None when the SSM device was not on), ``drivers`` (vehicle
    id -> "braid:<condition>" or "sumo:<model>"), the ``demand_veh_h`` offered
    during the window over ``approaches`` approach edges, the braid decisions'
    wall times (ms) and count."""

    result: RunResult
    junction: Junction
    window: Window
    tripinfo: pd.DataFrame
    ssm: pd.DataFrame | None
    drivers: Mapping[str, str]
    demand_veh_h: float
    approaches: int
    decision_times_ms: Iterable[float] = ()
    decisions: int = 0
    #: SUMO's personinfo records (:func:`sumo_net.study.pedestrian_measures.read_personinfo`)
    personinfo: pd.DataFrame | None = None


def measures(rec: RunRecord) -> dict:
    """Every measure of one run (the names are the sweep's result columns)."""
    result, window = rec.result, rec.window
    entered = [v for v, t in result.depart_time.items() if window.holds(t)]
    arrived = [v for v, t in result.arrival_time.items() if window.holds(t)]
    n = len(entered)
    out: dict = {
        "window_start_s": window.start,
        "window_end_s": window.end,
        "demand_veh_h": rec.demand_veh_h,
        "demand_veh_h_per_approach": rec.demand_veh_h / rec.approaches
        if rec.approaches
        else math.nan,
        "vehicles_entered": n,
        "vehicles_arrived": len(arrived),
        "throughput_veh_h": 3600.0 * len(arrived) / window.duration
        if window.duration
        else math.nan,
        "in_network_end": len(result.depart_time) - len(result.arrival_time),
        # a stuck car SUMO teleported: a jam (a gridlock) the run did not resolve
        "teleports": sum(1 for t, _ in result.teleports if window.holds(t)),
    }
    out.update(sumo_delays(rec.tripinfo, arrived))
    trips = trip_delays(result, rec.junction, rec.tripinfo)
    out.update(delay_measures(trips, window))
    out["waiting_to_enter_end"] = len(result.waiting)
    for e, (most, p95) in queue_stats(result, rec.junction, window).items():
        out[f"queue_max.{e}"] = most
        out[f"queue_p95.{e}"] = p95
    out.update(approach_measures(trips, rec.junction, window))
    out.update(turn_measures(trips, window))
    out.update(safety_measures(rec, n))
    kinds = [rec.drivers.get(v, "sumo") for v in result.depart_time]
    out["braid_vehicles"] = sum(k.startswith("braid") for k in kinds)
    out["sumo_vehicles"] = len(kinds) - out["braid_vehicles"]
    out.update(decision_measures(rec))
    out.update(monitor_measures(result.monitors))
    if rec.personinfo is not None:
        out.update(pedestrian_measures(result.people, rec.personinfo, window))
    exits = [x for x in junction_exit_times(result, rec.junction).values()]
    out["max_time_to_junction_exit"] = (
        float(max(exits)) if exits and not any(math.isnan(x) for x in exits) else math.nan
    )
    return out


def sumo_delays(tripinfo: pd.DataFrame, arrived: list[str]) -> dict:
    """SUMO's own delay statistics of the vehicles that arrived in the window
    (mean and p95 of ``timeLoss``, its LOS, the mean wait to enter): what
    SUMO's tripinfo says. The control delay of every vehicle due in the window,
    arrived or not, is :func:`~sumo_net.study.delays.delay_measures`."""
    out: dict = {}
    loss = tripinfo.timeLoss[tripinfo.id.isin(arrived)].to_numpy(dtype=float)
    out["delay_mean_s"] = float(loss.mean()) if len(loss) else math.nan
    out["delay_p95_s"] = float(np.percentile(loss, 95)) if len(loss) else math.nan
    out["los"] = level_of_service(out["delay_mean_s"])
    wait = tripinfo.departDelay[tripinfo.id.isin(arrived)].to_numpy(dtype=float)
    out["depart_delay_mean_s"] = float(wait.mean()) if len(wait) else math.nan
    return out


def safety_measures(rec: RunRecord, n: int) -> dict:
    """Collisions by kind (ours and SUMO's) and SSM conflicts, per 1,000 of the
    ``n`` vehicles that entered in the window."""
    out: dict = {}
    window, ssm = rec.window, rec.ssm
    for label, found in (
        ("collisions_per_1000", rec.result.collisions),
        ("sumo_collisions_per_1000", rec.result.sumo_collisions),
    ):
        inside = [c for c in found if window.holds(c.time)]
        for kind in KINDS:
            out[f"{label}.{kind}"] = _per_1000(sum(c.kind == kind for c in inside), n)
    if ssm is not None and len(ssm):
        w = ssm.begin.map(window.holds)
        out["ssm_ttc_per_1000"] = _per_1000(
            _pairs(ssm, w & (ssm.min_ttc < SSM_THRESHOLDS["TTC"])), n
        )
        out["ssm_pet_per_1000"] = _per_1000(_pairs(ssm, w & (ssm.pet < SSM_THRESHOLDS["PET"])), n)
    else:
        out["ssm_ttc_per_1000"] = out["ssm_pet_per_1000"] = 0.0 if ssm is not None else math.nan
    return out


def decision_measures(rec: RunRecord) -> dict:
    """Decisions per simulated second and the decision wall-time quantiles (ms)."""
    out: dict = {}
    sim = rec.result.end_time
    out["decisions_per_s"] = rec.decisions / sim if sim > 0 else math.nan
    dt = np.asarray(rec.decision_times_ms, dtype=float)
    for q, name in ((50, "p50"), (99, "p99")):
        out[f"decision_time_ms.{name}"] = float(np.percentile(dt, q)) if len(dt) else math.nan
    out["decision_time_ms.max"] = float(dt.max()) if len(dt) else math.nan
    return out
