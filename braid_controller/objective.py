"""What a decision minimises: a sum of named terms, one value per ego speed
option (low, high).

The paper's objective is ``J(u) = w C_d(u) + (1 - w) H_u``
(:data:`PAPER_OBJECTIVE`: :class:`DistanceCost` and :class:`BraidEntropy`); a
condition may add terms (C6 adds :class:`CollisionRisk`). A term is any frozen
object with ``name`` and ``cost(inference, w) -> tuple`` (one float per
option); its fields are its parameters (``controller.params.<field>``). The
option with the lower total wins, ties to v_high.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from .inference import Inference


class Term(Protocol):
    """One term of the objective."""

    name: str

    def cost(self, inference: Inference, w: float) -> tuple[float, ...]:
        """The term's value per ego option (low, high) for the decision's belief
        ``inference`` and distance weight ``w``."""
        ...


@dataclass(frozen=True)
class DistanceCost:
    """``w C_d(u)``: the remaining distance after one decision period,
    normalised between the two options (C_d(low) = 1, C_d(high) = 0)."""

    name = "distance"

    def cost(self, inference: Inference, w: float) -> tuple[float, ...]:
        return (w * 1.0, w * 0.0)


@dataclass(frozen=True)
class BraidEntropy:
    """``(1 - w) H_u``: the entropy (nats) of the belief over braids under
    option u (the paper's uncertainty about the joint future)."""

    name = "entropy"

    def cost(self, inference: Inference, w: float) -> tuple[float, ...]:
        k = 1 - w
        return tuple([k * h for h in inference.entropy])


@dataclass(frozen=True)
class CollisionRisk:
    """``lambda P_c(u)``: an explicit collision-risk term, P_c(u) the option's
    collision mass (an option's weights sum to 1, so what is left of its
    collision-free mass). Without it (the paper) collisions only lower the
    entropy's mass.

    risk_weight: lambda (>= 0; C6: 1, chosen among 0, 1, 3 and 10 on S1-S3, S3i
        and a two-left-turners scenario, EXPERIMENTS.md).
    """

    risk_weight: float = 1.0
    name = "risk"

    def __post_init__(self) -> None:
        if not self.risk_weight >= 0:
            raise ValueError("CollisionRisk: risk_weight must be >= 0")

    def cost(self, inference: Inference, w: float) -> tuple[float, ...]:
        risk = 1.0 - inference.mass
        lam = self.risk_weight
        return tuple([lam * risk[u] for u in range(len(risk))])


#: The paper's objective (Sec. V-B).
PAPER_OBJECTIVE: tuple[Term, ...] = (DistanceCost(), BraidEntropy())


def total_cost(terms: Sequence[Term], inference: Inference, w: float) -> tuple[float, ...]:
    """The objective per ego option: the terms' values added in order (the
    first term's values, then each next one's added to them)."""
    total = list(terms[0].cost(inference, w))
    for term in terms[1:]:
        values = term.cost(inference, w)
        if len(values) != len(total):
            raise ValueError(f"term {term.name!r} gave {len(values)} values, not {len(total)}")
        for u, v in enumerate(values):
            total[u] += v
    return tuple(total)
