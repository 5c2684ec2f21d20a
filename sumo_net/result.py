"""The outcome of one co-simulation run (:class:`RunResult`)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .collisions import Collision
from .recorder import TYPES
from .spool import read_grouped


@dataclass(eq=False, kw_only=True)
class RunResult:
    """Everything a run produced; equal inputs give equal results (``wall_time``
    and ``timing`` aside: ``==`` compares everything else, bit for bit)."""

    trajectories: pd.DataFrame
    depart_time: dict[str, float]
    arrival_time: dict[str, float]
    collisions: list[Collision]
    sumo_collisions: list[Collision]
    timeout: bool
    faults: list[dict]
    inputs: dict
    end_time: float
    wall_time: float = field(default=0.0, compare=False)
    #: per-step wall times (s): "sumo_step" (simulationStep alone) and "loop"
    #: (the runtime's own work in that step, controller decisions excluded)
    timing: dict = field(default_factory=dict, compare=False, repr=False)
    #: every vehicle seen: its movement id ("" when its route does not cross the junction)
    movement_of: dict = field(default_factory=dict)
    #: trips not finished at the end, in the network: vehicle -> (due time s, SUMO's
    #: time loss so far s, wait to enter s, route edges)
    unfinished: dict = field(default_factory=dict)
    #: vehicles due but not inserted at the end: vehicle -> (due time s, wait so far s,
    #: route edges)
    waiting: dict = field(default_factory=dict)
    #: where the trajectory table was streamed (then ``trajectories`` is empty; read
    #: it with :meth:`trajectory_chunks` or :meth:`load_trajectories`)
    trajectory_file: Path | None = field(default=None, compare=False)
    #: on a network of junctions: what the run logged per junction
    #: (:class:`sumo_net.network_run.NetworkLog`); None for one junction
    network: object | None = field(default=None, compare=False, repr=False)
    #: (run time s, vehicle) of every teleport SUMO started: a vehicle stuck for
    #: SUMO's time-to-teleport (300 s) jumps ahead on its route, a jam the run
    #: did not resolve (a gridlock in the box, a queue that never moved)
    teleports: list = field(default_factory=list)
    #: what the monitors found (:class:`sumo_net.monitors.MonitorLog`)
    monitors: object | None = field(default=None, compare=False, repr=False)
    #: the people of the run (:class:`sumo_net.people.PeopleLog`): hits, closest
    #: approaches, waits at kerbs
    people: object | None = field(default=None, compare=False, repr=False)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RunResult):
            return NotImplemented
        same = (
            "depart_time",
            "arrival_time",
            "collisions",
            "sumo_collisions",
            "timeout",
            "faults",
            "inputs",
            "end_time",
            "movement_of",
            "unfinished",
            "waiting",
            "teleports",
        )
        return all(getattr(self, k) == getattr(other, k) for k in same) and (
            self.trajectories.equals(other.trajectories)
        )

    __hash__ = None  # type: ignore[assignment]

    def trajectory_chunks(self) -> Iterator[pd.DataFrame]:
        """The trajectory table in chunks, in step order, a step never split
        between two chunks (one chunk when it is in memory): what measures over
        a long run read."""
        if self.trajectory_file is None:
            yield self.trajectories
        else:
            yield from read_grouped(self.trajectory_file, "time", TYPES)

    def load_trajectories(self) -> pd.DataFrame:
        """The whole trajectory table (read back from its file when streamed)."""
        if self.trajectory_file is None:
            return self.trajectories
        chunks = list(self.trajectory_chunks())
        return pd.concat(chunks, ignore_index=True) if chunks else self.trajectories

    @property
    def collided(self) -> bool:
        return bool(self.collisions)

    @property
    def collision_pairs(self) -> set[frozenset[str]]:
        return {frozenset((c.a, c.b)) for c in self.collisions}

    @property
    def sumo_collision_pairs(self) -> set[frozenset[str]]:
        return {frozenset((c.a, c.b)) for c in self.sumo_collisions}

    @property
    def sumo_agrees(self) -> bool:
        """Whether SUMO's own collision report names the same pairs."""
        return self.collision_pairs == self.sumo_collision_pairs

    @property
    def time_to_destination(self) -> dict[str, float]:
        return {v: self.arrival_time.get(v, math.nan) - t for v, t in self.depart_time.items()}

    @property
    def max_time_to_destination(self) -> float:
        """The last vehicle's time to destination (s); NaN if one never arrived."""
        ttd = list(self.time_to_destination.values())
        return float(max(ttd)) if ttd and not any(math.isnan(t) for t in ttd) else math.nan

    def joint_xy(
        self, table: pd.DataFrame | None = None
    ) -> tuple[np.ndarray, list[str], np.ndarray]:
        """The joint trajectory as arrays: ``times`` (T,) s, vehicle ``ids``, and
        front-bumper positions ``xy`` (T, n, 2) m. Before its first sample a vehicle
        is held at it; after its last (it arrived) it drives on along its last
        heading at its last speed, as it would off the network (the same rule the
        rollouts use), so that braids of the executed run are defined throughout.
        ``table``: the trajectory table when the caller has it loaded already."""
        t = self.load_trajectories() if table is None else table
        groups = list(t.groupby("vehicle", sort=False))  # in order of departure
        ids = [vid for vid, _ in groups]
        times = np.unique(t.time.to_numpy())
        xy = np.empty((len(times), len(ids), 2))
        for k, (_, d) in enumerate(groups):
            idx = np.searchsorted(times, d.time.to_numpy())
            xy[idx, k, 0], xy[idx, k, 1] = d.x.to_numpy(), d.y.to_numpy()
            first, last = idx[0], idx[-1]
            xy[:first, k] = xy[first, k]
            if last + 1 < len(times):
                run = (times[last + 1 :] - times[last]) * d.speed.iloc[-1]
                h = d.heading.iloc[-1]
                xy[last + 1 :, k] = xy[last, k] + run[:, None] * [math.cos(h), math.sin(h)]
        return times, ids, xy

    def movement_id(self, vid: str) -> str:
        """The id of vehicle ``vid``'s movement ("" when it has none)."""
        return self.movement_of[vid]

    def collisions_frame(self) -> pd.DataFrame:
        """Every collision, one row per pair at its onset: ``source`` ("ours":
        the footprint test; "sumo": SUMO's own report), ``a``, ``b``, ``time``
        (s), ``x``, ``y`` (m), ``kind``."""
        rows = [
            {"source": source, **c.__dict__}
            for source, found in (("ours", self.collisions), ("sumo", self.sumo_collisions))
            for c in found
        ]
        return pd.DataFrame(rows, columns=["source", "a", "b", "time", "x", "y", "kind"])

    def summary(self) -> dict:
        return {
            "arrived": sum(1 for v in self.depart_time if v in self.arrival_time),
            "vehicles": len(self.depart_time),
            "collisions": len(self.collisions),
            "sumo_collisions": len(self.sumo_collisions),
            "sumo_agrees": self.sumo_agrees,
            "max_time_to_destination": self.max_time_to_destination,
            "timeout": self.timeout,
            "faults": len(self.faults),
        }
