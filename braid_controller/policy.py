"""The entropy-minimising speed policy (paper Sec. V-B) as a per-vehicle controller.

Each decision: build the rollouts of every (path hypothesis, speed profile), take
their braids on the ego's projection axis and their d_min, form the belief over
braids for each ego option and pick ``argmin_u w C_d(u) + (1 - w) H_u`` (ties to
v_high). In the execution zone the vehicle holds the speed it entered with.

Modelling choices where the paper is silent (see also BraidConfig):

* others' speed options: their v_high is the highest speed seen of them so far
  (everyone starts at v_high), v_low = v_low_ratio * v_high; a vehicle in the
  execution zone holds its current speed (one option);
* others' paths: known once they execute (or always, under C3 / C5); otherwise
  each movement from their approach lane with probability 1/m;
* the ego assumes its own P(v_high) for everyone.
"""

from __future__ import annotations

import logging
import math
import time
import zlib
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field

import numpy as np

from .belief import entropy
from .config import BraidConfig
from .factored import (
    SAMPLED_VEHICLES,
    choose_core,
    factored_belief,
    pair_beliefs,
    relevance_order,
    sampled_core,
)
from .geometry import shared_for_paths
from .interaction import conflict_zones, interaction_set
from .observation import EXECUTION, Observation
from .rollouts import (
    FOLLOW_GAP,
    AgentOptions,
    PathAtlas,
    fits_budget,
    link_followers,
    option_count,
    option_tables,
)

log = logging.getLogger(__name__)


@dataclass
class DecisionStats:
    """Running counts of one controller: decisions made, rollouts built, rollouts
    whose braid could not be computed (each kept as its own outcome)."""

    decisions: int = 0
    rollouts: int = 0
    unclassified: int = 0
    chose_low: int = 0
    approximate: int = 0  # decisions approximated (over the budget: braid_controller.factored)
    modelled_sum: int = 0  # vehicles modelled, summed over decisions
    modelled_max: int = 0  # the most vehicles one decision modelled


@dataclass
class Decision:
    """The last decision's details (for inspection and tests)."""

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


