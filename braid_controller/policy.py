"""The entropy-minimising speed policy (paper Sec. V-B) as a per-vehicle
controller, composed from the parts of a :class:`~braid_controller.recipes.Recipe`.

Each call: the schedule says whether to decide (the paper holds the entry speed
in the junction); a decision models the vehicles that matter
(:mod:`~braid_controller.modelling`), forms the belief over braids of each ego
option within the cost bound (:mod:`~braid_controller.budget`,
:mod:`~braid_controller.inference`), adds the objective's terms
(:mod:`~braid_controller.objective`) and picks the cheaper option (ties to
v_high); then the recipe's command filters apply in order
(:mod:`~braid_controller.pass_order`, :mod:`~braid_controller.following`,
:mod:`~braid_controller.dynamics`). :func:`braid_controller.catalogue.make_controller`
builds one for a condition by name.
"""

from __future__ import annotations

import copy
import logging
import math
import time
import zlib
from array import array
from dataclasses import asdict
from functools import partial
from typing import Any

import numpy as np

from .config import BraidConfig
from .decision import Decision, DecisionStats
from .inference import Inference, infer
from .modelling import hypotheses
from .objective import total_cost
from .observation import Observation
from .observers import ACTIVE, FilterStep
from .people_strands import people_view
from .recipes import PAPER, Recipe
from .rollouts import AgentOptions
from .schedule import Verdict
from .step_work import step_work

log = logging.getLogger(__name__)


