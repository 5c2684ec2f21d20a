"""What a run records: the trajectory table and the per-step timings.

Each step appends one tuple of references to the arrays the loop already made
(no copies, one list append), and the table is assembled from them at the end:
at a few vehicles per step this costs far less than writing into preallocated
columns (seven slice assignments, ~5 us per step on the benchmark machine).
With a ``spool`` file the steps are assembled and written to it every
``chunk_steps`` steps instead, so that the table does not grow in memory with
its duration (:mod:`sumo_net.spool`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .spool import Spool

#: The trajectory table's columns (units: s, m, rad CCW from east, m/s, m, zone
#: code as in braid_controller.observation, m/s).
COLUMNS = ("time", "vehicle", "x", "y", "heading", "speed", "s", "zone", "command")
#: Column types a spooled table is read back with.
TYPES = {"vehicle": str, "zone": np.int8}


class Recorder:
    """Trajectory rows (one per vehicle and step) and step timings of one run.

    ``trajectories=False`` keeps the timings only. The arrays given to
    :meth:`record` must not be changed afterwards (the loop makes new ones each
    step).
    """

    def __init__(
        self, trajectories: bool = True, spool: Path | None = None, chunk_steps: int = 2000
    ) -> None:
        self.enabled = trajectories
        self.spool = Spool(spool, TYPES) if (trajectories and spool is not None) else None
        self.chunk_steps = chunk_steps
        self._steps: list[tuple] = []
        self._timing: list[tuple[float, float]] = []
        self._names: list[str] = []
        self._code: dict[str, int] = {}

    def codes(self, ids: tuple[str, ...]) -> np.ndarray:
        """Integer codes of vehicle ids (call when the roster changes)."""
        for v in ids:
            if v not in self._code:
                self._code[v] = len(self._names)
                self._names.append(v)
        return np.array([self._code[v] for v in ids], dtype=np.intp)

    def record(
        self,
        t: float,
        codes: np.ndarray,
        command: list[float],
        *,
        pos: np.ndarray,
        heading: np.ndarray,
        speed: np.ndarray,
        s: np.ndarray,
        zone: np.ndarray,
    ) -> None:
        """One step's rows: run time ``t`` (s) and the vehicles' states (arrays in
        roster order: codes from :meth:`codes`, commands m/s, positions m,
        headings rad, speeds m/s, arc lengths m, zones)."""
        if self.enabled:
            self._steps.append((t, codes, pos, heading, speed, s, zone, command))
            if self.spool is not None and len(self._steps) >= self.chunk_steps:
                self.spool.append(self._frame(self._steps))
                self._steps = []

    def time_step(self, sumo_step: float, loop: float) -> None:
        """Wall times (s) of one step: SUMO's simulationStep and the loop's own work."""
        self._timing.append((sumo_step, loop))

    def timing(self) -> dict[str, np.ndarray]:
        t = np.array(self._timing, dtype=float).reshape(-1, 2)
        return {"sumo_step": t[:, 0].copy(), "loop": t[:, 1].copy()}

    def table(self) -> pd.DataFrame:
        """The trajectory table (columns :data:`COLUMNS`), rows in step order and,
        within a step, in order of departure; with a spool, the rest is written
        to it, the file closed, and the table returned is empty."""
        if self.spool is not None:
            self.spool.append(self._frame(self._steps))
            self._steps = []
            self.spool.close()
        return self._frame(self._steps)

    def _frame(self, steps: list[tuple]) -> pd.DataFrame:
        if not steps:
            return pd.DataFrame({c: np.array([], dtype=float) for c in COLUMNS}).astype(
                {"vehicle": object, "zone": np.int8}
            )
        t, codes, pos, heading, speed, s, zone, command = zip(*steps, strict=True)
        pos_all = np.concatenate(pos)
        names = np.array(self._names, dtype=object)
        return pd.DataFrame(
            {
                "time": np.repeat(t, [len(c) for c in codes]),
                "vehicle": names[np.concatenate(codes)],
                "x": pos_all[:, 0],
                "y": pos_all[:, 1],
                "heading": np.concatenate(heading),
                "speed": np.concatenate(speed),
                "s": np.concatenate(s),
                "zone": np.concatenate(zone).astype(np.int8),
                "command": np.concatenate(command).astype(float),
            }
        )
