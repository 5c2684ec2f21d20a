"""Parameters of the braid controller and the paper's conditions C1-C5.

Defaults come from a kinematic prototype of the method run before this code
existed (docs/design.md, "Where the paper is silent"); the reason for each value
is given beside it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class BraidCondition:
    """One experimental condition of the braid controller: what it changes in a
    :class:`BraidConfig` (``w``: None keeps the configured weight), the one-line
    description the command line and the report show, and whether it is one of
    the paper's (run by the paper's protocol)."""

    description: str
    w: float | None
    clustering: bool
    true_paths: bool
    paper: bool = False
    #: None keeps the configured value (see BraidConfig); set by conditions beyond the paper
    risk_weight: float | None = None
    decide_in_box: bool | None = None
    follow_leader: bool | None = None
    follow_in_rollouts: bool | None = None
    interaction: str | None = None
    stop_risk: float | None = None


#: The braid controller's conditions, in the paper's order; adding a condition is
#: one entry here (the study layer's registry picks every entry up).
BRAID_CONDITIONS: dict[str, BraidCondition] = {
    "C1": BraidCondition(
        "braid controller with w = 1 (the paper's C1): its desired speed, others ignored",
        w=1.0,
        clustering=True,
        true_paths=False,
        paper=True,
    ),
    "C2": BraidCondition(
        "braid inference, the paper's full method: inferred paths, outcomes by braid",
        w=None,
        clustering=True,
        true_paths=False,
        paper=True,
    ),
    "C3": BraidCondition(
        "braid inference as C2, with the others' true paths known",
        w=None,
        clustering=True,
        true_paths=True,
        paper=True,
    ),
    "C4": BraidCondition(
        "braid inference as C2 without clustering: every rollout its own outcome",
        w=None,
        clustering=False,
        true_paths=False,
        paper=True,
    ),
    "C5": BraidCondition(
        "braid inference as C4, with the others' true paths known",
        w=None,
        clustering=False,
        true_paths=True,
        paper=True,
    ),
    "C6": BraidCondition(
        "braid inference as C2 for real traffic (not in the paper): car-following "
        "rollouts, a collision-risk term, a stop line when both speeds are risky, "
        "re-deciding inside the junction, never above a safe following speed",
        w=None,
        clustering=True,
        true_paths=False,
        # chosen among 0, 1, 3 and 10 on S1-S3, S3i and a two-left-turners scenario
        # (EXPERIMENTS.md, "A braid condition for turning traffic")
        risk_weight=1.0,
        decide_in_box=True,
        follow_leader=True,
        follow_in_rollouts=True,
        interaction="always",
        # 0.5, 0.6 and 0.7 measured on T2 and T3 (EXPERIMENTS.md, "A braid
        # condition for turning traffic: C6"): 0.6 the best trade of time and timeouts
        stop_risk=0.6,
    ),
}
CONDITIONS = tuple(BRAID_CONDITIONS)
ENTROPY_FORMS = ("normalized", "unnormalized")
INTERACTION_MODES = ("never", "above_budget", "always")
#: How a decision above the rollout budget is made (BraidConfig.approximation).
APPROXIMATIONS = ("sample", "factored")


@dataclass(frozen=True)
class BraidConfig:
    """All knobs of the braid controller (units: m, s, m/s, rad).

    v_low_ratio: v_low = v_low_ratio * v_high (0.5: the prototype's working value;
        0.3 raised C2's S1 collision frequency 0.000 -> 0.069).
    p_high_range: P(v_high) of each agent, drawn uniformly per vehicle from the run's
        seed (the paper: [0.6, 0.8]); an agent assumes its own value for everyone.
    w: weight of the distance cost-to-go against the braid entropy in
        J(u) = w C_d(u) + (1 - w) H_u, with C_d(high) = 0, C_d(low) = 1 (0.05 worked
        in the prototype; 0.5 made nobody ever yield). w = 1 ignores others (C1).
    a, delta: collision sigmoid P(c | d_min) = 1 / (1 + exp(a (d_min - delta))),
        a in 1/m, delta in m (1.0, 3.0; a = 3 made what is left after normalising
        look certain, delta = 5 traded S1 for S2).
    horizon: rollout horizon cap (s): rollouts last until every vehicle could have
        finished its path at its slowest option, at most this (10 s; 20 s and 45 s
        raised S1 collisions to 0.29 and 0.41 in the prototype).
    dt: rollout sample step (s). d_min is exact between samples (linear motion).
    entropy: "normalized" (the belief over braids normalised by its non-collision
        mass; the default) or "unnormalized" (the paper's literal -sum bel log bel,
        which failed from three agents on in the prototype: C2 S2 0.92).
    tilt: added to the ego's projection angle (rad) so that two cars one behind
        the other in a shared lane have distinct projections and "ahead / behind"
        is a crossing (same-lane rule; removing it raised C2 S1 0.00 -> 0.72).
    clustering: True groups rollouts by braid (C2, C3); False makes every rollout
        its own outcome (C4, C5).
    true_paths: the others' true movements are known (C3, C5).
    distance: "centre" (distance between footprint centres, the default: cheap and
        what the prototype used) -- the only option for now.
    after_end: what a rollout does with a vehicle past its path's end: "extend"
        (drives on straight; default, see braid_controller.rollouts) or "stay".
    decision_period: decide every this many calls (simulation steps), holding the
        speed in between (1: every 0.1 s step, the prototype's choice).
    rollout_budget: every combination of the others' options is enumerated
        while they fit this many rollouts (2 x 6^(k-1) for k vehicles, exact)
        and the rollouts times strand pairs fit ten times it (what five cars
        cost: braid_controller.rollouts.fits_budget); above it the decision is
        approximated within that bound (``approximation``). 2592 = k = 5 exact
        (BENCHMARKS.md: about 7-10 ms a decision), so the paper's scenarios
        (k <= 4) are always exact.
    approximation: above the budget, "sample" (the default: combinations of the
        options of the ego and the seven most relevant others drawn by their
        probabilities, the same for both ego speeds, as many as the bound allows,
        with a bias-corrected entropy; any further vehicle through its pair with
        the ego) or "factored" (an exact core of the most relevant vehicles that
        fits the bound, every other vehicle through its pair with the ego); see
        braid_controller.factored. Both cost about the same; sampling agreed more
        often with exact enumeration on recorded flow states up to eight cars,
        the two alike beyond (EXPERIMENTS.md).
    risk_weight: lambda of an explicit collision-risk term, J(u) = w C_d(u) +
        (1 - w) H_u + lambda P_c(u) with P_c(u) the option's collision mass (0: the
        paper's objective, where collisions only lower the entropy's mass).
    decide_in_box: keep deciding in the execution zone (the paper holds the
        entry speed there); a car may then still brake inside the junction.
    follow_leader: never command more than a safe following speed behind the car
        ahead on the own path (stopping distance at 4.5 m/s^2 with a 2.5 m margin).
    follow_in_rollouts: in the rollouts, a vehicle behind another on its approach
        lane follows it (braid_controller.rollouts.follow_leaders) instead of
        driving through it at its own constant speed.
    stop_risk: a chance constraint before the junction: while the chosen option's
        collision mass exceeds this, the car stops before the entry and decides
        again (1: never; braid_controller.policy.BraidController._stop_line).
    stop_patience: (lo, hi) s: how long a car waits at the line, drawn per
        vehicle, before it goes when nothing near the junction moves (so that
        cars waiting for each other do not wait for good; (1, 5) s gave a mean
        delay of 16.9 s at 150 veh/h per approach, (0.2, 1) s 6.6 s).
    interaction: when the interaction set (braid_controller.interaction) is
        applied: "never" (the default: everyone is modelled, since dropping
        cars cost agreement with exact enumeration, EXPERIMENTS.md),
        "above_budget" (only to decisions whose enumeration would exceed
        ``rollout_budget``: the first step's rule) or "always" (then also the
        rule that drops cars that cannot arrive before the ego has passed).
    """

    v_low_ratio: float = 0.5
    p_high_range: tuple[float, float] = (0.6, 0.8)
    w: float = 0.05
    a: float = 1.0
    delta: float = 3.0
    horizon: float = 10.0
    dt: float = 0.2
    entropy: str = "normalized"
    tilt: float = 1e-3
    clustering: bool = True
    true_paths: bool = False
    distance: str = "centre"
    vehicle_length: float = 4.7
    after_end: str = "extend"
    decision_period: int = 1
    rollout_budget: int = 2592
    risk_weight: float = 0.0
    decide_in_box: bool = False
    follow_leader: bool = False
    follow_in_rollouts: bool = False
    interaction: str = "never"
    stop_risk: float = 1.0
    stop_patience: tuple[float, float] = (0.2, 1.0)
    approximation: str = "sample"

    def __post_init__(self) -> None:
        checks = [
            (0.0 < self.v_low_ratio < 1.0, "v_low_ratio must be in (0, 1)"),
            (
                0.0 <= self.p_high_range[0] <= self.p_high_range[1] <= 1.0,
                "p_high_range must be (lo, hi) with 0 <= lo <= hi <= 1",
            ),
            (0.0 <= self.w <= 1.0, "w must be in [0, 1]"),
            (self.a > 0, "a must be > 0 (1/m)"),
            (self.delta >= 0, "delta must be >= 0 (m)"),
            (self.horizon > 0, "horizon must be > 0 (s)"),
            (0 < self.dt <= self.horizon, "dt must be in (0, horizon] (s)"),
            (self.entropy in ENTROPY_FORMS, f"entropy must be one of {ENTROPY_FORMS}"),
            (abs(self.tilt) < 0.1, "tilt must be a small angle (|tilt| < 0.1 rad)"),
            (self.distance == "centre", "distance must be 'centre'"),
            (self.vehicle_length > 0, "vehicle_length must be > 0 (m)"),
            (self.after_end in ("extend", "stay"), "after_end must be 'extend' or 'stay'"),
            (
                isinstance(self.decision_period, int) and self.decision_period >= 1,
                "decision_period must be an integer >= 1 (steps)",
            ),
            (
                isinstance(self.rollout_budget, int) and self.rollout_budget >= 2,
                "rollout_budget must be an integer >= 2 (rollouts)",
            ),
            (self.risk_weight >= 0, "risk_weight must be >= 0"),
            (0.0 <= self.stop_risk <= 1.0, "stop_risk must be in [0, 1]"),
            (
                0.0 <= self.stop_patience[0] <= self.stop_patience[1],
                "stop_patience must be (lo, hi) s with 0 <= lo <= hi",
            ),
            (
                self.interaction in INTERACTION_MODES,
                f"interaction must be one of {INTERACTION_MODES}",
            ),
            (
                self.approximation in APPROXIMATIONS,
                f"approximation must be one of {APPROXIMATIONS}",
            ),
        ]
        for ok, msg in checks:
            if not ok:
                raise ValueError(f"BraidConfig: {msg}")

    def for_condition(self, condition: str, keep: Iterable[str] = ()) -> BraidConfig:
        """This configuration under one of :data:`BRAID_CONDITIONS`. A condition
        sets what defines it (C6: its risk weight, stop line, ...); the fields in
        ``keep`` (the ones a user set) keep this configuration's values, except
        ``w``, ``clustering`` and ``true_paths``, which are what C1-C5 are."""
        c = BRAID_CONDITIONS.get(condition)
        if c is None:
            raise ValueError(f"unknown condition {condition!r}; allowed: {', '.join(CONDITIONS)}")
        keep = set(keep)
        w = self.w if c.w is None else c.w
        extra = {
            k: getattr(c, k)
            for k in (
                "risk_weight",
                "decide_in_box",
                "follow_leader",
                "follow_in_rollouts",
                "interaction",
                "stop_risk",
            )
            if getattr(c, k) is not None and k not in keep
        }
        return replace(self, w=w, clustering=c.clustering, true_paths=c.true_paths, **extra)


def draw_p_high(seed: int, vehicle_index: int, p_range: tuple[float, float] = (0.6, 0.8)) -> float:
    """P(v_high) of one vehicle, uniform in ``p_range``, reproducible from the run's
    seed and the vehicle's index (independent of the order controllers are made)."""
    rng = np.random.default_rng([int(seed), int(vehicle_index), 0xB4A1D])
    return float(rng.uniform(*p_range))
