"""Why braid cars collide: every decision of a run with the two options'
collision mass, entropies and costs and the choice, and for each collision the
last decision of each car involved (issue: the controller in turning traffic).

For a scenario's experiments under a braid condition it prints, per collision,
each involved car's last decision before the onset, and over all decisions how
often the chosen option carried more collision mass than the other (the
normalised entropy can prefer the riskier option, EXPERIMENTS.md) and how many
collisions had their last decisions already in the junction box (speed held).
``--csv FILE`` writes every decision.

Run:  .venv/bin/python tools/diagnose.py scenarios/turning/two_lefts.toml
      [--condition C2] [--every 1] [--csv out/decisions.csv]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from braid_controller.observers import DecisionObserver, watching
from sumo_net.study import conditions
from sumo_net.study.experiment import run_experiment
from sumo_net.study.networks import check_network
from sumo_net.study.scenario import load_scenario


def logged_run(exp, condition: str) -> tuple[pd.DataFrame, list]:
    """Run one experiment and log every braid decision."""
    log: list[dict] = []

    class Decisions(DecisionObserver):
        def decided(self, controller, obs, u):
            d = controller.last
            low, high = d.mass  # collision-free mass of each option
            log.append(
                {
                    "time": obs.time,
                    "vehicle": obs.ego_id,
                    "s": float(obs.s[obs.ego]),
                    "zone": int(obs.zone[obs.ego]),
                    "modelled": d.modelled,
                    "exact": d.exact,
                    "rollouts": d.rollouts,
                    "classes": d.classes,
                    "collision_mass_low": 1.0 - low,
                    "collision_mass_high": 1.0 - high,
                    "entropy_low": d.entropy[0],
                    "entropy_high": d.entropy[1],
                    "cost_low": d.cost[0],
                    "cost_high": d.cost[1],
                    "chose_low": u == controller.v_low,
                }
            )

    out = spied_run(exp, condition, Decisions())
    return pd.DataFrame(log), out.result.collisions


def spied_run(exp, condition: str, observer: DecisionObserver):
    """Run one experiment with ``observer`` watching every braid controller:
    the run's Outcome (SystemExit with its error if it failed). A streamed
    trajectory table is not needed by the tools and is deleted. Shared by the
    tools that log decisions (this one, ``delay_causes.py``)."""
    with watching(observer):
        out = run_experiment(exp, condition, keep_result=True)
    if out.failed:
        raise SystemExit(out.row["error"])
    if out.result.trajectory_file is not None:
        out.result.trajectory_file.unlink(missing_ok=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--condition", default=conditions.DEFAULT)
    ap.add_argument("--every", type=int, default=1, help="every k-th experiment")
    ap.add_argument("--csv", help="write every decision here")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    check_network(sc)
    frames, rows = [], []
    for idx in range(0, sc.size, args.every):
        dec, collisions = logged_run(sc.experiment(idx), args.condition)
        dec["experiment"] = idx
        frames.append(dec)
        for c in collisions:
            for vid in (c.a, c.b):
                before = dec[(dec.vehicle == vid) & (dec.time <= c.time)] if len(dec) else dec
                last = before.iloc[-1] if len(before) else None
                rows.append(
                    {
                        "experiment": idx,
                        "pair": f"{c.a}-{c.b}",
                        "onset_s": c.time,
                        "kind": c.kind,
                        "car": vid,
                        "last_decision_s": None if last is None else last.time,
                        "gap_s": None if last is None else c.time - last.time,
                        "chose_low": None if last is None else bool(last.chose_low),
                        "collision_mass_low": None if last is None else last.collision_mass_low,
                        "collision_mass_high": None if last is None else last.collision_mass_high,
                    }
                )
    dec = pd.concat(frames, ignore_index=True)
    if args.csv:
        Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
        dec.to_csv(args.csv, index=False)
    col = pd.DataFrame(rows)
    n_exp = len(frames)
    n_col = col.experiment.nunique() if len(col) else 0
    print(f"{sc.name} under {args.condition}: {n_exp} experiments, {n_col} with a collision")
    if len(col) and "last_decision_s" in col and col.last_decision_s.notna().any():
        print(col.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
        held = (col.gap_s > 1.0).mean()
        print(
            f"collisions whose car's last decision was > 1 s before the onset "
            f"(speed held in the box): {held:.0%}"
        )
    if dec.empty:
        print("no braid decisions (the condition does not decide)")
        return
    diff = (dec.collision_mass_low - dec.collision_mass_high).abs() > 0.1
    riskier = dec.chose_low == (dec.collision_mass_low > dec.collision_mass_high)
    print(
        f"decisions whose options differ by > 0.1 in collision mass: {int(diff.sum())}; "
        f"the chosen one was the riskier in {riskier[diff].mean():.0%}"
    )


if __name__ == "__main__":
    main()
