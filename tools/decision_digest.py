"""A fingerprint of every braid decision of some experiments, to show that a
change to the controller leaves its decisions bitwise unchanged.

Each decision's vehicle, time, chosen speed, entropies, costs and per-option
collision-free mass (as exact float bytes), whether it was exact and how many
vehicles and rollouts it modelled, in the order they were made, hashed into one
SHA-256. Run it on two checkouts (one from a ``git worktree``) and compare the
lines: equal digests mean equal decisions.

Run:  .venv/bin/python tools/decision_digest.py SCENARIO [--condition C2]
      [--indices 0 1 2] [--duration S]
"""

from __future__ import annotations

import argparse
import hashlib
import struct
from dataclasses import replace

from braid_controller.observers import DecisionObserver, watching
from sumo_net.study import conditions
from sumo_net.study.experiment import run_experiment
from sumo_net.study.scenario import load_scenario


def _record(d, ego: str, time: float) -> bytes:
    """One decision as bytes (floats bit for bit)."""
    head = struct.pack("<d", time) + ego.encode() + b"|"
    floats = struct.pack(f"<{1 + len(d.entropy) + len(d.cost)}d", d.choice, *d.entropy, *d.cost)
    mass = d.mass.tobytes() if d.mass is not None else b""
    tail = struct.pack("<?qq", bool(d.exact), int(d.modelled), int(d.rollouts))
    return head + floats + mass + tail


def digest(scenario: str, condition: str, indices: list[int], duration: float | None) -> tuple:
    """(decisions, SHA-256 hex) of every decision of the experiments ``indices``."""
    sc = load_scenario(scenario)
    h = hashlib.sha256()
    count = 0

    class Digest(DecisionObserver):
        def decided(self, controller, obs, speed):
            nonlocal count
            h.update(_record(controller.last, obs.ego_id, obs.time))
            count += 1

    with watching(Digest()):
        for i in indices:
            exp = sc.experiment(i)
            if duration is not None:
                exp = replace(exp, setup=replace(exp.setup, warmup=0.0, duration=duration))
            out = run_experiment(exp, condition)
            if out.failed:
                raise SystemExit(out.row["error"])
    return count, h.hexdigest()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--condition", default=conditions.DEFAULT)
    ap.add_argument("--indices", type=int, nargs="+", default=[0])
    ap.add_argument("--duration", type=float, default=None, help="s, flow scenarios")
    args = ap.parse_args()
    n, hx = digest(args.scenario, args.condition, args.indices, args.duration)
    print(f"{args.scenario} {args.condition} {args.indices}: {n} decisions, sha256 {hx}")


if __name__ == "__main__":
    main()
