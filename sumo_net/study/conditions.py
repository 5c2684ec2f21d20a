"""The registry of experimental conditions: name -> what drives the vehicles.

One entry per condition, and nothing else to touch when one is added: the
scenario validator, the command line (``--condition``, ``braid-junctions
conditions``), the experiment runner and the report all read this registry.
Braid conditions come from :data:`braid_controller.catalogue.BRAID_CONDITIONS`
(one recipe there; the recommended driver, ``braid``, first); SUMO's own
right-of-way models are registered here, each rebuilding the scenario's junction
with its type.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from braid_controller.catalogue import (
    BRAID_CONDITIONS,
    DEFAULT_CONDITION,
    RECOMMENDED,
    configured,
)
from braid_controller.config import draw_p_high
from braid_controller.observation import Controller
from braid_controller.policy import BraidController

from ..specs import SumoNative


@dataclass(frozen=True)
class VehicleContext:
    """What a condition needs to build one vehicle's controller: its desired
    speed ``v_high`` (m/s), whether it is inattentive, its index among the
    scenario's vehicles, the experiment's seed and the controller parameters
    the scenario set (``controller.params``: flat names, see
    :func:`braid_controller.recipes.parameter_fields`), which win over the
    condition's own values."""

    v_high: float
    inattentive: bool
    index: int
    seed: int
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Condition:
    """One condition: ``make`` builds a vehicle's driver; ``junction_type``, when
    set, is the SUMO junction type the network is rebuilt with (SUMO's own
    right-of-way models); ``paper``: part of the paper's protocol;
    ``recommended``: the driver to use for real traffic; ``version``: what the
    name runs now (rows and ``run.json`` record it)."""

    name: str
    description: str
    make: Callable[[VehicleContext], Controller | SumoNative]
    junction_type: str | None = None
    paper: bool = False
    recommended: bool = False
    version: str = ""

    @property
    def kind(self) -> str:
        """``"sumo"`` for SUMO's own right-of-way models, else "braid" (any condition
        that drives vehicles with a controller of ours)."""
        return "sumo" if self.junction_type is not None else "braid"


REGISTRY: dict[str, Condition] = {}
#: The condition used when none is named (a scenario's controller.condition, the tools).
DEFAULT = DEFAULT_CONDITION
#: The condition recommended for real traffic (listed first).
RECOMMENDED_CONDITION = RECOMMENDED


def register(condition: Condition) -> Condition:
    """Add a condition (names are unique)."""
    if condition.name in REGISTRY:
        raise ValueError(f"condition {condition.name!r} is already registered")
    REGISTRY[condition.name] = condition
    return condition


def condition(name: str) -> Condition:
    """The registered condition ``name`` (ValueError listing the names if none)."""
    c = REGISTRY.get(name)
    if c is None:
        raise ValueError(f"unknown condition {name!r}; allowed: {', '.join(REGISTRY)}")
    return c


def names() -> tuple[str, ...]:
    """Every registered condition, in registration order (the report's order)."""
    return tuple(REGISTRY)


def version_of(name: str) -> str:
    """What a condition's name runs now ("" when it is not registered)."""
    c = REGISTRY.get(name)
    return c.version if c else ""


def group_of(c: Condition) -> str:
    """Where the condition list shows ``c``: "recommended", "baseline" (SUMO's
    models), "paper" (C1-C5) or "history" (earlier stages of the driver)."""
    if c.recommended:
        return "recommended"
    if c.kind == "sumo":
        return "baseline"
    return "paper" if c.paper else "history"


def kind_of(name: str) -> str:
    """The kind of a condition by name ("braid" or "sumo"; "" when it is not
    registered, e.g. a results file of a condition since removed)."""
    c = REGISTRY.get(name)
    return c.kind if c else ""


def paper_braid_names() -> tuple[str, ...]:
    """The paper's own conditions C1-C5, in the paper's order (the report's
    claims are about them)."""
    return tuple(c.name for c in REGISTRY.values() if c.paper and c.kind == "braid")


def _braid(name: str, ctx: VehicleContext) -> Controller:
    cfg, rec = configured(name, ctx.params)
    p = draw_p_high(ctx.seed, ctx.index, cfg.p_high_range)
    return BraidController(ctx.v_high, p, cfg, rec, inattentive=ctx.inattentive)


def _sumo(ctx: VehicleContext) -> SumoNative:
    return SumoNative(ctx.v_high)


for _name, _bc in BRAID_CONDITIONS.items():
    register(
        Condition(
            _name,
            _bc.description,
            partial(_braid, _name),
            paper=_bc.paper,
            recommended=_name == RECOMMENDED,
            version=_bc.version or _name,
        )
    )

for _jt, _what in (
    ("priority", "major road first, minor road yields"),
    ("right_before_left", "yield to the vehicle from the right"),
    ("allway_stop", "every vehicle stops, then first come first served"),
):
    register(
        Condition(
            f"SUMO-{_jt}",
            f"SUMO's own driver model, junction type {_jt}: {_what}",
            _sumo,
            junction_type=_jt,
            version=f"SUMO-{_jt}",
            paper=True,
        )
    )

#: SUMO's model a driver is compared with when none is named (`capacity`): the
#: priority junction, the type netconvert gives an unsignalized junction
REFERENCE_SUMO = "SUMO-priority"
