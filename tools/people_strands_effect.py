"""How often the people's strands change a braid decision.

Runs one experiment of a scenario with ``people_strands`` on (the scenario's
own controller, its parameters plus ``people_strands = true``) and makes every
decision that had a person near a crossing ahead a second time, in the same
state, without the people (:meth:`BraidController.what_if`); prints how many
decisions had people near, how many chose otherwise, and how often each chose
the slow option. The run itself is the one with the strands.

Run:  .venv/bin/python tools/people_strands_effect.py SCENARIO [--index 0]
      [--duration S] [--warmup S] [--condition braid]
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from braid_controller import policy
from braid_controller.people_strands import people_view
from sumo_net.study.experiment import run_experiment
from sumo_net.study.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--index", type=int, default=0)
    ap.add_argument("--duration", type=float, default=None, help="s of the window (the file's)")
    ap.add_argument("--warmup", type=float, default=None, help="s before it (the file's)")
    ap.add_argument("--condition", default="braid")
    args = ap.parse_args()
    counts = {"decisions": 0, "people_near": 0, "changed": 0, "slow_with": 0, "slow_without": 0}
    original = policy.BraidController.choose

    def choose(self, obs):
        u = original(self, obs)
        if not self.recipe.modelling.people_strands:
            return u
        counts["decisions"] += 1
        if people_view(obs, self.config.vehicle_length) is None:
            return u
        plain = replace(self.recipe.modelling, people_strands=False)
        without = replace(self.recipe, modelling=plain)
        other = self.what_if(without)
        u_off = original(other, obs)
        if other.last.rollouts == self.last.rollouts:
            return u  # nobody near a crossing ahead: no strand was made
        counts["people_near"] += 1
        counts["changed"] += u_off != u
        counts["slow_with"] += u == self.v_low
        counts["slow_without"] += u_off == self.v_low
        return u

    policy.BraidController.choose = choose
    exp = load_scenario(args.scenario).experiment(args.index)
    setup = exp.setup
    setup = replace(
        setup,
        params={**setup.params, "people_strands": True},
        duration=setup.duration if args.duration is None else args.duration,
        warmup=setup.warmup if args.warmup is None else args.warmup,
    )
    out = run_experiment(replace(exp, setup=setup), args.condition)
    if out.failed:
        raise SystemExit(out.row["error"])
    print(
        f"{counts['people_near']} of {counts['decisions']} decisions had a person near a "
        f"crossing ahead; {counts['changed']} chose otherwise without the people; slow "
        f"option chosen {counts['slow_with']} times with them, {counts['slow_without']} without"
    )
    print(
        f"run with the strands: {out.row.get('throughput_veh_h', float('nan')):.0f} veh/h, "
        f"control delay {out.row.get('control_delay_mean_s', float('nan')):.1f} s, "
        f"{out.row.get('ped_collisions', 0)} people touched"
    )


if __name__ == "__main__":
    main()
