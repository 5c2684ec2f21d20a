"""Why C4 collides more than C1: log the decisions of S1 experiments and count how
often each condition picks the option with more collision mass (EXPERIMENTS.md).

Run:  .venv/bin/python tools/why_c4.py [--every 7] [--min-gap 0.3]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from braid_controller.observers import DecisionObserver, watching
from sumo_net.runtime import RunConfig, run
from sumo_net.study.experiment import build_vehicles, experiment_junction
from sumo_net.study.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


class Masses(DecisionObserver):
    """Per decision: each option's collision-free mass and whether the lower
    speed was chosen."""

    def __init__(self, log: list) -> None:
        self.log = log

    def decided(self, controller, obs, u):
        low, high = controller.last.mass
        self.log.append((low, high, u == controller.v_low))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--every", type=int, default=7, help="every k-th S1 experiment")
    ap.add_argument(
        "--min-gap",
        type=float,
        default=0.3,
        help="only decisions whose options differ this much in collision mass",
    )
    args = ap.parse_args()
    sc = load_scenario(ROOT / "scenarios" / "s1.toml")
    for cond in ("C2", "C4"):
        riskier = total = collided = runs = 0
        for idx in range(0, sc.size, args.every):
            exp = sc.experiment(idx)
            specs, _ = build_vehicles(exp, cond)
            log: list = []
            with watching(Masses(log)):
                r = run(
                    experiment_junction(exp, cond),
                    specs,
                    RunConfig(time_limit=exp.setup.time_limit or 60.0),
                )
            runs += 1
            collided += bool(r.collisions)
            for safe_low, safe_high, chose_low in log:
                if abs(safe_low - safe_high) < args.min_gap:
                    continue
                total += 1
                riskier += chose_low == (safe_low < safe_high)
        print(
            f"{cond}: collided in {collided}/{runs}; chose the option with more collision "
            f"mass in {riskier}/{total} decisions ({riskier / max(total, 1):.0%})"
        )


if __name__ == "__main__":
    main()
