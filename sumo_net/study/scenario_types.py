"""The data of a validated scenario file: its sections as frozen values
(:class:`NetworkSpec`, :class:`VehicleTypeSpec`, :class:`VehicleEntry`,
:class:`FlowEntry`, :class:`Setup`), the allowed names, the error a problem
raises and the seed of one experiment."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

from ..pedestrians import DEFAULT_WALKING_SPEED

TURNS = ("left", "straight", "right")


ARRIVALS = ("poisson", "uniform")


#: SUMO vehicle classes a scenario may name (the road-vehicle ones).
VCLASSES = (
    "passenger",
    "private",
    "taxi",
    "bus",
    "coach",
    "delivery",
    "truck",
    "trailer",
    "emergency",
    "motorcycle",
    "moped",
    "evehicle",
    "custom1",
    "custom2",
)


class ScenarioError(ValueError):
    """A scenario file is not valid; the message names file, key and what is
    allowed (``key`` and ``reason`` hold the two parts)."""

    def __init__(self, message: str, key: str = "", reason: str = "") -> None:
        super().__init__(message)
        self.key = key
        self.reason = reason

    def __reduce__(self):
        # kept whole when a sweep's worker sends it to the parent
        return (type(self), (str(self), self.key, self.reason))


@dataclass(frozen=True)
class NetworkSpec:
    kind: str = "four_way"  # four_way | junction | grid | file
    approach_length: float = 50.0
    lane_width: float = 3.6
    junction_type: str = "priority"
    arms: tuple[tuple[float, ...], ...] = ()  # (heading deg, length m[, lanes])
    path: str = ""  # resolved network file (kind "file")
    junction: str = ""
    unsignalize: bool = False
    routes: tuple[str, ...] = ()  # resolved route files of the user's
    sumocfg: str = ""  # resolved SUMO configuration of the user's
    #: the junctions a network run controls (empty: every unsignalized one)
    junctions: tuple[str, ...] = ()
    # kind "grid" (netgenerate): junctions and their spacing (m); lanes each way on
    # every built kind (four_way, junction, grid)
    rows: int = 3
    columns: int = 3
    spacing: float = 150.0
    lanes: int = 1
    #: a built junction (four_way, junction) with sidewalks and a zebra across every arm
    crossings: bool = False

    @property
    def is_network(self) -> bool:
        """A run over several junctions (``grid``, or ``junctions`` listed);
        a ``file`` network with no junction named is one when it has several
        (decided once it is read: :func:`sumo_net.study.networks.is_network`)."""
        return self.kind == "grid" or bool(self.junctions)


@dataclass(frozen=True)
class RandomTrips:
    """Random trips for a town (SUMO's ``randomTrips.py``): ``trips_per_hour``
    from ``begin`` to ``end`` s (None: the end of the measurement window),
    drawn with ``seed`` (None: the experiment's), at least ``min_distance`` m
    long, from and to the fringe with weight ``fringe_factor``."""

    trips_per_hour: float
    begin: float = 0.0
    end: float | None = None
    seed: int | None = None
    min_distance: float = 0.0
    fringe_factor: float = 1.0


@dataclass(frozen=True)
class VehicleTypeSpec:
    """A vehicle type of the scenario (m, SUMO vehicle class)."""

    id: str = "car"
    length: float = 4.7
    width: float = 1.7
    vclass: str = "passenger"


@dataclass(frozen=True)
class VehicleEntry:
    id: str
    origin: str  # approach edge
    destination: str  # exit edge
    start: float = 0.0  # m, front bumper from the start of the approach lane
    speed: float = 8.0  # m/s: v_high, also the start speed
    inattentive: bool = False
    lane: int | None = None  # approach lane index (default: the rightmost that can)


@dataclass(frozen=True)
class FlowEntry:
    """Demand from one approach edge: ``rate`` veh/h from ``begin`` to ``end`` s
    (None: until the run's window closes), to one exit (``to``) or split by
    ``turns`` ((name, share): left / straight / right or an exit edge id);
    ``speed`` (m/s) is each vehicle's desired speed, drawn uniformly from the
    (low, high) range (None: the approach lane's limit)."""

    id: str
    origin: str
    to: str | None
    turns: tuple[tuple[str, float], ...]
    rate: float
    arrivals: str = "poisson"
    begin: float = 0.0
    end: float | None = None
    speed: tuple[float, float] | None = None
    vtype: str = "car"
    lane: int | None = None
    #: on a network: edges the route must pass, in order
    via: tuple[str, ...] = ()


@dataclass(frozen=True)
class PedestrianEntry:
    """People from one ``[[pedestrians]]`` table: ``rate`` per hour from
    ``begin`` to ``end`` s (None: until the window closes), each walking
    ``across`` a crossing (its SUMO id or, on a built junction, an arm's name;
    either way with equal chance) or from sidewalk edge ``origin`` to
    ``destination``, at a speed drawn uniformly from ``speed`` (m/s)."""

    id: str
    across: str = ""
    origin: str = ""
    destination: str = ""
    rate: float = 0.0
    arrivals: str = "poisson"
    begin: float = 0.0
    end: float | None = None
    speed: tuple[float, float] = DEFAULT_WALKING_SPEED


@dataclass(frozen=True)
class Setup:
    """Everything one experiment runs with, validated (a scenario's base and each
    sweep point have one)."""

    network: NetworkSpec
    vtypes: dict[str, VehicleTypeSpec]
    vehicles: tuple[VehicleEntry, ...]
    flows: tuple[FlowEntry, ...]
    condition: str
    params: dict[str, Any]
    share: float
    control_vtypes: tuple[str, ...]
    seed: int
    time_limit: float | None
    warmup: float
    duration: float | None
    step_length: float
    outputs: dict[str, bool]
    random_trips: RandomTrips | None = None
    pedestrians: tuple[PedestrianEntry, ...] = ()

    @property
    def has_demand(self) -> bool:
        """Flows, random trips or the user's route files insert vehicles (not
        only one-shot cars)."""
        return bool(
            self.flows
            or self.random_trips
            or self.network.routes
            or self.network.sumocfg
            or self.pedestrians
        )


def experiment_seed(name: str, base_seed: int, index: int) -> int:
    """Seed of one experiment: from the scenario's name, base seed and the
    experiment index only, so results do not depend on job count or order."""
    h = hashlib.sha256(f"{name}|{base_seed}|{index}".encode()).digest()
    return int.from_bytes(h[:4], "little") & 0x7FFFFFFF  # SUMO wants a signed 32-bit seed
