"""Decision time against the number of vehicles in the scene (issue: bounded
decisions): synthetic states on the paper's junction with k = 2..12 cars, all
negotiating, spread over the four approaches (up to three per approach, 12 m
apart), every path unknown to the ego. Times one C2 decision per state over
``--states`` states per k (the cars' positions jittered), with the default
rollout budget; prints median and p99 (ms), the rollouts built, whether the
decision was exact, the vehicles modelled, and the process's peak memory.

Run:  .venv/bin/python tools/bench_scale.py [--k 2 4 6 8 12] [--states 30]
      [--condition C2] [--approximation factored]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from braid_controller.budget import Budget
from braid_controller.catalogue import make_controller
from braid_controller.observation import NEGOTIATION, Observation, Scene
from sumo_net import build_four_way, load_junction
from sumo_net.study import conditions

APPROACHES = ("S2C_0", "E2C_0", "N2C_0", "W2C_0")


def state(j, k: int, rng: np.random.Generator) -> Observation:
    mv = j.movement_tuple
    own, lanes, s = [], [], []
    for i in range(k):
        lane = APPROACHES[i % 4]
        m = next(x for x in mv if x.from_lane == lane and x.turn == "straight")
        own.append(m.index)
        lanes.append(lane)
        s.append(40.0 - 12.0 * (i // 4) + rng.uniform(-1.5, 1.5))
    s_arr = np.array(s)
    pos = np.array([mv[i].point_at(x) for i, x in zip(own, s, strict=True)])
    scene = Scene(
        time=0.0,
        ids=tuple(f"v{i}" for i in range(k)),
        position=pos,
        heading=np.zeros(k),
        speed=rng.uniform(7.0, 10.0, k),
        s=s_arr,
        zone=np.full(k, NEGOTIATION),
        approach=tuple(lanes),
        known_movement=np.full(k, -1),
        movements=mv,
    )
    return Observation(scene=scene, ego=0, own_movement=own[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, nargs="+", default=[2, 4, 6, 8, 12])
    ap.add_argument("--states", type=int, default=30)
    ap.add_argument("--condition", default=conditions.DEFAULT)
    ap.add_argument("--approximation", default=Budget().approximation, help="sample, factored")
    args = ap.parse_args()
    j = load_junction(build_four_way())
    rng = np.random.default_rng(0)
    print("| k | rollouts | exact | modelled | median ms | p99 ms |")
    print("|---|---|---|---|---|---|")
    for k in args.k:
        times, rollouts, exact, modelled = [], [], [], []
        for _ in range(args.states):
            params = {"approximation": args.approximation}
            ctl = make_controller(args.condition, 8.0, 0.7, params)
            o = state(j, k, rng)
            t0 = time.perf_counter()
            ctl.choose(o)
            times.append(time.perf_counter() - t0)
            rollouts.append(ctl.last.rollouts)
            exact.append(ctl.counts.approximate == 0)
            modelled.append(ctl.counts.modelled_max)
        t = np.array(times) * 1e3
        print(
            f"| {k} | {int(np.median(rollouts))} | {np.mean(exact):.0%} | "
            f"{np.median(modelled):.0f} | {np.median(t):.2f} | {np.percentile(t, 99):.2f} |"
        )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory of the process: {peak:.0f} MB")


if __name__ == "__main__":
    main()
