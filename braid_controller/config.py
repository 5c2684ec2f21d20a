"""The parameters of the paper's method itself (the parts a condition adds
have their own: see braid_controller.recipes).

Defaults come from a kinematic prototype of the method run before this code
existed (docs/design.md, "Where the paper is silent"); the reason for each value
is given beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ENTROPY_FORMS = ("normalized", "unnormalized")


@dataclass(frozen=True)
class BraidConfig:
    """The paper's method (units: m, s, m/s, rad).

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
    vehicle_length: m, for footprint centres, followers' gaps and bodies.
    after_end: what a rollout does with a vehicle past its path's end: "extend"
        (drives on straight; default, see braid_controller.rollouts) or "stay".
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
    vehicle_length: float = 4.7
    after_end: str = "extend"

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
            (self.vehicle_length > 0, "vehicle_length must be > 0 (m)"),
            (self.after_end in ("extend", "stay"), "after_end must be 'extend' or 'stay'"),
        ]
        for ok, msg in checks:
            if not ok:
                raise ValueError(f"BraidConfig: {msg}")


def draw_p_high(seed: int, vehicle_index: int, p_range: tuple[float, float] = (0.6, 0.8)) -> float:
    """P(v_high) of one vehicle, uniform in ``p_range``, reproducible from the run's
    seed and the vehicle's index (independent of the order controllers are made)."""
    rng = np.random.default_rng([int(seed), int(vehicle_index), 0xB4A1D])
    return float(rng.uniform(*p_range))