class BraidController:
    """Braid-inference speed policy of one vehicle (a
    :class:`~braid_controller.observation.Controller` that :meth:`stats` its
    decisions).

    ``v_high`` (m/s): its preferred speed (it starts at it); ``p_high``: its
    P(v_high); ``config``: a :class:`BraidConfig` (already set for a condition, see
    :meth:`BraidConfig.for_condition`); ``inattentive``: w = 1 (the paper's C1'-C5'
    vehicle 1).
    """

    name = "braid"

    def __init__(
        self,
        v_high: float,
        p_high: float,
        config: BraidConfig | None = None,
        *,
        inattentive: bool = False,
    ) -> None:
        if not (math.isfinite(v_high) and v_high > 0):
            raise ValueError(f"v_high must be > 0 m/s, got {v_high!r}")
        if not (0.0 <= p_high <= 1.0):
            raise ValueError(f"p_high must be in [0, 1], got {p_high!r}")
        self.config = config or BraidConfig()
        self.v_high = float(v_high)
        self.v_low = self.config.v_low_ratio * self.v_high
        self.p_high = float(p_high)
        self.w = 1.0 if inattentive else self.config.w
        self.inattentive = inattentive
        self.sees_true_paths = self.config.true_paths
        self.command = self.v_high
        self.counts = DecisionStats()
        #: wall time (ms) of every decision made (for the decision-time measures)
        self.decision_times_ms: list[float] = []
        #: (time s, wall ms, vehicles modelled, rollouts, exact) of every decision
        self.decision_log: list[tuple[float, float, int, int, bool]] = []
        self.last: Decision | None = None
        self._v_seen: dict[str, float] = {}
        self._calls = 0
        # the stop-line chance constraint (stop_risk < 1): see _stop_line
        self._risk = 0.0  # collision mass of the option chosen last
        self._quiet_since: float | None = None
        self._released = False
        self._holding = False
        self._released_at = 0.0
        self._patience_s: float | None = None
        self._patience_rng: np.random.Generator | None = None
        self._ego_id = ""

    def stats(self) -> dict[str, float | int]:
        """Plain-data statistics of this controller's run: the decision counts of
        :class:`DecisionStats`, its ``p_high``, and per decision its wall time and
        its ``decision_log`` row (see :attr:`decision_log`)."""
        return {
            **asdict(self.counts),
            "p_high": self.p_high,
            "vehicle": self._ego_id,
            "decision_time_ms": list(self.decision_times_ms),
            "decision_log": list(self.decision_log),
        }

    def decide(self, obs: Observation) -> float:
        k = obs.ego
        self._ego_id = obs.ego_id
        for vid, v in zip(obs.ids, obs.speed.tolist(), strict=True):
            if v > self._v_seen.get(vid, -1.0):
                self._v_seen[vid] = v
        cfg = self.config
        if obs.zone[k] >= EXECUTION and not cfg.decide_in_box:
            return self._safe(obs, self.command)  # hold the speed the junction was entered with
        if self.w >= 1.0:
            self.command = self.v_high  # C_d alone: the desired speed
            return self._safe(obs, self.command)
        self._calls += 1
        if (self._calls - 1) % self.config.decision_period == 0:
            self.command = self.choose(obs)
        u = self.command
        if cfg.stop_risk < 1.0 and obs.zone[k] < EXECUTION:
            u = self._stop_line(obs, u)
        return self._safe(obs, u)

    def _stop_line(self, obs: Observation, u: float) -> float:
        """``u`` (m/s), or less so as to stop before the junction entry while the
        chosen option's collision mass exceeds ``stop_risk`` (a chance constraint:
        neither speed is safe enough, so wait at the line and decide again).

        Waiting cars can wait for each other for good, so a held car goes once
        the junction has been quiet (:meth:`_quiet`) for its own patience (drawn
        per vehicle, never shared). The quiet starts for every
        waiting car at once, so the one with the least patience goes first, and
        once it moves the others wait again. Two cars whose patience ran out in
        the same step both see the other move within BACK_OFF_WINDOW s: both
        stop again and draw new patience. Otherwise a car that went does not
        stop at the line again."""
        k = obs.ego
        mv = obs.movements[obs.own_movement]
        s = float(obs.s[k])
        if s >= mv.entry_s:
            return u
        if self._released:
            if obs.time - self._released_at > BACK_OFF_WINDOW or not _anyone_moving(obs):
                return u
            # another car went in the same instant: both back off, with new patience
            self._released = False
            self._patience_s = None
        # hysteresis: a car already held at the line needs the risk well below the
        # threshold to go on its own (its estimate hovers around it while others
        # start to move, and two that go at once block each other in the box)
        limit = self.config.stop_risk * (HOLD_FACTOR if self._holding else 1.0)
        if self._risk <= limit:
            self._quiet_since = None
            self._holding = False
            return u
        if self._quiet(obs, mv, s):
            if self._quiet_since is None:
                self._quiet_since = obs.time
            if obs.time - self._quiet_since >= self._patience():
                self._released, self._released_at = True, obs.time
                return u
        else:
            self._quiet_since = None
        stop = math.sqrt(2.0 * FOLLOW_DECEL * max(mv.entry_s - s - STOP_MARGIN, 0.0))
        if stop >= u:
            return u
        self._holding = True  # the line binds: from now on the car is held at it
        return stop

    def _quiet(self, obs: Observation, mv, s: float) -> bool:
        """The ego stands at the line, no car that can meet its path is in the
        junction or moving near it (:func:`_anyone_moving`), and no car's body is
        on the ego's path through it."""
        if float(obs.speed[obs.ego]) >= STOPPED or _anyone_moving(obs):
            return False
        through = mv.exit_s - s + self.config.vehicle_length
        return math.isinf(follow_speed(obs, self.config.vehicle_length, horizon=through))

    def _patience(self) -> float:
        """This vehicle's patience (s), drawn from its own stream (seeded by its id,
        so runs are reproducible) and drawn anew after a back-off."""
        if self._patience_s is None:
            if self._patience_rng is None:
                seed = [zlib.crc32(self._ego_id.encode()), 0x57A7]
                self._patience_rng = np.random.default_rng(seed)
            lo, hi = self.config.stop_patience
            self._patience_s = float(self._patience_rng.uniform(lo, hi))
        return self._patience_s

    def _safe(self, obs: Observation, u: float) -> float:
        """``u`` (m/s), capped at the safe following speed behind the car ahead
        on the own path when ``follow_leader`` is set (else ``u`` itself)."""
        if not self.config.follow_leader or obs.n < 2:
            return u
        v = follow_speed(obs, self.config.vehicle_length)
        return u if v >= u else v

    # -- the method -------------------------------------------------------------

    def agents(self, obs: Observation) -> tuple[list[AgentOptions], int]:
        """Path and speed options of every vehicle as the ego models them, and the
        ego's index in that list.

        Vehicles with no movement through the junction (SUMO-driven traffic on
        other roads: no approach lane, arc length NaN) are left out."""
        k = obs.ego
        ego_at = 0
        known = obs.known()
        truth = obs.true_movement if self.sees_true_paths else None
        p = self.p_high
        out = []
        for j in range(obs.n):
            s0 = float(obs.s[j])
            if j != k and (not math.isfinite(s0) or not obs.movements_from(obs.approach[j])):
                continue
            if j == k:
                ego_at = len(out)
            if truth is not None and truth[j] >= 0:
                paths = ((obs.movements[int(truth[j])], 1.0),)
            elif known[j] >= 0:
                paths = ((obs.movements[int(known[j])], 1.0),)
            else:
                cands = obs.movements_from(obs.approach[j])
                paths = tuple((obs.movements[m], 1.0 / len(cands)) for m in cands)
            if j == k:
                speeds = ((self.v_low, 1.0 - p), (self.v_high, p))
            elif obs.zone[j] >= EXECUTION:
                speeds = ((float(obs.speed[j]), 1.0),)
            else:
                vh = self._v_seen.get(obs.ids[j], float(obs.speed[j]))
                speeds = ((self.config.v_low_ratio * vh, 1.0 - p), (vh, p))
            out.append(AgentOptions(paths, speeds, s0))
        return out, ego_at

    def choose(self, obs: Observation) -> float:
        """Make one decision now (whatever the zone and decision period): build
        the rollouts, the beliefs and entropies of both options, and return the
        chosen speed (m/s); :attr:`last` keeps the details."""
        t0 = time.perf_counter()
        choice = self._decision(obs)
        ms = (time.perf_counter() - t0) * 1e3
        self.decision_times_ms.append(ms)
        d = self.last
        self.decision_log.append((obs.time, ms, d.modelled, d.rollouts, d.exact))
        return choice

    def modelled_agents(self, obs: Observation) -> tuple[list[AgentOptions], int]:
        """The agents a decision models (:meth:`agents`, then the interaction set
        where the configuration applies it, then car-following links) and the
        ego's index among them."""
        cfg = self.config
        agents, k = self.agents(obs)
        if cfg.interaction == "always" or (
            cfg.interaction == "above_budget" and option_count(agents) > cfg.rollout_budget
        ):
            # "above_budget" keeps small scenes (the paper's) as they were
            reach = cfg.interaction == "always"  # C2-C5 keep the original two rules
            agents, k = interaction_set(
                agents,
                k,
                conflict_zones(obs.movements),
                horizon=cfg.horizon if reach else math.inf,
                length=cfg.vehicle_length,
            )
        if cfg.follow_in_rollouts:
            agents = link_followers(agents, cfg.vehicle_length)
        return agents, k

    def _decision(self, obs: Observation) -> float:
        cfg = self.config
        agents, k = self.modelled_agents(obs)
        self.counts.modelled_sum += len(agents)
        self.counts.modelled_max = max(self.counts.modelled_max, len(agents))
        if len(agents) == 1:
            return self._alone()
        angle = obs.movements[obs.own_movement].projection_angle + cfg.tilt
        tab = option_tables(
            agents,
            k,
            angle,
            cfg.horizon,
            cfg.dt,
            cfg.vehicle_length,
            cfg.after_end,
            self._atlas_for(obs.movements),
        )
        if len(agents) == 2:
            # two strands: the pair tables are the exact belief (B_2 is the integers),
            # without sorting crossings into words
            (bel,), classes, unclassified, count = pair_beliefs(
                tab, [1 - k], cfg.a, cfg.delta, cfg.clustering
            )
            h = (entropy(bel[0], cfg.entropy), entropy(bel[1], cfg.entropy))
            mass, exact = bel.sum(axis=1), True
        else:
            exact = fits_budget(tab.sizes, cfg.rollout_budget)
            core, rng = list(range(len(agents))), None
            if not exact:  # over the budget: sampled or factored (braid_controller.factored)
                if cfg.approximation == "factored":
                    core = choose_core(tab.sizes, k, relevance_order(tab), cfg.rollout_budget)
                elif len(agents) > SAMPLED_VEHICLES:  # "sample": the most relevant cars
                    core = sampled_core(relevance_order(tab), k)
                seed = [zlib.crc32(obs.ego_id.encode()), self.counts.decisions]
                rng = np.random.default_rng(seed)
            fb = factored_belief(
                tab,
                core,
                cfg.a,
                cfg.delta,
                cfg.clustering,
                cfg.entropy,
                budget=cfg.rollout_budget,
                rng=rng,
            )
            h, mass = fb.entropy, fb.mass
            bel = fb.core_belief if exact else None
            count, classes, unclassified = fb.rollouts, fb.classes, fb.unclassified
        if not exact:
            self.counts.approximate += 1
            _warn_budget(len(agents), cfg.rollout_budget, cfg.approximation)
        # C_d: remaining distance after one decision period, normalised between
        # the two options (high -> 0, low -> 1)
        cost = (self.w * 1.0 + (1 - self.w) * h[0], self.w * 0.0 + (1 - self.w) * h[1])
        if cfg.risk_weight > 0:  # an option's weights sum to 1: the rest is its collision mass
            risk = 1.0 - mass
            cost = (cost[0] + cfg.risk_weight * risk[0], cost[1] + cfg.risk_weight * risk[1])
        choice = self.v_low if cost[0] < cost[1] else self.v_high
        self._risk = float(1.0 - mass[0 if choice == self.v_low else 1])
        self.counts.decisions += 1
        self.counts.rollouts += count
        self.counts.unclassified += unclassified
        self.counts.chose_low += choice == self.v_low
        speeds = (self.v_low, self.v_high)
        self.last = Decision(speeds, h, cost, choice, count, classes, bel, mass, exact, len(agents))
        return choice

    def _alone(self) -> float:
        """The decision when the ego models nobody else: what the full computation
        gives (one braid class per option, no collision, H = 0 for both, so the
        distance cost picks v_high), without building its two rollouts."""
        self._risk = 0.0
        self.counts.decisions += 1
        self.counts.rollouts += 2
        bel = np.ones((2, 1))
        cost = (self.w, 0.0)
        self.last = Decision(
            (self.v_low, self.v_high), (0.0, 0.0), cost, self.v_high, 2, 1, bel, np.ones(2), True, 1
        )
        return self.v_high

    def _atlas_for(self, movements: tuple) -> PathAtlas:
        """The atlas of the junction's paths, shared per movement tuple."""
        return shared_for_paths(movements, _atlas_of)


