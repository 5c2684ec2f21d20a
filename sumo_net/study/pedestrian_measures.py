"""Measures of the people in a run: their delay (SUMO's time loss of every
walk, mean and p95), their waiting (SUMO's time standing, whose mean gives the
HCM level of service for pedestrians at unsignalized crossings: HCM's delay
there is the wait for a gap), how long they stood at a kerb, vehicles touching
them (ours: a vehicle's body against the person's disc; SUMO's own count
beside it), how close vehicles came and the post-encroachment time (PET: how
soon after one of them left a spot the other reached it, on a 0.5 m grid).

SUMO's time loss of a walk is not zero when nobody waits: on the built
junctions it is about 5 s of a 52 m walk with every driver alike (measured;
where in SUMO's walking model it comes from was not looked into), so compare
delays between drivers, and read the waiting for the level of service.

People count when they set out inside the measurement window (as vehicles
do); the delay is that of those who also arrived.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

from ..people import PeopleLog
from .window import Window

#: HCM (6th ed., exhibit 20-2; 2010, exhibit 19-2) pedestrian level of service
#: at a crossing of an unsignalized junction by the mean delay (s): A <= 5,
#: B <= 10, C <= 20, D <= 30, E <= 45, F above.
PEDESTRIAN_LOS_BOUNDS = (("A", 5.0), ("B", 10.0), ("C", 20.0), ("D", 30.0), ("E", 45.0))
#: A kerb wait longer than this (s) is counted (the issue's target: none at a zebra).
KERB_WAIT_BOUND = 10.0
#: A vehicle's body this close (m) to a person's disc is a close call.
CLOSE_CALL = 0.5
#: A post-encroachment time below this (s) is a conflict (SUMO's SSM threshold
#: for two vehicles, :data:`sumo_net.session.SSM_THRESHOLDS`).
PET_CONFLICT = 2.0

PERSON_COLUMNS = ["id", "depart", "arrival", "duration", "timeLoss", "waitingTime", "routeLength"]


def pedestrian_los(delay: float) -> str:
    """HCM pedestrian level of service of a mean delay (s); "" when unknown."""
    if not math.isfinite(delay):
        return ""
    return next((letter for letter, hi in PEDESTRIAN_LOS_BOUNDS if delay <= hi), "F")


def read_personinfo(path: Path) -> pd.DataFrame:
    """SUMO's ``<personinfo>`` records of a tripinfo file: per person id,
    depart, arrival (s of simulation time) and, summed over its walks,
    duration, timeLoss, waitingTime (s) and routeLength (m)."""
    if not Path(path).is_file():
        return pd.DataFrame(columns=PERSON_COLUMNS)
    rows = []
    for _, e in ET.iterparse(path):
        if e.tag != "personinfo":
            continue
        walks = e.findall("walk")
        row = {"id": e.get("id"), "depart": float(e.get("depart", "nan"))}
        row["arrival"] = max((float(w.get("arrival", "nan")) for w in walks), default=math.nan)
        for col in ("duration", "timeLoss", "waitingTime", "routeLength"):
            row[col] = sum(float(w.get(col, "0")) for w in walks)
        rows.append(row)
        e.clear()
    return pd.DataFrame(rows, columns=PERSON_COLUMNS)


def pedestrian_measures(log: PeopleLog | None, personinfo: pd.DataFrame, window: Window) -> dict:
    """The people's measures of one run (empty when nobody walked)."""
    if log is None and not len(personinfo):
        return {}
    log = log or PeopleLog()
    first = {p: a for p, (a, _) in log.seen.items()}
    inside = {p for p, t in first.items() if window.holds(t)}
    done = personinfo[personinfo.id.isin(inside)]
    loss = done.timeLoss.to_numpy(dtype=float)
    kerb = np.array([log.kerb_wait.get(p, 0.0) for p in sorted(inside)])
    near = np.array([log.closest[p] for p in sorted(inside) if p in log.closest])
    pet = np.array([log.pet[p] for p in sorted(inside) if p in log.pet])
    mean = float(loss.mean()) if len(loss) else math.nan
    wait = float(done.waitingTime.mean()) if len(done) else math.nan
    return {
        "people_entered": len(inside),
        "people_arrived": len(done),
        "ped_delay_mean_s": mean,
        "ped_delay_p95_s": float(np.percentile(loss, 95)) if len(loss) else math.nan,
        "ped_wait_mean_s": wait,
        "ped_los": pedestrian_los(wait),
        "kerb_wait_max_s": float(kerb.max()) if len(kerb) else 0.0,
        "kerb_waits_over_10s": int((kerb > KERB_WAIT_BOUND).sum()),
        # touches are safety counts of the whole run, warm-up included (as
        # vehicle collisions are): a person hit before the window was still hit
        "ped_collisions": len(log.ours()),
        "ped_collisions_sumo": len(log.sumo()),
        "ped_closest_m": float(near.min()) if len(near) else math.nan,
        "ped_close_calls": int((near < CLOSE_CALL).sum()),
        "ped_pet_min_s": float(pet.min()) if len(pet) else math.nan,
        "ped_pet_conflicts": int((pet < PET_CONFLICT).sum()),
    }


def hits_table(log: PeopleLog | None) -> pd.DataFrame:
    """Every vehicle touching a person (ours and SUMO's), one row each."""
    cols = ["vehicle", "person", "time", "x", "y", "speed", "source"]
    hits = log.hits if log is not None else []
    return pd.DataFrame([[getattr(h, c) for c in cols] for h in hits], columns=cols)


def track_table(log: PeopleLog | None) -> pd.DataFrame:
    """Every person's position every half second: time (s), person, x, y (m), speed (m/s)."""
    cols = ["time", "person", "x", "y", "speed"]
    return pd.DataFrame(log.track if log is not None else [], columns=cols)
