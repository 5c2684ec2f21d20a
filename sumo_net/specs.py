"""What a user specifies of a run's vehicles: :class:`VehicleSpec` (a vehicle
with its movement and driver), :class:`VehicleType` (SUMO's type) and
:class:`SumoNative` (SUMO's own driver), checked against the junction before
anything starts (the live vehicles are :mod:`sumo_net.fleet`).

Units: m, m/s, m/s^2, s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from braid_controller.observation import Controller

from .junction import Junction, Movement

#: Commands above this (m/s) are refused as absurd, whatever the vehicle type.
MAX_COMMAND = 70.0


@dataclass(frozen=True)
class VehicleType:
    """A SUMO vehicle type (m, m/s, m/s^2). Defaults: the paper's 4.7 x 1.7 car;
    accelerations are SUMO's defaults (used only by SUMO-driven vehicles). Our
    type ids start with ``bj.`` so that they never meet a user's."""

    id: str = "bj.car"
    length: float = 4.7
    width: float = 1.7
    max_speed: float = 50.0
    accel: float = 2.6
    decel: float = 4.5
    emergency_decel: float = 9.0
    min_gap: float = 2.5
    vclass: str = "passenger"


class SumoNative:
    """Leave the vehicle to SUMO's own driver model (speed mode 31), capped at
    ``desired_speed`` (m/s): a baseline on priority / right_before_left /
    allway_stop junctions."""

    name = "sumo"
    sees_true_paths = False

    def __init__(self, desired_speed: float) -> None:
        if not math.isfinite(desired_speed) or desired_speed <= 0:
            raise ValueError(f"SumoNative: desired_speed must be > 0 m/s, got {desired_speed!r}")
        self.desired_speed = float(desired_speed)


#: What drives a vehicle: a controller, SUMO's own model, or (None) SUMO as is.
Driver = Controller | SumoNative | None
#: Drivers for vehicles SUMO inserts on its own (route files):
#: (vehicle id, type id, desired speed m/s) -> driver.
ControllerFactory = Callable[[str, str, float], Controller | SumoNative | None]


@dataclass
class VehicleSpec:
    """One vehicle of an experiment.

    ``movement``: a :class:`Movement` of the junction or ``(from_edge, to_edge)``;
    ``depart_pos``: front-bumper position (m) along the approach lane at
    insertion; ``depart_speed`` (m/s); ``depart`` (s); ``controller``: a
    :class:`~braid_controller.observation.Controller` or :class:`SumoNative`.
    """

    id: str
    movement: Movement | tuple[str, str]
    controller: Controller | SumoNative
    depart_speed: float
    depart_pos: float = 0.0
    depart: float = 0.0
    vtype: VehicleType | None = None


def resolve_movement(junction: Junction, m: Movement | tuple[str, str], vid: str) -> Movement:
    """The junction's movement a spec names (a Movement or (from_edge, to_edge))."""
    if isinstance(m, Movement):
        if m not in junction.movements:
            raise ValueError(
                f"vehicle {vid}: movement {m.id} is not a movement of junction {junction.id}"
            )
        return m
    try:
        from_edge, to_edge = m
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"vehicle {vid}: movement must be a Movement or (from_edge, to_edge), got {m!r}"
        ) from exc
    try:
        return junction.movement(from_edge, to_edge)
    except ValueError as exc:
        raise ValueError(f"vehicle {vid}: {exc}") from exc


def validate_specs(junction: Junction, specs: Sequence[VehicleSpec]) -> list[Movement]:
    """Check every spec against the junction; returns their movements."""
    seen = set()
    resolved = []
    for v in specs:
        if v.id in seen:
            raise ValueError(f"vehicle id {v.id!r} is used twice")
        seen.add(v.id)
        m = resolve_movement(junction, v.movement, v.id)
        approach = m.approach_span
        if not (0.0 <= v.depart_pos <= approach.sumo_length):
            raise ValueError(
                f"vehicle {v.id}: depart_pos {v.depart_pos} m is not on its approach lane "
                f"{approach.lane_id} (allowed: 0 to {approach.sumo_length:g} m)"
            )
        if not (math.isfinite(v.depart_speed) and v.depart_speed >= 0):
            raise ValueError(f"vehicle {v.id}: depart_speed must be >= 0 m/s, got {v.depart_speed}")
        if not (math.isfinite(v.depart) and v.depart >= 0):
            raise ValueError(f"vehicle {v.id}: depart must be >= 0 s, got {v.depart}")
        if not isinstance(v.controller, SumoNative | Controller):
            raise ValueError(
                f"vehicle {v.id}: controller must be SumoNative or a Controller "
                "(decide(obs) -> m/s, name, sees_true_paths), got "
                f"{type(v.controller).__name__}"
            )
        resolved.append(m)
    return resolved


