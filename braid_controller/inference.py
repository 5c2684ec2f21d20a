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
) -> Inference:
    """The :class:`Inference` of ``agents`` (the ego at index ``ego``) with braids
    on the axis at ``angle`` (rad); ``atlas``: the junction's paths; ``seed()``:
    the stream a sampled decision draws from (reproducible per vehicle and
    decision; called only when the decision samples). ``ego_risk``: the mass
    counts only collisions between the ego and another vehicle (the entropy's
    belief is the paper's either way: every pair's collisions weigh it)."""
    if len(agents) == 1:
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
    plan = budget.plan(tab)
    a, delta, clustering, form = config.a, config.delta, config.clustering, config.entropy
    if plan.method == "pair":
        # two strands: the pair tables are the exact belief (B_2 is the integers),
        # without sorting crossings into words
        (bel,), classes, unclassified, count = pair_beliefs(tab, [1 - ego], a, delta, clustering)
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


def _alone(options: int) -> Inference:
    """The belief when the ego models nobody else: what the full computation
    gives (one braid class per option, no collision, H = 0), without building
    its rollouts."""
    bel = np.ones((options, 1))
    return Inference((0.0,) * options, np.ones(options), Plan("alone", (0,)), options, 1, 0, bel)
