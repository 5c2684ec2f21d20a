"""Watching braid controllers: what tools and studies use to see every decision
and every command filter's effect without patching the controller.

An observer subclasses :class:`DecisionObserver` and overrides what it needs;
while it is registered (``with watching(obs): ...``) every
:class:`~braid_controller.policy.BraidController` in this process calls it. With
none registered a controller pays one truth test per call.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any, NamedTuple

from .observation import Observation


class FilterStep(NamedTuple):
    """What one command filter made of the command in one call (m/s)."""

    #: the filter's per-vehicle state (the object ``part.build(config)`` returned)
    filter: Any
    before: float
    after: float


class DecisionObserver:
    """Called by every controller while registered; the methods do nothing here.
    ``controller`` is the calling :class:`~braid_controller.policy.BraidController`
    (typed ``Any`` here: the policy imports this module)."""

    def decided(self, controller: Any, obs: Observation, speed: float) -> None:
        """A braid decision was made (``controller.last`` holds its details);
        ``speed``: the option chosen (m/s), before the command filters."""

    def commanded(
        self,
        controller: Any,
        obs: Observation,
        steps: Sequence[FilterStep],
        speed: float,
    ) -> None:
        """A call ended with command ``speed`` (m/s), after ``steps``: each
        filter's input and output, in order (the first input is the schedule's
        or the decision's command)."""


#: the registered observers (a list mutated in place: the controller holds it)
ACTIVE: list[DecisionObserver] = []


@contextmanager
def watching(*observers: DecisionObserver) -> Iterator[None]:
    """Register ``observers`` for the duration of the ``with`` block."""
    ACTIVE.extend(observers)
    try:
        yield
    finally:
        for o in observers:
            ACTIVE.remove(o)