def _atlas_of(movements) -> PathAtlas:
    """A junction's :class:`PathAtlas`, after checking that row k is the
    movement with ``index`` k (built once per movement tuple)."""
    bad = next((k for k, m in enumerate(movements) if m.index != k), None)
    if bad is not None:
        raise ValueError(
            f"observation movements must be in index order: movements[{bad}] "
            f"has index {movements[bad].index}"
        )
    return PathAtlas(movements)


#: Braking (m/s^2) of the safe following speed (its margin: FOLLOW_GAP).
FOLLOW_DECEL = 4.5
#: A point of another car's body this close (m) to the own path, laterally, is on
#: it: two half widths (1.8 m cars) so that a body that would touch the ego counts.
ON_PATH = 1.8
#: Where along a car's length (fractions, front to rear) its body is checked.
BODY_POINTS = np.array([0.0, 0.5, 1.0])


def follow_speed(obs: Observation, length: float, horizon: float = 60.0) -> float:
    """The highest speed (m/s) from which the ego can still stop behind the
    nearest part of another car's body ahead of it on its own path, if that car
    braked at the same rate: gap g from the ego's front to that point, the car's
    speed along the path v_l, ``sqrt(v_l^2 + 2 b (g - margin - v_l dt))`` (inf
    when nothing is ahead within ``horizon`` m). Everything comes from the
    observation: front, middle and rear of every car (from its heading and the
    vehicle ``length``) projected on the ego's own path.

    A car crossing the path ahead counts too (an obstacle to stop behind, with
    its speed along the path, about 0): with its front alone a crossing car
    stopped counting once its front had passed, while its rear still blocked
    the path, and the ego drove into its side. Requiring cars to head along the
    path removed C6's timeouts but raised its collisions everywhere
    (EXPERIMENTS.md); the price is that two cars can block each other."""
    path = obs.movements[obs.own_movement].polyline
    me = obs.ego
    h = obs.heading
    back = np.stack((np.cos(h), np.sin(h)), axis=1)[:, None, :] * (BODY_POINTS * length)[:, None]
    body = obs.position[:, None, :] - back  # (n, 3, 2)
    s = path.project(body)  # (n, 3) arc length on the ego's path
    s_me = float(path.project(obs.position[me]))
    near = np.hypot(*np.moveaxis(body - path.point_at(s), -1, 0)) < ON_PATH
    ahead = near & (s > s_me) & (s - s_me < horizon)
    ahead[me] = False
    if not ahead.any():
        return math.inf
    flat = np.flatnonzero(ahead)[np.argmin(s[ahead])]
    j, k = divmod(int(flat), len(BODY_POINTS))
    gap = float(s[j, k]) - s_me
    along = math.cos(float(h[j]) - float(path.heading_at(s[j, k])))
    vl = max(float(obs.speed[j]) * along, 0.0)
    room = gap - FOLLOW_GAP - vl * obs.step_length
    return math.sqrt(max(vl * vl + 2.0 * FOLLOW_DECEL * room, 0.0)) if room > 0 else 0.0


