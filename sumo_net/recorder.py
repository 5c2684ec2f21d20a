"""What a run records: the trajectory table and the per-step timings, in
preallocated arrays (grown by doubling) rather than lists of per-step arrays, so
that recording costs a few slice assignments per step."""

from __future__ import annotations

import numpy as np
import pandas as pd

#: The trajectory table's columns (units: s, m, rad CCW from east, m/s, m, zone
#: code as in braid_controller.observation, m/s).
COLUMNS = ("time", "vehicle", "x", "y", "heading", "speed", "s", "zone", "command")


class Recorder:
    """Trajectory rows (one per vehicle and step) and step timings of one run.

    ``steps`` is the expected number of steps (the arrays grow past it);
    ``trajectories=False`` keeps the timings only.
    """

    def __init__(self, steps: int, trajectories: bool = True, vehicles: int = 4) -> None:
        self.enabled = trajectories
        self._rows = 0
        cap = max(steps, 1) * max(vehicles, 1) if trajectories else 0
        self._num = np.empty((cap, 7))  # time, x, y, heading, speed, s, command
        self._zone = np.empty(cap, dtype=np.int8)
        self._vehicle = np.empty(cap, dtype=np.int32)  # index into _names
        self._names: list[str] = []
        self._code: dict[str, int] = {}
        self._steps = 0
        self._timing = np.empty((max(steps, 1), 2))  # sumo_step, loop

    def _grow(self, need: int) -> None:
        cap = max(need, 2 * len(self._num))
        for name in ("_num", "_zone", "_vehicle"):
            old = getattr(self, name)
            new = np.empty((cap, *old.shape[1:]), dtype=old.dtype)
            new[: self._rows] = old[: self._rows]
            setattr(self, name, new)

    def codes(self, ids: tuple[str, ...]) -> np.ndarray:
        """Integer codes of vehicle ids (call when the roster changes)."""
        for v in ids:
            if v not in self._code:
                self._code[v] = len(self._names)
                self._names.append(v)
        return np.array([self._code[v] for v in ids], dtype=np.int32)

    def record(
        self,
        t: float,
        codes: np.ndarray,
        pos: np.ndarray,
        heading: np.ndarray,
        speed: np.ndarray,
        s: np.ndarray,
        zone: np.ndarray,
        command: list[float],
    ) -> None:
        """One step's rows: run time ``t`` (s) and the vehicles' states."""
        if not self.enabled:
            return
        n = len(codes)
        a = self._rows
        b = a + n
        if b > len(self._num):
            self._grow(b)
        num = self._num[a:b]
        num[:, 0] = t
        num[:, 1:3] = pos
        num[:, 3] = heading
        num[:, 4] = speed
        num[:, 5] = s
        num[:, 6] = command
        self._zone[a:b] = zone
        self._vehicle[a:b] = codes
        self._rows = b

    def time_step(self, sumo_step: float, loop: float) -> None:
        """Wall times (s) of one step: SUMO's simulationStep and the loop's own work."""
        if self._steps == len(self._timing):
            self._timing = np.concatenate((self._timing, np.empty_like(self._timing)))
        self._timing[self._steps] = sumo_step, loop
        self._steps += 1

    def timing(self) -> dict[str, np.ndarray]:
        t = self._timing[: self._steps]
        return {"sumo_step": t[:, 0].copy(), "loop": t[:, 1].copy()}

    def table(self) -> pd.DataFrame:
        """The trajectory table (columns :data:`COLUMNS`), rows in step order and,
        within a step, in order of departure."""
        r = self._rows
        num = self._num[:r]
        names = np.array(self._names, dtype=object)
        return pd.DataFrame(
            {
                "time": num[:, 0].copy(),
                "vehicle": names[self._vehicle[:r]] if r else np.array([], dtype=object),
                "x": num[:, 1].copy(),
                "y": num[:, 2].copy(),
                "heading": num[:, 3].copy(),
                "speed": num[:, 4].copy(),
                "s": num[:, 5].copy(),
                "zone": self._zone[:r].copy(),
                "command": num[:, 6].copy(),
            }
        )
