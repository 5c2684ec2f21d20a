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
from typing import NamedTuple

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
    ``turn`` (its movement's class there: left, straight, right; "" unknown),
    ``status`` (arrived, in_network, waiting), ``due`` and ``arrival`` (s; inf
    when not arrived), ``time_loss``, ``wait`` and ``delay`` (s, the control
    delay so far). Arrived vehicles first, in tripinfo order."""
    by_id = {m.id: m.from_edge for m in junction.movements}
    turn_of = {m.id: m.turn for m in junction.movements}
    approaches = set(junction.approach_edges)

    def approach(vid: str, route: tuple = ()) -> str:
        e = by_id.get(result.movement_of.get(vid, ""))
        return e if e is not None else next((x for x in route if x in approaches), "")

    # columns built as arrays and one frame made of them: pandas' per-call
    # overhead was most of this in a one-shot run of a handful of trips
    ti = tripinfo
    depart_delay = ti.departDelay.to_numpy(dtype=float)
    loss = ti.timeLoss.to_numpy(dtype=float)
    rest = [
        (vid, "in_network", due, math.inf, lost, wait, lost + wait)
        for vid, (due, lost, wait, _) in result.unfinished.items()
    ] + [
        (vid, "waiting", due, math.inf, 0.0, wait, wait)
        for vid, (due, wait, _) in result.waiting.items()
    ]
    cols = list(zip(*rest, strict=True)) if rest else [()] * 7
    vehicle = ti.id.astype(str).tolist() + list(cols[0])
    routes = {vid: r[-1] for d in (result.unfinished, result.waiting) for vid, r in d.items()}
    return pd.DataFrame(
        {
            "vehicle": vehicle,
            "approach": [approach(v, routes.get(v, ())) for v in vehicle],
            "turn": [turn_of.get(result.movement_of.get(v, ""), "") for v in vehicle],
            "status": ["arrived"] * len(ti) + list(cols[1]),
            "due": _joined(ti.depart.to_numpy(dtype=float) - depart_delay, cols[2]),
            "arrival": _joined(ti.arrival.to_numpy(dtype=float), cols[3]),
            "time_loss": _joined(loss, cols[4]),
            "wait": _joined(depart_delay, cols[5]),
            "delay": _joined(loss + depart_delay, cols[6]),
        }
    )


def _joined(head: np.ndarray, tail: tuple) -> np.ndarray:
    """``head`` followed by the floats ``tail``."""
    return np.concatenate((head, np.asarray(tail, dtype=float)))


def backlog_growth(trips: pd.DataFrame, window: Window) -> tuple[float, float]:
    """(growth over the window, mean) of the backlog of ``trips`` (vehicles due
    and not yet arrived), sampled every BACKLOG_STEP s: the least-squares slope
    times the window's length, in vehicles."""
    return _backlog_growth(
        trips.due.to_numpy(dtype=float), trips.arrival.to_numpy(dtype=float), window
    )


def _backlog_growth(due: np.ndarray, arrival: np.ndarray, window: Window) -> tuple[float, float]:
    if window.duration <= BACKLOG_STEP:
        return 0.0, 0.0
    t = np.arange(window.start + BACKLOG_STEP / 2, window.end, BACKLOG_STEP)
    b = np.searchsorted(np.sort(due), t, side="right") - np.searchsorted(
        np.sort(arrival), t, side="right"
    )
    slope = np.polyfit(t, b, 1)[0] if len(t) >= 2 else 0.0
    return float(slope * window.duration), float(b.mean())


def _in_window(times: np.ndarray, window: Window) -> np.ndarray:
    """:meth:`Window.holds` of every time at once (NaN and inf: outside)."""
    lo, hi = window.start, window.end
    return ((times > lo) | ((times == lo) & (lo == 0.0))) & (times <= hi)


def is_saturated(growth: float, mean: float) -> bool:
    """Whether a backlog that grew by ``growth`` vehicles around a mean of
    ``mean`` is over capacity (see the module)."""
    return growth > max(SATURATION_VEHICLES, SATURATION_SHARE * mean)


class _Trips(NamedTuple):
    """The columns of a trip table the measures read, as arrays (a one-shot run
    has a handful of trips, and pandas' per-call overhead was most of the
    measures' time in the paper's protocol)."""

    due: np.ndarray
    arrival: np.ndarray
    delay: np.ndarray
    status: np.ndarray
    approach: np.ndarray

    @classmethod
    def of(cls, trips: pd.DataFrame) -> _Trips:
        return cls(
            trips.due.to_numpy(dtype=float),
            trips.arrival.to_numpy(dtype=float),
            trips.delay.to_numpy(dtype=float),
            trips.status.to_numpy(dtype=object),
            trips.approach.to_numpy(dtype=object),
        )

    def where(self, mask: np.ndarray) -> _Trips:
        return _Trips(*(c[mask] for c in self))


def delay_measures(trips: pd.DataFrame, window: Window) -> dict:
    """Control delay (mean, p95, LOS) over the vehicles due in the window, how
    many of them had not arrived, the backlog's growth and the saturation flag."""
    return _delay_measures(_Trips.of(trips), window)


def _delay_measures(trips: _Trips, window: Window) -> dict:
    due = _in_window(trips.due, window)
    d = trips.delay[due]
    growth, mean = _backlog_growth(trips.due, trips.arrival, window)
    saturated = is_saturated(growth, mean)
    mean_delay = float(d.mean()) if len(d) else math.nan
    return {
        "vehicles_due": int(due.sum()),
        "vehicles_due_unfinished": int((trips.status[due] != "arrived").sum()),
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
    every = _Trips.of(trips)
    for e in junction.approach_edges:
        mine = every.where(every.approach == e)
        m = _delay_measures(mine, window)
        p = f"approach.{e}."
        out[p + "demand_veh_h"] = m["vehicles_due"] / hours
        out[p + "throughput_veh_h"] = int(_in_window(mine.arrival, window).sum()) / hours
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


#: Movement classes of :func:`turn_measures` (a movement's ``turn``).
TURNS = ("left", "straight", "right", "uturn")


def turn_measures(trips: pd.DataFrame, window: Window) -> dict:
    """Per movement class (``turn.<left|straight|right|uturn>.<measure>``): vehicles
    due in the window, control delay mean and p95 (s) and LOS; a class with no
    vehicle due is left out."""
    out: dict = {}
    every = _Trips.of(trips)
    turn = trips.turn.to_numpy(dtype=object)
    for name in TURNS:
        m = _delay_measures(every.where(turn == name), window)
        if not m["vehicles_due"]:
            continue
        p = f"turn.{name}."
        out[p + "vehicles_due"] = m["vehicles_due"]
        out[p + "control_delay_mean_s"] = m["control_delay_mean_s"]
        out[p + "control_delay_p95_s"] = m["control_delay_p95_s"]
        out[p + "los_control"] = m["los_control"]
    return out
