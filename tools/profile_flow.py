"""Where the time of a flow run goes, split by phase.

Runs one experiment of a flow scenario under a condition with Python's profiler
and adds up the time of each phase from the functions that make it (cumulative
times of the entry points below; a phase nested in another is subtracted from
it, so the phases add up to the run). The profiler's own overhead inflates the
phases that make many small calls (observations, filters) more than the numpy-
heavy ones: read the split, not the absolute times (the unprofiled wall time is
printed beside it).

Run:  .venv/bin/python tools/profile_flow.py [--rate 600 | --scenario FILE]
      [--condition C6] [--duration 60] [--warmup 0]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from dataclasses import replace
from pathlib import Path

from sumo_net.study import conditions
from sumo_net.study.experiment import run_experiment
from sumo_net.study.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

#: phase -> the functions (file suffix, name) whose cumulative time it is; a
#: phase's time excludes the phases listed after it that run inside it.
PHASES = (
    ("SUMO step", [("session.py", "step")]),
    ("recording", [("recorder.py", "record")]),
    ("modelling (hypotheses, interaction set, links)", [("policy.py", "modelled_agents")]),
    ("option tables", [("rollouts.py", "option_tables")]),
    ("plan (relevance order, core)", [("budget.py", "plan")]),
    ("pair tables (pair factors, two-car path)", [("factored.py", "pair_beliefs")]),
    ("rollouts (sampling, d_min)", [("rollouts.py", "rollouts_of")]),
    ("crossing words", [("product.py", "stacked_crossing_words")]),
    ("braid ids (Dynnikov coordinates, memo)", [("belief.py", "_braid_of_words")]),
    ("objective", [("objective.py", "total_cost")]),
    (
        "filters (stop line, box order, order of passage, follow cap)",
        [
            ("stop_line.py", "__call__"),
            ("box_order.py", "__call__"),
            ("pass_order.py", "__call__"),
            ("following.py", "__call__"),
        ],
    ),
)


def _cumulative(stats: pstats.Stats, suffix: str, name: str) -> float:
    total = 0.0
    for (path, _, func), (_, _, _, ct, _) in stats.stats.items():  # type: ignore[attr-defined]
        if func == name and path.endswith(suffix):
            total += ct
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=int, default=600, help="veh/h per approach (turning_<rate>)")
    ap.add_argument("--scenario", type=Path, help="a flow scenario instead of turning_<rate>")
    ap.add_argument("--condition", default=conditions.DEFAULT)
    ap.add_argument("--duration", type=float, default=60.0, help="s simulated in the window")
    ap.add_argument("--warmup", type=float, default=0.0)
    args = ap.parse_args()
    sc = load_scenario(args.scenario or ROOT / "scenarios" / "demand" / f"turning_{args.rate}.toml")
    exp = sc.experiment(0)
    exp = replace(exp, setup=replace(exp.setup, warmup=args.warmup, duration=args.duration))
    t0 = time.perf_counter()
    plain = run_experiment(exp, args.condition)
    wall = time.perf_counter() - t0
    prof = cProfile.Profile()
    prof.enable()
    out = run_experiment(exp, args.condition)
    prof.disable()
    if out.failed:
        raise SystemExit(out.row["error"])
    stats = pstats.Stats(prof)
    total = _cumulative(stats, "experiment.py", "run_experiment")
    decide = _cumulative(stats, "runtime.py", "decide_all")
    times = {name: sum(_cumulative(stats, f, n) for f, n in fns) for name, fns in PHASES}
    inside = sum(v for k, v in times.items() if k not in ("SUMO step", "recording"))
    times["rest of the decision (belief, entropy, Decision, counts)"] = decide - inside
    times["rest of the loop (states, arc lengths, collisions, scene)"] = (
        total - decide - times["SUMO step"] - times["recording"]
    )
    sim = args.warmup + args.duration
    print(
        f"{sc.name} under {args.condition}, {sim:.0f} s simulated: "
        f"{wall:.1f} s wall unprofiled ({wall / sim:.3f} s per simulated s), "
        f"{plain.row.get('decisions', 0)} decisions ({plain.row.get('decisions', 0) / sim:.1f}/s)"
    )
    print("| phase | share of the profiled run |")
    print("|---|---|")
    for name, t in sorted(times.items(), key=lambda kv: -kv[1]):
        print(f"| {name} | {100 * t / total:.1f} % |")


if __name__ == "__main__":
    main()
