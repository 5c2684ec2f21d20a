"""What a controller sees and what it returns: plain data, no simulator handle.

The co-simulation runtime (``sumo_net.runtime``) builds one :class:`Scene` per
step and one :class:`Observation` (the scene from one vehicle's seat) per
controlled vehicle, and calls its controller's ``decide``; the controller returns
a speed (m/s). Because nothing here refers to SUMO, the same
controllers can be tested on synthetic observations or driven by another
simulator.

Conventions: positions are the front-bumper centre (m, network coordinates);
``heading`` is rad, counter-clockwise from +x (east); ``s`` is the arc length (m)
of the front bumper along the vehicle's own movement path; times are s since the
run started.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .geometry import PathGeometry, movements_from

NEGOTIATION, EXECUTION, DONE = 0, 1, 2
ZONE_NAMES = ("negotiation", "execution", "done")


# not frozen: a frozen dataclass pays object.__setattr__ per field, once per step
@dataclass(slots=True, kw_only=True)
class Scene:
    """The vehicles in the simulation at one step, as every observer sees them
    (one Scene per step, shared by all the step's observations).

    Arrays are indexed by vehicle, in the order of ``ids``. ``known_movement[j]``
    is j's movement index once j is in the execution zone (the paper: paths are
    revealed on entering the junction), else -1. Treat the arrays as read-only.
    """

    time: float  # s since the run started
    ids: tuple[str, ...]
    position: np.ndarray  # (n, 2) m, front bumpers
    heading: np.ndarray  # (n,) rad
    speed: np.ndarray  # (n,) m/s
    s: np.ndarray  # (n,) m along each vehicle's own path (NaN: no path through the junction)
    zone: np.ndarray  # (n,) int: NEGOTIATION, EXECUTION, DONE
    approach: tuple[str, ...]  # (n,) approach lane id of each vehicle (observable)
    known_movement: np.ndarray  # (n,) int, -1 where unknown
    movements: tuple[PathGeometry, ...]  # the junction's paths, movements[k].index == k
    step_length: float = 0.1  # s
    #: (n,) s each vehicle has stood (below ``thresholds.STANDING_SPEED``) at
    #: the head of its approach lane's queue (no car ahead of it before the
    #: box), added up; 0 behind another car: what anyone watching the approach
    #: sees (no message); None: not tracked (zeros)
    waited: np.ndarray | None = None
    #: the people near the junction and its crossings
    #: (:class:`braid_controller.crosswalks.People`); None: no crossings or nobody
    people: object | None = None
    #: what every controller's decision of this step shares, made on first use
    #: (braid_controller.step_work.step_work); None until then
    work: object | None = None


@dataclass(slots=True, kw_only=True)
class Observation:
    """The world as vehicle ``ego`` (an index into the scene's vehicles) sees it
    at one decision: the step's :class:`Scene`, the index (into ``movements``)
    of the ego's own movement and, only for controllers that declare
    ``sees_true_paths`` (conditions C3, C5), everybody's true movement
    (otherwise None). The scene's fields read as the observation's own
    (``obs.position``, ``obs.speed``, ...); use :meth:`known` for the ego's view
    of the movements including its own.
    """

    scene: Scene
    ego: int
    own_movement: int
    true_movement: np.ndarray | None = None
    #: the car ahead on the ego's route as its own sensor reads it, for a
    #: controller that declares ``senses_leader``: (gap m from the ego's front
    #: bumper to that car's rear, its speed m/s); None: not read, or nothing
    #: heading the same way within the sensor's range
    ahead: tuple[float, float] | None = None

    @property
    def time(self) -> float:
        return self.scene.time

    @property
    def ids(self) -> tuple[str, ...]:
        return self.scene.ids

    @property
    def position(self) -> np.ndarray:
        return self.scene.position

    @property
    def heading(self) -> np.ndarray:
        return self.scene.heading

    @property
    def speed(self) -> np.ndarray:
        return self.scene.speed

    @property
    def s(self) -> np.ndarray:
        return self.scene.s

    @property
    def zone(self) -> np.ndarray:
        return self.scene.zone

    @property
    def approach(self) -> tuple[str, ...]:
        return self.scene.approach

    @property
    def known_movement(self) -> np.ndarray:
        return self.scene.known_movement

    @property
    def movements(self) -> tuple[PathGeometry, ...]:
        return self.scene.movements

    @property
    def step_length(self) -> float:
        return self.scene.step_length

    @property
    def ego_id(self) -> str:
        return self.scene.ids[self.ego]

    @property
    def n(self) -> int:
        return len(self.scene.ids)

    def known(self) -> np.ndarray:
        """Movement index per vehicle as the ego may know it (-1: unknown)."""
        k = self.scene.known_movement.copy()
        k[self.ego] = self.own_movement
        return k

    def movements_from(self, approach_lane: str) -> list[int]:
        """Indices of the movements that start on ``approach_lane``."""
        return movements_from(self.scene.movements, approach_lane)


@runtime_checkable
class Controller(Protocol):
    """A per-vehicle speed policy: what the co-simulation runtime reads.

    ``decide`` returns the commanded speed (m/s, finite, >= 0); ``name`` says what
    drove the vehicle (recorded with the run); ``sees_true_paths`` asks for the
    others' true movements in the observation (conditions C3, C5); an optional
    ``senses_leader`` (read with a default of False) asks for
    :attr:`Observation.ahead`, the car ahead on its route.
    """

    name: str
    sees_true_paths: bool

    def decide(self, obs: Observation) -> float: ...


@runtime_checkable
class ReportsStats(Protocol):
    """A controller that also reports plain-data statistics of its run (counts
    and parameters; numbers and strings only), read once when the run ends.
    (Any controller may also have a ``finish()``, called once when its vehicle
    has left the network.)"""

    def stats(self) -> Mapping[str, float | int | str]: ...


class ConstantSpeed:
    """Drive at a fixed desired speed whatever the others do (the paper's C1)."""

    name = "constant"
    sees_true_paths = False

    def __init__(self, speed: float) -> None:
        if not np.isfinite(speed) or speed < 0:
            raise ValueError(f"ConstantSpeed: speed must be finite and >= 0 m/s, got {speed!r}")
        self.speed = float(speed)

    def decide(self, obs: Observation) -> float:
        return self.speed
