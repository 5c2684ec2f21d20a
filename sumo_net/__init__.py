"""The SUMO side: networks (netconvert), junction geometry (sumolib + shapely),
the SUMO session (the one place that calls libsumo / traci), the co-simulation
loop with its vehicles, recorder and collision test; and, in
:mod:`sumo_net.study`, the layer of scenarios, conditions, sweeps, reports and
the command line that uses them."""

from braid_controller.geometry import Polyline

from .build import JUNCTION_TYPES, Arm, build_four_way, build_junction, default_cache_dir
from .errors import NetworkError
from .junction import Junction, LaneSpan, Movement, load_junction
from .unsignalize import unsignalize_net

__all__ = [
    "JUNCTION_TYPES",
    "Arm",
    "Junction",
    "LaneSpan",
    "Movement",
    "NetworkError",
    "Polyline",
    "build_four_way",
    "build_junction",
    "default_cache_dir",
    "load_junction",
    "unsignalize_net",
]
