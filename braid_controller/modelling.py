"""Who a decision models and what it assumes of them.

:func:`hypotheses` gives every vehicle's path and speed options as the ego
models them; :class:`Modelling` then keeps the ones the ego negotiates with
(the interaction set, :mod:`braid_controller.interaction`) and links
followers to their leaders in the rollouts.

Modelling choices where the paper is silent:

* others' speed options: their v_high is the highest speed seen of them so far
  (everyone starts at v_high), v_low = v_low_ratio * v_high; a vehicle in the
  execution zone holds its current speed (one option);
* others' paths: known once they execute (or always, under C3 / C5); otherwise
  each movement from their approach lane with probability 1/m;
* the ego assumes its own P(v_high) for everyone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

from .budget import Budget
from .interaction import conflict_zones, interaction_set
from .observation import EXECUTION, Observation
from .rollouts import AgentOptions, link_followers, option_count
from .step_work import step_work

INTERACTION_MODES = ("never", "above_budget", "always")


def hypotheses(
    obs: Observation,
    *,
    speeds: tuple[float, float],
    p_high: float,
    v_seen: Mapping[str, float],
    v_low_ratio: float,
    true_paths: bool = False,
) -> tuple[list[AgentOptions], int]:
    """Path and speed options of every vehicle as the ego models them, and the
    ego's index in that list: the ego's own ``speeds`` (v_low, v_high) m/s with
    P(v_high) = ``p_high``; the others' from ``v_seen`` (the highest speed seen
    of each, m/s); with ``true_paths`` the observation's true movements.

    Vehicles with no movement through the junction (SUMO-driven traffic on
    other roads: no approach lane, arc length NaN) are left out."""
    k = obs.ego
    ego_at = 0
    truth = obs.true_movement if true_paths else None
    p = p_high
    out = []
    # every car's path hypotheses as the others see it, once per step for all egos
    seen = step_work(obs.scene).memo("path hypotheses", lambda: _path_hypotheses(obs))
    s_list = step_work(obs.scene).memo("arc lengths", lambda: obs.scene.s.tolist())
    own = ((obs.movements[obs.own_movement], 1.0),)
    for j in range(obs.n):
        if j != k and seen[j] is None:
            continue
        s0 = s_list[j]
        if j == k:
            ego_at = len(out)
        if truth is not None and truth[j] >= 0:
            paths = ((obs.movements[int(truth[j])], 1.0),)
        elif j == k:
            paths = own
        else:
            paths = seen[j]
        if j == k:
            opts = ((speeds[0], 1.0 - p), (speeds[1], p))
        elif obs.zone[j] >= EXECUTION:
            opts = ((float(obs.speed[j]), 1.0),)
        else:
            vh = v_seen.get(obs.ids[j], float(obs.speed[j]))
            opts = ((v_low_ratio * vh, 1.0 - p), (vh, p))
        out.append(AgentOptions(paths, opts, s0, v0=float(obs.speed[j])))
    return out, ego_at


def _path_hypotheses(obs: Observation) -> list:
    """Per vehicle of the scene, its path hypotheses as any other car sees
    it (its movement once revealed, else every movement from its approach
    lane with probability 1/m), or None for a vehicle with no movement
    through the junction (no arc length, or none from its lane)."""
    out: list = []
    known = obs.scene.known_movement.tolist()
    for j, s0 in enumerate(obs.scene.s.tolist()):
        cands = obs.movements_from(obs.approach[j])
        if not math.isfinite(s0) or not cands:
            out.append(None)
        elif known[j] >= 0:
            out.append(((obs.movements[known[j]], 1.0),))
        else:
            out.append(tuple((obs.movements[m], 1.0 / len(cands)) for m in cands))
    return out


@dataclass(frozen=True)
class Modelling:
    """Who a decision models, and how their rollouts move. Defaults: the
    recommended driver's (``braid``); the paper's is :data:`PAPER_MODELLING`.

    interaction: when the interaction set is applied: "always" (every decision;
        then also the rule that drops cars that cannot arrive before the ego
        has passed), "never" (C1-C5: everyone is modelled, since dropping cars
        cost agreement with exact enumeration, EXPERIMENTS.md) or
        "above_budget" (only to decisions whose enumeration would exceed the
        rollout budget, with the first two rules only: kept for studies of the
        paper's method on larger scenes; no recipe uses it).
    follow_in_rollouts: in the rollouts, a vehicle behind another on its
        approach lane follows it (:func:`braid_controller.rollouts.follow_leaders`)
        instead of driving through it at its own constant speed.
    rollout_accel: m/s^2; above 0, every vehicle's rollouts start at its speed
        now and reach the option's speed at this acceleration (slowing down at
        ``rollouts.SLOW_DOWN``). 0 in every recipe (the paper's constant-speed
        rollouts): tried on C6 it helped within one seed's noise, and it was
        tried before braid cars had bounded speed changes (EXPERIMENTS.md,
        "Where C6's delay goes"); kept as the rollouts' half of that pair, for
        the study EXPERIMENTS.md names there.
    risk_pairs: which collisions make an option's collision mass: "all" (the
        paper's P(no collision) of the joint future: any two vehicles meeting)
        or "ego" (only the ego meeting another). The entropy's belief is the
        paper's either way. "all" in every recipe ("ego" made C6 slower,
        EXPERIMENTS.md, same place); kept for studies of a collision-risk term.
    rollout_limits: every vehicle's rollouts drive each lane of their path at
        its speed scaled to the lane's limit (``AgentOptions.limited``; the
        recommended driver's, which keeps the limits: a turn limited below the
        approach is predicted as slow as it will be driven). False in the
        paper's conditions and the history (their junctions' lanes share one
        limit, so it would change nothing there).
    people_strands: the people near the crossings ahead of the ego are strands
        of its braid inference too, with hypotheses of where they walk
        (:mod:`braid_controller.people_strands`), each through its pair with
        the ego. False in the paper's conditions and the history (they have
        no people).
    """

    interaction: str = "always"
    follow_in_rollouts: bool = True
    rollout_accel: float = 0.0
    risk_pairs: str = "all"
    rollout_limits: bool = True
    people_strands: bool = False

    def __post_init__(self) -> None:
        if self.interaction not in INTERACTION_MODES:
            raise ValueError(f"Modelling: interaction must be one of {INTERACTION_MODES}")
        if not (math.isfinite(self.rollout_accel) and self.rollout_accel >= 0):
            raise ValueError("Modelling: rollout_accel must be >= 0 (m/s^2)")
        if self.risk_pairs not in ("all", "ego"):
            raise ValueError("Modelling: risk_pairs must be 'all' or 'ego'")
        if not isinstance(self.people_strands, bool):
            raise ValueError("Modelling: people_strands must be true or false")

    def select(
        self,
        obs: Observation,
        agents: list[AgentOptions],
        ego: int,
        *,
        budget: Budget,
        horizon: float,
        length: float,
    ) -> tuple[list[AgentOptions], int]:
        """The agents the decision models (the interaction set where this
        applies it, then car-following links) and the ego's index among them;
        ``horizon`` (s) and ``length`` (m) as the rollouts'."""
        mode = self.interaction
        if mode == "always" or (mode == "above_budget" and budget.over(option_count(agents))):
            # "above_budget" keeps small scenes (the paper's) as they were
            reach = mode == "always"  # C2-C5 keep the original two rules
            agents, ego = interaction_set(
                agents,
                ego,
                conflict_zones(obs.movements),
                horizon=horizon if reach else math.inf,
                length=length,
            )
        changes: dict = {}  # one copy of each agent for all of them (a decision makes dozens)
        if self.rollout_accel > 0:
            changes["accel"] = self.rollout_accel
        if self.rollout_limits:
            changes["limited"] = True
        if self.follow_in_rollouts:
            agents = link_followers(agents, length, **changes)
        elif changes:
            agents = [replace(ag, **changes) for ag in agents]
        return agents, ego


#: The paper's modelling: every vehicle, constant-speed rollouts (C1-C5).
PAPER_MODELLING = Modelling(interaction="never", follow_in_rollouts=False, rollout_limits=False)
