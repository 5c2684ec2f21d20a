"""The objective as a sum of named terms (braid_controller.objective)."""

from __future__ import annotations

import numpy as np
import pytest

from braid_controller.budget import Plan
from braid_controller.inference import Inference
from braid_controller.objective import (
    PAPER_OBJECTIVE,
    BraidEntropy,
    CollisionRisk,
    DistanceCost,
    total_cost,
)


def _inference(h=(0.4, 0.9), mass=(0.9, 0.5)) -> Inference:
    return Inference(tuple(h), np.array(mass), Plan("exact", (0, 1, 2)), 10, 3, 0)


def test_the_papers_objective_is_w_cd_plus_one_minus_w_h():
    inf, w = _inference(), 0.05
    cost = total_cost(PAPER_OBJECTIVE, inf, w)
    assert cost == (w * 1.0 + (1 - w) * 0.4, w * 0.0 + (1 - w) * 0.9)  # bit for bit
    assert [t.name for t in PAPER_OBJECTIVE] == ["distance", "entropy"]
    # w = 1: the distance alone, v_high (cost 0) always cheaper
    assert total_cost(PAPER_OBJECTIVE, inf, 1.0) == (1.0, 0.0)


def test_terms_add_in_order_and_the_risk_term_weighs_the_collision_mass():
    inf, w = _inference(), 0.05
    base = total_cost(PAPER_OBJECTIVE, inf, w)
    risky = total_cost((*PAPER_OBJECTIVE, CollisionRisk(risk_weight=2.0)), inf, w)
    assert risky[0] == pytest.approx(base[0] + 2.0 * 0.1)
    assert risky[1] == pytest.approx(base[1] + 2.0 * 0.5)
    assert CollisionRisk(risk_weight=0.0).cost(inf, w) == (0.0, 0.0)
    assert DistanceCost().cost(inf, 0.3) == (0.3, 0.0)
    assert BraidEntropy().cost(inf, 0.0) == (0.4, 0.9)
    with pytest.raises(ValueError, match="risk_weight"):
        CollisionRisk(risk_weight=-1.0)