#: Below this speed (m/s) a car counts as standing.
STOPPED = 0.5
#: Where a car waiting at the line stops (m before the junction entry).
STOP_MARGIN = 1.0
#: A car held at the line goes on its own only below this share of stop_risk.
HOLD_FACTOR = 0.5
#: A car that went sees another go within this time (s): both back off.
BACK_OFF_WINDOW = 0.5
#: Cars this far (m) before their junction entry or closer count as near it.
NEAR_JUNCTION = 30.0


def _anyone_moving(obs: Observation) -> bool:
    """Whether another car that can meet the ego's path is in the junction box
    (moving or not), or is the first car of its approach lane and moves (at
    STOPPED m/s or more) within NEAR_JUNCTION m of its entry. Cars queued behind
    another do not count (under continuous demand someone always drives up to a
    queue, and the junction would never look quiet), nor cars whose paths never
    come near the ego's or that are past that place."""
    zones = conflict_zones(obs.movements)
    own = obs.movements[obs.own_movement].index
    known = obs.known()

    def meets(j: int) -> bool:
        m = int(known[j])
        cands = [m] if m >= 0 else obs.movements_from(obs.approach[j])
        return any(obs.s[j] <= zones.last[own, c] for c in cands)

    front: dict[str, int] = {}  # approach lane -> its first car before the junction
    for j in range(obs.n):
        if obs.zone[j] == EXECUTION and j != obs.ego:
            m = int(known[j])
            in_box = m < 0 or obs.s[j] < obs.movements[m].exit_s
            if in_box and meets(j):
                return True
        elif obs.zone[j] < EXECUTION and obs.approach[j]:
            f = front.get(obs.approach[j])
            if f is None or obs.s[j] > obs.s[f]:
                front[obs.approach[j]] = j
    for j in front.values():
        if j == obs.ego or obs.speed[j] < STOPPED:
            continue
        cands = obs.movements_from(obs.approach[j])
        near = cands and obs.s[j] >= obs.movements[cands[0]].entry_s - NEAR_JUNCTION
        if near and meets(j):
            return True
    return False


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


def make_controller(
    condition: str,
    v_high: float,
    p_high: float,
    config: BraidConfig | None = None,
    *,
    inattentive: bool = False,
    keep: Iterable[str] = (),
):
    """The controller of one vehicle under a condition of
    :data:`~braid_controller.config.BRAID_CONDITIONS` (``"C1"``..``"C6"``);
    ``keep``: fields of ``config`` the user set, which the condition does not
    override (see :meth:`BraidConfig.for_condition`)."""
    cfg = (config or BraidConfig()).for_condition(condition, keep=keep)
    return BraidController(v_high, p_high, cfg, inattentive=inattentive)
