"""Approximate decisions against exact enumeration (issue: bounded decisions).

Records the decision states of braid cars in a continuous-flow run (the paper's
junction, turning flows, under ``--condition``), then, per number k of vehicles
an exact decision would enumerate, decides states that the smallest budget
approximates both exactly (every option combination) and with each budget and
approximation (``--approximations``: sample, factored), and reports how often
the approximate decision picks the same speed, the mean absolute error of the
two entropies, and the median decision times.

Run:  .venv/bin/python tools/approx_agreement.py [--rate 300] [--duration 120]
      [--condition C2] [--budgets 432 1296 2592] [--approximations sample factored]
      [--states 60] [--max-k 12] [--max-exact 100000]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np

from braid_controller.budget import Budget, fits_budget
from braid_controller.observation import NEGOTIATION
from braid_controller.observers import DecisionObserver, watching
from braid_controller.policy import BraidController
from braid_controller.rollouts import option_count
from sumo_net.study import conditions
from sumo_net.study.experiment import run_experiment
from sumo_net.study.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def record(rate: int, duration: float, condition: str = conditions.DEFAULT) -> list:
    """(controller, observation) of every decision state of a flow run."""
    sc = load_scenario(ROOT / "scenarios" / "demand" / f"turning_{rate}.toml")
    exp = sc.experiment(0)
    exp = replace(exp, setup=replace(exp.setup, warmup=0.0, duration=duration))
    seen: list = []

    class States(DecisionObserver):
        def decided(self, controller, obs, speed):
            # a copy as it decided (speeds seen included): the state is re-decided later
            seen.append((controller.what_if(controller.recipe), obs))

    with watching(States()):
        out = run_experiment(exp, condition)
    if out.failed:
        raise SystemExit(out.row["error"])
    return [(c, o) for c, o in seen if o.zone[o.ego] == NEGOTIATION]


def modelled(ctl: BraidController, obs) -> list:
    """The agents an exact decision enumerates."""
    return ctl.modelled_agents(obs)[0]


def fits(agents: list, budget: int) -> bool:
    """Whether a decision over these agents is exact at this budget."""
    return fits_budget([len(a.paths) * len(a.speeds) for a in agents], budget)


def decide(
    ctl: BraidController, obs, budget: int, approximation: str = "factored"
) -> tuple[float, tuple, int, float, int]:
    """(speed m/s, entropies, vehicles, wall s, rollouts) of one decision of the
    recorded state under another budget."""
    ctl = ctl.what_if(replace(ctl.recipe, budget=Budget(budget, approximation)))
    t0 = time.perf_counter()
    u = ctl.choose(obs)
    dt = time.perf_counter() - t0
    return u, ctl.last.entropy, len(ctl.agents(obs)[0]), dt, ctl.last.rollouts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=int, default=300)
    ap.add_argument(
        "--condition", default=conditions.DEFAULT, help="the braid condition recorded and decided"
    )
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--budgets", type=int, nargs="+", default=[432, 1296, 2592])
    ap.add_argument(
        "--approximations", nargs="+", default=["factored", "sample"], help="BraidConfig field"
    )
    ap.add_argument("--states", type=int, default=60, help="states per k at most")
    ap.add_argument("--max-k", type=int, default=12)
    ap.add_argument("--max-exact", type=int, default=100_000, help="largest exact reference")
    args = ap.parse_args()
    states = record(args.rate, args.duration, args.condition)
    by_k: dict[int, list] = defaultdict(list)
    skipped = 0
    for c, o in states:
        agents = modelled(c, o)
        if option_count(agents) > args.max_exact:
            skipped += 1  # the reference would not fit in memory
            continue
        by_k[len(agents)].append((c, o))
    print(f"{skipped} states with more than {args.max_exact} exact rollouts left out")
    print(
        f"{len(states)} negotiating decision states; per k: "
        + ", ".join(f"{k}: {len(v)}" for k, v in sorted(by_k.items()))
    )
    _table(by_k, args)


def _table(by_k: dict[int, list], args: argparse.Namespace) -> None:
    """The agreement table, one row per k, budget and approximation."""
    print(
        "| k | states over budget | median exact rollouts | budget | approximation | same speed | "
        "mean abs entropy error | median ms exact | median ms approximate |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for k in sorted(by_k):
        if k > args.max_k:
            continue
        # states that some budget approximates (the others decide exactly anyway)
        over = [(c, o) for c, o in by_k[k] if not fits(modelled(c, o), min(args.budgets))]
        pick = over[:: max(1, len(over) // args.states)][: args.states]
        exact = [decide(c, o, 10**9) for c, o in pick]
        for b in args.budgets:
            # only the states whose exact enumeration is over this budget
            idx = [i for i, (c, o) in enumerate(pick) if not fits(modelled(c, o), b)]
            if not idx:
                continue
            for how in args.approximations:
                approx = {i: decide(pick[i][0], pick[i][1], b, how) for i in idx}
                same = np.mean([approx[i][0] == exact[i][0] for i in idx])
                errs = [
                    np.mean(np.abs(np.subtract(approx[i][1], exact[i][1])))
                    for i in idx
                    if np.all(np.isfinite(approx[i][1])) and np.all(np.isfinite(exact[i][1]))
                ]
                print(
                    f"| {k} | {len(idx)} | {int(np.median([exact[i][4] for i in idx]))} | {b} | "
                    f"{how} | {same:.3f} | {np.mean(errs) if errs else float('nan'):.4f} | "
                    f"{np.median([exact[i][3] for i in idx]) * 1e3:.1f} | "
                    f"{np.median([approx[i][3] for i in idx]) * 1e3:.1f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