class BraidController:
    """Braid-inference speed policy of one vehicle (a
    :class:`~braid_controller.observation.Controller` that :meth:`stats` its
    decisions).

    ``v_high`` (m/s): its preferred speed (it starts at it); ``p_high``: its
    P(v_high); ``config``: the paper's method (already set for a condition,
    see :meth:`~braid_controller.recipes.Recipe.configured`); ``recipe``: its
    parts (default: the paper's, C2's); ``inattentive``: w = 1 (the paper's
    C1'-C5' vehicle 1).
    """

    name = "braid"

    def __init__(
        self,
        v_high: float,
        p_high: float,
        config: BraidConfig | None = None,
        recipe: Recipe | None = None,
        *,
        inattentive: bool = False,
    ) -> None:
        if not (math.isfinite(v_high) and v_high > 0):
            raise ValueError(f"v_high must be > 0 m/s, got {v_high!r}")
        if not (0.0 <= p_high <= 1.0):
            raise ValueError(f"p_high must be in [0, 1], got {p_high!r}")
        self.config = config or BraidConfig()
        self.recipe = recipe or PAPER
        self.v_high = float(v_high)
        self.v_low = self.config.v_low_ratio * self.v_high
        self.p_high = float(p_high)
        self.w = 1.0 if inattentive else self.config.w
        self.inattentive = inattentive
        self.sees_true_paths = self.config.true_paths
        self.command = self.v_high
        self.counts = DecisionStats()
        # every decision's (time s, wall ms, vehicles modelled, rollouts, exact) in
        # typed arrays: a run of an hour makes ~170,000 decisions, and a tuple per
        # decision was ~0.2 KB of the memory that grew with the duration
        self._log_t, self._log_ms = array("d"), array("d")
        self._log_k, self._log_r, self._log_x = array("l"), array("q"), array("b")
        self.last: Decision | None = None
        self._v_seen: dict[str, float] = {}
        self._clock = self.recipe.schedule.clock(always_desired=self.w >= 1.0)
        self._filters = self._built_filters()
        #: the runtime reads the car ahead on the route (Observation.ahead) for it
        self.senses_leader = any(getattr(f, "senses_leader", False) for f in self._filters)
        self._ego_id = ""
        self._select, self._infer = _wiring(self.recipe, self.config)

    @property
    def filters(self) -> tuple:
        """The command filters' per-vehicle states, in the order they apply."""
        return tuple(self._filters)

    def what_if(self, recipe: Recipe) -> BraidController:
        """A copy of this controller, as it is now (speeds seen, clock, filters'
        states), under another ``recipe``: for tools that ask what a car would
        have decided otherwise. Its statistics start from this one's and are its
        own."""
        other = copy.copy(self)
        other.recipe = recipe
        other.counts = copy.copy(self.counts)
        other._v_seen = dict(self._v_seen)
        other._log_t, other._log_ms = array("d"), array("d")
        other._log_k, other._log_r, other._log_x = array("l"), array("q"), array("b")
        other._select, other._infer = _wiring(recipe, self.config)
        return other

    def stats(self) -> dict[str, Any]:
        """Plain-data statistics of this controller's run: the decision counts of
        :class:`DecisionStats`, its ``p_high``, and per decision, as numpy
        arrays, its wall time (``decision_time_ms``) and the decision log's
        columns (``decision_columns``: time s, wall ms, vehicles modelled,
        rollouts, exact; the wall times are the same array): an hour's ~170,000
        decisions as tuples were ~30 MB of the end-of-run peak, as arrays ~6 MB."""
        cols = (self._log_t, self._log_ms, self._log_k, self._log_r, self._log_x)
        columns = tuple(np.frombuffer(c, dtype=c.typecode).copy() for c in cols)
        return {
            **asdict(self.counts),
            "held": self._clock.held,
            "p_high": self.p_high,
            "vehicle": self._ego_id,
            "decision_time_ms": columns[1],
            "decision_columns": (*columns[:4], columns[4].astype(bool)),
        }

    def finish(self) -> None:
        """The vehicle has left the network: drop what only driving needed (the
        speeds seen of the others, the last decision), keep the statistics (a
        run of an hour keeps thousands of finished controllers until its end)."""
        self._v_seen = {}
        self.last = None

    def new_junction(self, v_high: float | None = None) -> None:
        """The vehicle has reached the approach of another junction (on a
        network): what it decided about the last one (its last decision, its
        schedule's clock, the filters' states) no longer applies; its statistics
        and the speeds seen of the others stay. ``v_high`` (m/s): its desired
        speed there (the new approach's limit), if it changes."""
        if v_high is not None:
            if not (math.isfinite(v_high) and v_high > 0):
                raise ValueError(f"v_high must be > 0 m/s, got {v_high!r}")
            self.v_high = float(v_high)
            self.v_low = self.config.v_low_ratio * self.v_high
        held = self._clock.held
        self.last = None
        self._clock = self.recipe.schedule.clock(always_desired=self.w >= 1.0)
        self._clock.held = held
        self._filters = self._built_filters()

    def _built_filters(self) -> list:
        """The recipe's command filters for this car, each told its desired
        speed when it asks (``drives_at``: the speed limits' speed factor)."""
        built = [f.build(self.config) for f in self.recipe.filters]
        for f in built:
            if hasattr(f, "drives_at"):
                f.drives_at(self.v_high)
        return built

    def decide(self, obs: Observation) -> float:
        self._ego_id = obs.ego_id
        for vid, v in zip(obs.ids, obs.speed.tolist(), strict=True):
            if v > self._v_seen.get(vid, -1.0):
                self._v_seen[vid] = v
        verdict = self._clock.verdict(obs, self.last)
        if verdict is Verdict.DECIDE:
            self.command = self.choose(obs)
        elif verdict is Verdict.DESIRED:
            self.command = self.v_high
        u = self.command
        if ACTIVE:
            return self._watched(obs, u)
        for f in self._filters:
            u = f(obs, u, self.last)
        return u

    def _watched(self, obs: Observation, u: float) -> float:
        """The command filters with every step shown to the observers."""
        steps = []
        for f in self._filters:
            v = f(obs, u, self.last)
            steps.append(FilterStep(f, u, v))
            u = v
        for o in tuple(ACTIVE):
            o.commanded(self, obs, steps, u)
        return u

    def agents(self, obs: Observation) -> tuple[list[AgentOptions], int]:
        """Path and speed options of every vehicle as the ego models them, and
        the ego's index in that list (:func:`~braid_controller.modelling.hypotheses`)."""
        return hypotheses(
            obs,
            speeds=(self.v_low, self.v_high),
            p_high=self.p_high,
            v_seen=self._v_seen,
            v_low_ratio=self.config.v_low_ratio,
            true_paths=self.sees_true_paths,
        )

    def modelled_agents(self, obs: Observation) -> tuple[list[AgentOptions], int]:
        """The agents a decision models (:meth:`agents`, then the recipe's
        modelling: the interaction set, car-following links) and the ego's
        index among them."""
        agents, k = self.agents(obs)
        return self._select(obs, agents, k)

    def choose(self, obs: Observation) -> float:
        """Make one decision now (whatever the zone and schedule): model the
        vehicles, form the belief of both options, add the objective's terms and
        return the chosen speed (m/s); :attr:`last` keeps the details."""
        t0 = time.perf_counter()
        agents, k = self.modelled_agents(obs)
        angle = obs.movements[obs.own_movement].projection_angle + self.config.tilt
        people = None
        if self.recipe.modelling.people_strands:
            people = people_view(obs, self.config.vehicle_length)
        inf = self._infer(
            agents,
            k,
            angle,
            atlas=step_work(obs.scene).atlas,
            seed=lambda: (zlib.crc32(obs.ego_id.encode()), self.counts.decisions),
            people=people,
        )
        choice = self._record(inf, len(agents))
        ms = (time.perf_counter() - t0) * 1e3
        d = self.last
        self._log_t.append(obs.time)
        self._log_ms.append(ms)
        self._log_k.append(d.modelled)
        self._log_r.append(d.rollouts)
        self._log_x.append(d.exact)
        for o in tuple(ACTIVE):
            o.decided(self, obs, choice)
        return choice

    def _record(self, inf: Inference, modelled: int) -> float:
        """The option the objective picks from belief ``inf``, counted and kept
        in :attr:`last`."""
        cost = total_cost(self.recipe.terms, inf, self.w)
        choice = self.v_low if cost[0] < cost[1] else self.v_high
        c = self.counts
        c.modelled_sum += modelled
        c.modelled_max = max(c.modelled_max, modelled)
        c.decisions += 1
        c.rollouts += inf.rollouts
        c.unclassified += inf.unclassified
        c.chose_low += choice == self.v_low
        if not inf.exact:
            c.approximate += 1
            _warn_budget(modelled, self.recipe.budget.rollout_budget, inf.plan.method)
        speeds = (self.v_low, self.v_high)
        self.last = Decision(
            speeds,
            inf.entropy,
            cost,
            choice,
            inf.rollouts,
            inf.classes,
            inf.belief,
            inf.mass,
            inf.exact,
            modelled,
        )
        return choice


def _wiring(recipe: Recipe, cfg: BraidConfig) -> tuple:
    """What one part needs of another, bound once per controller: the
    modelling's selection and the inference, within the recipe's budget and with
    the rollouts' horizon (s) and vehicle length (m)."""
    m, b = recipe.modelling, recipe.budget
    select = partial(m.select, budget=b, horizon=cfg.horizon, length=cfg.vehicle_length)
    return select, partial(infer, config=cfg, budget=b, ego_risk=m.risk_pairs == "ego")


_WARNED = [False]  # process-local: the budget note is logged once per process


def _warn_budget(vehicles: int, budget: int, approximation: str) -> None:
    """Say once per process (a warning, so that it shows without -v) that
    decisions are being approximated: the results are then not exact braid
    inference, which a user should know."""
    if not _WARNED[0]:
        _WARNED[0] = True
        how = {
            "factored": "an exact core of the most relevant vehicles and pair factors",
            "sample": "sampled rollouts",
        }[approximation]
        log.warning(
            "a decision with %d vehicles exceeds the rollout budget (%d rollouts): such "
            "decisions are approximated by %s from now on (controller.params.rollout_budget, "
            "approximation; approximate_decisions and decisions.csv count them)",
            vehicles,
            budget,
            how,
        )
