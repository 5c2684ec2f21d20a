"""How the belief over braid outcomes of one decision is formed.

From the modelled vehicles' options to, per ego speed option, the entropy of
the belief over braids and its collision-free mass. The :class:`~braid_controller.budget.Budget`
says how (its :class:`~braid_controller.budget.Plan`); this module carries it
out: nothing for a lone ego, the pair tables for two vehicles, and for more the
core's belief (enumerated or sampled) with pair factors for the vehicles
outside it (:func:`braid_controller.factored.factored_belief`; with everyone in
the core that is the exact computation).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .belief import entropy
from .budget import Budget, Plan
from .config import BraidConfig
from .factored import factored_belief, pair_beliefs
from .people_strands import PersonStrands, people_factors
from .rollouts import AgentOptions, PathAtlas, option_tables


@dataclass(slots=True)
class Inference:
    """The belief of one decision, per ego speed option (low, high): ``entropy``
    (nats), ``mass`` (collision-free mass, 1 - the option's collision mass) and,
    for an exact decision, ``belief`` (bel[u, b], None when approximated);
    ``rollouts``, ``classes`` and ``unclassified`` counted as the decision
    built them; ``plan``: how it was formed."""

    entropy: tuple[float, ...]
    mass: np.ndarray  # with ego_risk: only the ego's own collisions count
    plan: Plan
    rollouts: int
    classes: int
    unclassified: int
    belief: np.ndarray | None = field(default=None, repr=False)

    @property
    def exact(self) -> bool:
        return self.plan.exact


def infer(
    agents: Sequence[AgentOptions],
    ego: int,
    angle: float,
    *,
    config: BraidConfig,
    budget: Budget,
    atlas: PathAtlas | None = None,
    seed: Callable[[], Sequence[int]] = lambda: (0,),
    ego_risk: bool = False,
    people: Callable[[np.ndarray, float], PersonStrands | None] | None = None,
) -> Inference:
    """The :class:`Inference` of ``agents`` (the ego at index ``ego``) with braids
    on the axis at ``angle`` (rad); ``atlas``: the junction's paths; ``seed()``:
    the stream a sampled decision draws from (reproducible per vehicle and
    decision; called only when the decision samples). ``ego_risk``: the mass
    counts only collisions between the ego and another vehicle (the entropy's
    belief is the paper's either way: every pair's collisions weigh it).
    ``people(times, angle)``: the strands of the people the ego models
    (:mod:`braid_controller.people_strands`), each through its pair with the
    ego; None: nobody (the vehicles' belief alone)."""
    if len(agents) == 1 and people is None:
        return _alone(len(agents[ego].speeds))
    tab = option_tables(
        agents,
        ego,
        angle,
        horizon=config.horizon,
        dt=config.dt,
        vehicle_length=config.vehicle_length,
        after_end=config.after_end,
        atlas=atlas,
    )
    if len(agents) == 1:
        inf = _alone(len(agents[ego].speeds))
    else:
        inf = _vehicles(tab, budget.plan(tab), config, seed, ego_risk)
    strands = people(tab.times, angle) if people is not None else None
    return inf if strands is None else _with_people(inf, tab, strands, config)


def _vehicles(tab, plan: Plan, config: BraidConfig, seed, ego_risk: bool) -> Inference:
    """The vehicles' belief over option tables ``tab`` as ``plan`` says."""
    a, delta, clustering, form = config.a, config.delta, config.clustering, config.entropy
    if plan.method == "pair":
        # two strands: the pair tables are the exact belief (B_2 is the integers),
        # without sorting crossings into words
        rest = [1 - tab.ego]
        (bel,), classes, unclassified, count = pair_beliefs(tab, rest, a, delta, clustering)
        h = tuple([entropy(bel[u], form) for u in range(tab.ego_speeds)])
        return Inference(h, bel.sum(axis=1), plan, count, classes, unclassified, bel)
    rng = None if plan.exact else np.random.default_rng(list(seed()))
    fb = factored_belief(
        tab,
        plan.core,
        a=a,
        delta=delta,
        clustering=clustering,
        form=form,
        draws=plan.draws,
        rng=rng,
        ego_pairs=ego_risk,
    )
    bel = fb.core_belief if plan.exact else None
    mass = fb.ego_mass if ego_risk else fb.mass
    return Inference(fb.entropy, mass, plan, fb.rollouts, fb.classes, fb.unclassified, bel)


def _with_people(inf: Inference, tab, strands: PersonStrands, config: BraidConfig) -> Inference:
    """``inf`` with the people's pair factors: as the factored approximation
    combines independent factors, the (normalised) entropies add and the
    collision-free masses multiply; ``belief`` stays the vehicles'."""
    if config.entropy != "normalized":
        raise ValueError("people's strands need the normalized entropy (config.entropy)")
    factors, classes, bad, pairs = people_factors(
        tab, strands, config.a, config.delta, config.clustering
    )
    h = list(inf.entropy)
    mass = np.array(inf.mass, dtype=float)
    for f in factors:
        for u in range(len(h)):
            h[u] += entropy(f[u], "normalized")
        mass = mass * f.sum(axis=1)
    return Inference(
        tuple(h),
        mass,
        inf.plan,
        inf.rollouts + pairs,
        inf.classes + classes,
        inf.unclassified + bad,
        inf.belief,
    )


def _alone(options: int) -> Inference:
    """The belief when the ego models nobody else: what the full computation
    gives (one braid class per option, no collision, H = 0), without building
    its rollouts."""
    bel = np.ones((options, 1))
    return Inference((0.0,) * options, np.ones(options), Plan("alone", (0,)), options, 1, 0, bel)
