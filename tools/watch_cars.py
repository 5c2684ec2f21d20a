"""What held some cars, step by step: every command filter's cut and, near
crossings, what the people there did, for chosen cars over a time window of
one experiment (how the kerb waits and touches of issue 37 were read).

Every ``--every`` s of ``--start``..``--end`` (s of run time) it prints, per
watched car: its arc length on its path (m), speed (m/s), zone and each
filter's command before -> after (m/s); with people in the scene, each
crossing its path meets (zone ``s_in``-``s_out`` on the path, the band its
body sweeps on the crossing's axis, the flags on / kerb / turning / standing
of :func:`braid_controller.crosswalks.crossing_states`) and everyone within
``--near`` m of it as ``(t, w | vt, vw)``: position along the crossing's axis
and to its left (m), and velocity in the same frame (m/s). The run stops after
``--end``.

Run:  .venv/bin/python tools/watch_cars.py scenarios/pedestrians/rilsa1_zebras.toml
      --index 0 --cars n.11,e.19 --start 246 --end 266 [--condition braid]
"""

from __future__ import annotations

import argparse

import numpy as np

from braid_controller.crosswalks import crossing_states
from braid_controller.observers import DecisionObserver, watching
from sumo_net.study.experiment import run_experiment
from sumo_net.study.scenario import load_scenario


class Watch(DecisionObserver):
    def __init__(self, cars: set[str], window: tuple[float, float], every: float, near: float):
        self.cars, self.window, self.every, self.near = cars, window, every, near

    def commanded(self, controller, obs, steps, u) -> None:
        t0, t1 = self.window
        if obs.time > t1:  # the window is over: stop (run_experiment closes SUMO first)
            raise SystemExit(0)
        vid = obs.ids[obs.ego]
        k = round((obs.time - t0) / self.every)
        if vid not in self.cars or obs.time < t0 or abs(obs.time - t0 - k * self.every) > 1e-6:
            return
        cuts = " ".join(
            f"{type(s.filter).__name__.strip('_')}:{s.before:.2f}->{s.after:.2f}" for s in steps
        )
        e = obs.ego
        where = f"s={obs.s[e]:.2f} v={obs.speed[e]:.2f} zone={obs.zone[e]}"
        print(f"{obs.time:.1f} {vid} {where} | {cuts}")
        for c, z, flags in crossing_states(obs):
            print(
                f"    {c.id} s {z.s_in:.2f}-{z.s_out:.2f} band [{z.t_lo:.1f}, {z.t_hi:.1f}]"
                f" on/kerb/turning/standing {tuple(map(bool, flags))} {self._people(c, obs)}"
            )

    def _people(self, c, obs) -> str:
        people = obs.scene.people
        a, u, n, length = c.axes
        d = people.position - a
        t, w = d @ u, d @ n
        vt, vw = people.velocity @ u, people.velocity @ n
        near = (t > -self.near) & (t < length + self.near) & (np.abs(w) < 0.5 * c.width + self.near)
        return " ".join(
            f"({t[i]:.1f},{w[i]:.1f}|{vt[i]:.1f},{vw[i]:.1f})" for i in np.flatnonzero(near)
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--index", type=int, default=0)
    ap.add_argument("--condition", default="braid")
    ap.add_argument("--cars", required=True, help="vehicle ids, comma-separated")
    ap.add_argument("--start", type=float, required=True)
    ap.add_argument("--end", type=float, required=True)
    ap.add_argument("--every", type=float, default=0.5)
    ap.add_argument("--near", type=float, default=8.0)
    args = ap.parse_args()
    exp = load_scenario(args.scenario).experiment(args.index)
    watch = Watch(set(args.cars.split(",")), (args.start, args.end), args.every, args.near)
    with watching(watch):
        out = run_experiment(exp, args.condition)
    if out.failed:
        raise SystemExit(out.row["error"])


if __name__ == "__main__":
    main()
