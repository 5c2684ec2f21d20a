"""Every braid condition by name: the recommended driver first, then the
paper's C1-C5, then the history (C6-C12); the flat parameter namespace over
every part type; a vehicle's controller for a condition.

Parameters are one flat namespace (``controller.params.<name>`` in a scenario
file): every field of BraidConfig and of every part type has a unique name,
and :meth:`~braid_controller.recipes.Recipe.configured` routes each to the part
that owns it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import Field, fields
from typing import Any

from .budget import Budget
from .config import BraidConfig
from .dynamics import Dynamics
from .following import FollowCap
from .history import HISTORY, BoxOrder, StopLine
from .modelling import Modelling
from .objective import CollisionRisk
from .pass_order import PassOrder
from .policy import BraidController
from .recipes import BRAID, DEFINITIONAL, PAPER_CONDITIONS, Recipe
from .schedule import Schedule

#: The stable name of the driver recommended for real traffic.
RECOMMENDED = "braid"
#: Every braid condition, the recommended one first (the command line's order).
BRAID_CONDITIONS: dict[str, Recipe] = {RECOMMENDED: BRAID, **PAPER_CONDITIONS, **HISTORY}
CONDITIONS = tuple(BRAID_CONDITIONS)
#: The condition a scenario or a tool uses when none is named.
DEFAULT_CONDITION = RECOMMENDED

#: Every part type that has parameters (their field names are the flat
#: namespace beside BraidConfig's).
PART_TYPES: tuple[type, ...] = (
    Schedule,
    Modelling,
    Budget,
    CollisionRisk,
    StopLine,
    BoxOrder,
    PassOrder,
    FollowCap,
    Dynamics,
)


def recipe(condition: str) -> Recipe:
    """The recipe of a braid condition (ValueError listing the names if none)."""
    r = BRAID_CONDITIONS.get(condition)
    if r is None:
        raise ValueError(f"unknown condition {condition!r}; allowed: {', '.join(CONDITIONS)}")
    return r


def parameter_fields() -> dict[str, tuple[type, Field]]:
    """Every parameter a user may set: name -> (the class that owns it, its
    field). BraidConfig's definitional fields are not among them."""
    out: dict[str, tuple[type, Field]] = {}
    for cls in (BraidConfig, *PART_TYPES):
        for f in fields(cls):
            if f.name in out:
                raise TypeError(f"parameter {f.name!r} of {cls.__name__} is not unique")
            if not (cls is BraidConfig and f.name in DEFINITIONAL):
                out[f.name] = (cls, f)
    return out


def check_params(params: Mapping[str, Any]) -> None:
    """ValueError naming the parameter or its owner's rule when ``params`` has an
    unknown name or a value its owner rejects (each owner built with its own)."""
    known = parameter_fields()
    bad = sorted(set(params) - known.keys())
    if bad:
        raise ValueError(f"unknown parameter(s) {bad}; allowed: {', '.join(sorted(known))}")
    for cls in (BraidConfig, *PART_TYPES):
        mine = {k: v for k, v in params.items() if known[k][0] is cls}
        if mine:
            cls(**mine)


def configured(
    condition: str, params: Mapping[str, Any] | None = None
) -> tuple[BraidConfig, Recipe]:
    """A condition's method configuration and recipe with a user's ``params``
    (checked first: :func:`check_params`)."""
    check_params(params or {})
    return recipe(condition).configured(params)


def make_controller(
    condition: str,
    v_high: float,
    p_high: float,
    params: Mapping[str, Any] | None = None,
    *,
    inattentive: bool = False,
) -> BraidController:
    """The controller of one vehicle under a condition of :data:`BRAID_CONDITIONS`
    with a user's ``params`` (flat names: :func:`parameter_fields`), which win
    over the condition's own values but for what defines C1-C5; ``v_high``
    (m/s) its desired speed, ``p_high`` its P(v_high)."""
    cfg, rec = configured(condition, params)
    return BraidController(v_high, p_high, cfg, rec, inattentive=inattentive)
