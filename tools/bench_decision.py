"""Benchmark of one braid decision (issue: braid controller).

Observations are recorded from real co-simulations on the paper's net (S3-like:
the four straight movements, C2 for everyone; for n = 5, 6 extra cars follow
behind on the S and E approaches), then one decision (rollouts + braids +
grouping + belief + entropy for both options) is timed on each recorded state
while the ego still negotiates. Prints median and p99 over 200 decisions per n,
and the number of rollouts.

Run:  .venv/bin/python tools/bench_decision.py [--decisions 200] [--profile N]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numpy as np

from braid_controller.catalogue import make_controller
from braid_controller.config import draw_p_high
from braid_controller.observation import NEGOTIATION
from braid_controller.policy import BraidController
from sumo_net import build_four_way, load_junction
from sumo_net.runtime import RunConfig, VehicleSpec, run
from sumo_net.study import conditions

BASE = [
    ("S2C", "C2N", 7.5, 0.0),
    ("E2C", "C2W", 8.5, 0.0),
    ("N2C", "C2S", 6.5, 0.0),
    ("W2C", "C2E", 9.0, 0.0),
    ("S2C", "C2N", 7.0, -0.0),
    ("E2C", "C2W", 7.0, -0.0),
]


class Recorder:
    """Wraps a controller and keeps the observations it was given."""

    def __init__(self, inner: BraidController) -> None:
        self.inner = inner
        self.seen = []
        self.name = inner.name
        self.sees_true_paths = inner.sees_true_paths

    def decide(self, obs):
        self.seen.append(obs)
        return self.inner.decide(obs)


def record(n: int, seed: int = 3, condition: str = conditions.DEFAULT):
    j = load_junction(build_four_way())
    specs, rec = [], None
    for k in range(n):
        a, b, v, _ = BASE[k]
        pos = 0.0 if k < 4 else 15.0  # followers start behind the leader... ahead here
        ctl = make_controller(condition, v, draw_p_high(seed, k))
        if k == 0:
            rec = Recorder(ctl)
            ctl = rec
        if k >= 4:  # the lead car of that approach starts 15 m ahead
            specs[k - 4].depart_pos = 15.0
            pos = 0.0
        specs.append(VehicleSpec(f"v{k}", (a, b), ctl, v, depart_pos=pos))
    run(j, specs, RunConfig(time_limit=30.0))
    return rec


def time_decisions(rec: Recorder, n: int, count: int) -> tuple[np.ndarray, int]:
    states = [o for o in rec.seen if o.n == n and o.zone[o.ego] == NEGOTIATION]
    if not states:
        return np.array([]), 0
    idx = np.linspace(0, len(states) - 1, min(count, len(states))).astype(int)
    ctl = rec.inner
    out = []
    for i in idx:
        t0 = time.perf_counter()
        ctl.choose(states[i])
        out.append(time.perf_counter() - t0)
    while len(out) < count:  # fewer distinct states than wanted: time them again
        i = idx[len(out) % len(idx)]
        t0 = time.perf_counter()
        ctl.choose(states[i])
        out.append(time.perf_counter() - t0)
    return np.array(out), ctl.last.rollouts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--decisions", type=int, default=200)
    ap.add_argument("--profile", type=int, default=0, help="print a profile for this n")
    ap.add_argument("--n", type=int, nargs="+", default=[2, 3, 4, 5, 6])
    ap.add_argument("--condition", default=conditions.DEFAULT, help="a braid condition (C2..C7)")
    args = ap.parse_args()
    for n in args.n:
        rec = record(n, condition=args.condition)
        times, rollouts = time_decisions(rec, n, args.decisions)
        if not len(times):
            print(f"n={n}: no negotiating states recorded")
            continue
        print(
            f"n={n}: {rollouts:5d} rollouts  median {np.median(times) * 1e3:7.2f} ms  "
            f"p99 {np.percentile(times, 99) * 1e3:7.2f} ms  ({len(times)} decisions)"
        )
        if args.profile == n:
            states = [o for o in rec.seen if o.n == n and o.zone[o.ego] == NEGOTIATION][:50]
            prof = cProfile.Profile()
            prof.enable()
            for o in states:
                rec.inner.choose(o)
            prof.disable()
            pstats.Stats(prof).sort_stats("tottime").print_stats(14)


if __name__ == "__main__":
    main()
