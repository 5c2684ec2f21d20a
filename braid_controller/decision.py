"""The record of a controller's decisions: the last one in full, running counts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class DecisionStats:
    """Running counts of one controller: decisions made, rollouts built, rollouts
    whose braid could not be computed (each kept as its own outcome)."""

    decisions: int = 0
    rollouts: int = 0
    unclassified: int = 0
    chose_low: int = 0
    approximate: int = 0  # decisions approximated (over the budget: braid_controller.budget)
    modelled_sum: int = 0  # vehicles modelled, summed over decisions
    modelled_max: int = 0  # the most vehicles one decision modelled


@dataclass
class Decision:
    """One decision's details (for inspection, the command filters and tests):
    ``speeds`` (m/s) of the ego's options (low, high), their ``entropy`` (nats)
    and ``cost`` (the objective), the ``choice`` (m/s)."""

    speeds: tuple[float, float]
    entropy: tuple[float, float]
    cost: tuple[float, float]
    choice: float
    rollouts: int = 0
    classes: int = 0
    #: bel[u, b] of an exact decision (None when approximated: see mass)
    belief: np.ndarray | None = field(default=None, repr=False)
    #: collision-free mass of each option (1 - its collision mass)
    mass: np.ndarray | None = field(default=None, repr=False)
    exact: bool = True  # every option combination enumerated
    modelled: int = 0  # vehicles modelled, the ego included

    @property
    def risk(self) -> float:
        """The collision mass of the chosen option."""
        return float(1.0 - self.mass[self.speeds.index(self.choice)])


def risk_of(last: Decision | None) -> float:
    """The chosen option's collision mass of decision ``last`` (0 before any)."""
    return 0.0 if last is None else last.risk
