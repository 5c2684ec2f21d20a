"""Conditions as recipes and the flat parameter namespace (braid_controller.recipes)."""

from __future__ import annotations

import logging

import pytest

from braid_controller.catalogue import (
    BRAID_CONDITIONS,
    PART_TYPES,
    check_params,
    make_controller,
    parameter_fields,
    recipe,
)
from braid_controller.config import BraidConfig, draw_p_high
from braid_controller.history.stop_line import StopLine
from braid_controller.objective import CollisionRisk


def test_conditions_set_what_defines_them():
    cfg = {name: recipe(name).configured()[0] for name in ("C1", "C3", "C4", "C5")}
    assert cfg["C1"].w == 1.0
    assert cfg["C4"].clustering is False
    assert cfg["C5"].true_paths and not cfg["C5"].clustering
    assert cfg["C3"].true_paths and cfg["C3"].clustering
    with pytest.raises(ValueError, match="unknown condition"):
        recipe("C99")
    with pytest.raises(ValueError, match="entropy"):
        BraidConfig(entropy="weird")
    p = draw_p_high(7, 2)
    assert 0.6 <= p <= 0.8 and p == draw_p_high(7, 2) != draw_p_high(7, 3)
    assert make_controller("C2", 8.0, 0.7, inattentive=True).w == 1.0
    # the paper's conditions differ only in what defines them: the same parts
    paper = [r for r in BRAID_CONDITIONS.values() if r.paper]
    assert len(paper) == 5 and len({r.parts() for r in paper}) == 1
    c6 = recipe("C6")
    assert [type(f).__name__ for f in c6.filters] == ["StopLine", "FollowCap"]
    assert [t.name for t in c6.terms] == ["distance", "entropy", "risk"]


def test_a_users_parameters_survive_a_condition_that_sets_them():
    params = {"stop_risk": 0.8, "w": 0.3}
    c6 = make_controller("C6", 8.0, 0.7, params)
    line = next(f for f in c6.recipe.filters if isinstance(f, StopLine))
    risk = next(t for t in c6.recipe.terms if isinstance(t, CollisionRisk))
    assert line.stop_risk == 0.8 and risk.risk_weight == 1.0  # C6's own value
    assert c6.config.w == 0.3
    assert make_controller("C6", 8.0, 0.7).recipe.filters[0].stop_risk == 0.6
    c1 = make_controller("C1", 8.0, 0.7, params)
    assert c1.config.w == 1.0  # w = 1 is what C1 is
    c4 = make_controller("C4", 8.0, 0.7, {"rollout_budget": 100, "decision_period": 2})
    assert c4.recipe.budget.rollout_budget == 100 and c4.recipe.schedule.decision_period == 2
    assert c4.config.clustering is False


def test_a_recipe_sets_values_of_the_method_that_a_user_overrides():
    assert make_controller("C9", 8.0, 0.7).config.v_low_ratio == 0.85
    assert make_controller("C9", 8.0, 0.7, {"v_low_ratio": 0.5}).config.v_low_ratio == 0.5
    assert make_controller("C8", 8.0, 0.7).config.v_low_ratio == BraidConfig().v_low_ratio
    assert make_controller("C2", 8.0, 0.7).config.v_low_ratio == BraidConfig().v_low_ratio
    assert all(not r.method for r in BRAID_CONDITIONS.values() if r.paper)


def test_parameters_are_one_flat_namespace_checked_by_their_owner():
    fields = parameter_fields()
    assert {"w", "rollout_budget", "stop_risk", "risk_weight", "interaction"} <= fields.keys()
    assert "clustering" not in fields and "true_paths" not in fields  # definitional
    assert {cls for cls, _ in fields.values()} <= {BraidConfig, *PART_TYPES}
    with pytest.raises(ValueError, match="unknown parameter"):
        check_params({"stop_risks": 0.5})
    with pytest.raises(ValueError, match="StopLine: stop_risk"):
        check_params({"stop_risk": 1.5})
    with pytest.raises(ValueError, match="Budget: approximation"):
        check_params({"approximation": "guess"})
    with pytest.raises(ValueError, match="BraidConfig: w"):
        check_params({"w": 2.0})


def test_a_parameter_of_a_part_the_condition_lacks_is_said_once(caplog):
    caplog.set_level(logging.WARNING)
    c2 = make_controller("C2", 8.0, 0.7, {"stop_patience": (0.1, 0.2)})
    make_controller("C2", 8.0, 0.7, {"stop_patience": (0.1, 0.2)})
    assert c2.recipe.filters == ()
    said = [r for r in caplog.records if "stop_patience has no effect" in r.getMessage()]
    assert len(said) <= 1  # once per process (an earlier test may have said it)
