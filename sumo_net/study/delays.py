"""Delay of every vehicle due in the measurement window, per approach, and
whether the junction is over capacity.

Which vehicles and which delay (docs/design.md, "Measures at saturation"):

* A vehicle is **due** at its intended departure (SUMO's: the depart time of
  its route entry; the time it would have entered the network had there been
  room). The **control delay** population is every vehicle due in the window,
  whether it arrived, is still in the network or still waits to enter at the
  window's end.
* An arrived vehicle's control delay is SUMO's ``timeLoss`` (time lost against
  driving at its desired speed, limited by the lanes' limits, from insertion to
  arrival) plus its ``departDelay`` (the wait to enter the network).
* A vehicle still in the network at the end is counted up to the end
  (censored): SUMO's time loss so far plus its wait to enter.
* A vehicle still waiting to enter at the end has lost all its time since it
  was due: the wait so far.

Censored delays are lower bounds: a jammed junction's true delay is higher
still, never lower. An approach's **backlog** at time t is its vehicles due
by t and not yet arrived (in the network or waiting to enter); an approach is
**saturated** when its backlog grows over the window by more than
:data:`SATURATION_VEHICLES` and more than :data:`SATURATION_SHARE` of its mean
(least-squares slope times the window's length), and its LOS is then F whatever
its delay, as the HCM does when demand exceeds capacity.

Units: s, veh/h, vehicles.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..junction import Junction
from ..result import RunResult
from .window import Window, level_of_service

#: A backlog that grows by more than this many vehicles over the window ...
SATURATION_VEHICLES = 10.0
#: ... and by more than this share of its mean backlog is saturation.
SATURATION_SHARE = 0.25
#: The backlog is sampled every this many s.
BACKLOG_STEP = 1.0

STATUSES = ("arrived", "in_network", "waiting")


def trip_delays(result: RunResult, junction: Junction, tripinfo: pd.DataFrame) -> pd.DataFrame:
    """One row per vehicle SUMO knows of at the end: ``vehicle``, ``approach``
    (its approach edge at the junction, "" when its route does not cross it),
    ``status`` (arrived, in_network, waiting), ``due`` and ``arrival`` (s; inf
    when not arrived), ``time_loss``, ``wait`` and ``delay`` (s, the control
    delay so far). Arrived vehicles first, in tripinfo order."""
    by_id = {m.id: m.from_edge for m in junction.movements}
    approaches = set(junction.approach_edges)

    def approach(vid: str, route: tuple = ()) -> str:
        e = by_id.get(result.movement_of.get(vid, ""))
        return e if e is not None else next((x for x in route if x in approaches), "")

    ti = tripinfo
    arrived = pd.DataFrame(
        {
            "vehicle": ti.id.astype(str),
            "status": "arrived",
            "due": (ti.depart - ti.departDelay).astype(float),
            "arrival": ti.arrival.astype(float),
            "time_loss": ti.timeLoss.astype(float),
            "wait": ti.departDelay.astype(float),
        }
    )
    arrived["delay"] = arrived.time_loss + arrived.wait
    rows = [
        (vid, "in_network", due, math.inf, loss, wait, loss + wait)
        for vid, (due, loss, wait, _) in result.unfinished.items()
    ] + [
        (vid, "waiting", due, math.inf, 0.0, wait, wait)
        for vid, (due, wait, _) in result.waiting.items()
    ]
    rest = pd.DataFrame(rows, columns=list(arrived.columns))
    out = pd.concat([arrived, rest], ignore_index=True) if len(rest) else arrived
    routes = {vid: r[-1] for d in (result.unfinished, result.waiting) for vid, r in d.items()}
    out.insert(1, "approach", [approach(v, routes.get(v, ())) for v in out.vehicle])
    return out


def backlog_growth(trips: pd.DataFrame, window: Window) -> tuple[float, float]:
    """(growth over the window, mean) of the backlog of ``trips`` (vehicles due
    and not yet arrived), sampled every BACKLOG_STEP s: the least-squares slope
    times the window's length, in vehicles."""
    if window.duration <= BACKLOG_STEP:
        return 0.0, 0.0
    t = np.arange(window.start + BACKLOG_STEP / 2, window.end, BACKLOG_STEP)
    due = np.sort(trips.due.to_numpy(dtype=float))
    arr = np.sort(trips.arrival.to_numpy(dtype=float))
    b = np.searchsorted(due, t, side="right") - np.searchsorted(arr, t, side="right")
    slope = np.polyfit(t, b, 1)[0] if len(t) >= 2 else 0.0
    return float(slope * window.duration), float(b.mean())


def _in_window(times: pd.Series, window: Window) -> np.ndarray:
    """A boolean mask of the times in the window (an array, so that an empty
    selection stays a row selection)."""
    return np.fromiter((window.holds(t) for t in times), dtype=bool, count=len(times))


def is_saturated(growth: float, mean: float) -> bool:
    """Whether a backlog that grew by ``growth`` vehicles around a mean of
    ``mean`` is over capacity (see the module)."""
    return growth > max(SATURATION_VEHICLES, SATURATION_SHARE * mean)


def delay_measures(trips: pd.DataFrame, window: Window) -> dict:
    """Control delay (mean, p95, LOS) over the vehicles due in the window, how
    many of them had not arrived, the backlog's growth and the saturation flag."""
    due = trips[_in_window(trips.due, window)]
    d = due.delay.to_numpy(dtype=float)
    growth, mean = backlog_growth(trips, window)
    saturated = is_saturated(growth, mean)
    mean_delay = float(d.mean()) if len(d) else math.nan
    return {
        "vehicles_due": len(due),
        "vehicles_due_unfinished": int((due.status != "arrived").sum()),
        "control_delay_mean_s": mean_delay,
        "control_delay_p95_s": float(np.percentile(d, 95)) if len(d) else math.nan,
        "los_control": "F" if saturated else level_of_service(mean_delay),
        "backlog_growth_veh": growth,
        "saturated": saturated,
    }


def approach_measures(trips: pd.DataFrame, junction: Junction, window: Window) -> dict:
    """Per approach edge (``approach.<edge>.<measure>``): demand (vehicles due
    in the window, veh/h), throughput (arrived in the window, veh/h), control
    delay and LOS, vehicles still waiting to enter at the end, saturation; and
    the worst approach's LOS (``los_control_worst``, ``worst_approach``)."""
    out: dict = {}
    hours = window.duration / 3600.0 if window.duration else math.nan
    worst, worst_key = "", (-1, -math.inf)
    order = "ABCDEF"
    for e in junction.approach_edges:
        mine = trips[trips.approach == e]
        m = delay_measures(mine, window)
        arrived = _in_window(mine.arrival, window)
        p = f"approach.{e}."
        out[p + "demand_veh_h"] = m["vehicles_due"] / hours
        out[p + "throughput_veh_h"] = int(arrived.sum()) / hours
        out[p + "control_delay_mean_s"] = m["control_delay_mean_s"]
        out[p + "los_control"] = m["los_control"]
        out[p + "waiting_end"] = int((mine.status == "waiting").sum())
        out[p + "saturated"] = m["saturated"]
        los = m["los_control"]
        key = (order.index(los) if los else -1, m["control_delay_mean_s"])
        if los and key > worst_key:
            worst, worst_key = e, key
    out["worst_approach"] = worst
    out["los_control_worst"] = out.get(f"approach.{worst}.los_control", "") if worst else ""
    return out
