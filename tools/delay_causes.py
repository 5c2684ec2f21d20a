"""Where braid cars lose their time: per vehicle and per cause, and per stop-line
episode what the car was waiting for (issue: faster than SUMO's rules).

Runs one experiment of a scenario under a braid condition and, every step of every
braid car, reads the speed the braid decision commanded, what each command filter
(stop line, following cap) made of it, and the car's speed. A step's time loss is
``dt * (1 - v / v_high)`` (s; v_high: the car's desired speed; SUMO's timeLoss uses
the lane's allowed speed instead), put on the first cause that holds:

- ``in the box``: the car is in the junction (execution zone);
- ``stop line``: the stop line cut the command (the chosen option was risky);
- ``yielding in the box``: the box order cut it (C7: another car passes a
  crossing first; counted before ``in the box``);
- ``behind a leader``: the following cap cut it;
- ``at v_low``: the braid decision chose the lower speed;
- ``speeding up``: none of these binds, the car is below its command (it
  accelerates); put on the cause that bound it last (a car leaving the line
  loses time to the line), ``start`` if none did.

A **stop-line episode** is a run of steps where the line binds one car. For each:
its length, the chosen option's collision mass at its start, how it ended (the risk
fell, or the car's patience ran out on a quiet junction), and the cars that kept the
junction from being quiet at its start (``stop_line.movers``), with the kind of
conflict between their movement and the car's: ``crossing`` (paths meet inside the
junction), ``merging`` (same exit lane), ``same approach`` or ``none`` (paths never
meet: a car waits for a car it cannot hit). Each episode's time is shared equally
among the kinds present at each of its steps (``quiet`` when none: the car waits
out its patience).

Run:  .venv/bin/python tools/delay_causes.py scenarios/demand/turning_300.toml
      --condition C6 [--index 0] [--duration 120] [--csv DIR]
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
from diagnose import spied_run  # tools/ is on the path when a tool runs

from braid_controller.config import BraidConfig
from braid_controller.decision import risk_of
from braid_controller.following import FollowCap
from braid_controller.history.box_order import BoxOrder
from braid_controller.history.stop_line import StopLineState, movers
from braid_controller.interaction import conflict_zones
from braid_controller.observation import EXECUTION
from braid_controller.observers import DecisionObserver
from braid_controller.policy import BraidController
from sumo_net.study import conditions
from sumo_net.study.scenario import load_scenario

#: A filter "cuts" the command when its output is this much lower (m/s).
CUT = 1e-6
CAUSES = ("yielding in the box", "in the box", "stop line", "behind a leader", "at v_low", "start")
#: The filter types by what they are (their per-vehicle states' classes).
FOLLOW = type(FollowCap().build(BraidConfig()))
ORDER = type(BoxOrder().build(BraidConfig()))


def conflict_kind(obs, j: int) -> str:
    """The kind of conflict between the ego's movement and car j's (its revealed
    movement, else the first it could take: kinds are per approach lane here)."""
    mine = obs.movements[obs.own_movement]
    m = int(obs.known()[j])
    cands = [m] if m >= 0 else obs.movements_from(obs.approach[j])
    if not cands:
        return "none"
    theirs = obs.movements[cands[0]]
    if theirs.from_lane == mine.from_lane:
        return "same approach"
    if getattr(theirs, "to_lane", None) == getattr(mine, "to_lane", object()):
        return "merging"
    zones = conflict_zones(obs.movements)
    return "crossing" if np.isfinite(zones.first[mine.index, theirs.index]) else "none"


class Log:
    """Every braid car's every step (an observer of every controller's commands)."""

    def __init__(self) -> None:
        self.steps: list[dict] = []
        self.episodes: list[dict] = []
        self.open: dict[str, dict] = {}
        self.last_cause: dict[str, str] = {}

    def record(self, ctl: BraidController, obs, u: float, taps: list) -> None:
        k, vid = obs.ego, obs.ego_id
        line = next(((a, b) for t, a, b in taps if t is StopLineState), None)
        cap = next(((a, b) for t, a, b in taps if t is FOLLOW), None)
        order = next(((a, b) for t, a, b in taps if t is ORDER), None)
        v = float(obs.speed[k])
        if order and order[1] < order[0] - CUT:
            cause = "yielding in the box"
        elif obs.zone[k] >= EXECUTION:
            cause = "in the box"
        elif line and line[1] < line[0] - CUT:
            cause = "stop line"
        elif cap and cap[1] < cap[0] - CUT:
            cause = "behind a leader"
        elif ctl.command < ctl.v_high - CUT:
            cause = "at v_low"
        else:
            cause = None
        if cause is not None and cause not in ("in the box", "yielding in the box"):
            self.last_cause[vid] = cause
        shown = cause or self.last_cause.get(vid, "start")
        dt = obs.scene.step_length
        loss = dt * max(0.0, 1.0 - v / ctl.v_high)
        self.steps.append(
            {"time": obs.time, "vehicle": vid, "cause": shown, "loss_s": loss, "speed": v}
        )
        self._episode(ctl, obs, cause == "stop line", loss)

    def _episode(self, ctl, obs, binds: bool, loss: float) -> None:
        vid = obs.ego_id
        ep = self.open.get(vid)
        if binds:
            kinds = sorted({conflict_kind(obs, j) for j in movers(obs)}) or ["quiet"]
            if ep is None:
                ep = self.open[vid] = {
                    "vehicle": vid,
                    "start_s": obs.time,
                    "risk_at_start": risk_of(ctl.last),
                    "classes_at_start": ctl.last.classes if ctl.last else 0,
                    "waiting_for": ",".join(
                        f"{obs.ids[j]}:{conflict_kind(obs, j)}" for j in movers(obs)
                    ),
                    "by_kind": defaultdict(float),
                    "loss_s": 0.0,
                }
            for kind in kinds:
                ep["by_kind"][kind] += loss / len(kinds)
            ep["loss_s"] += loss
            ep["end_s"] = obs.time
        elif ep is not None:
            self.close(vid, "patience" if self._released(ctl) else "risk fell")

    @staticmethod
    def _released(ctl) -> bool:
        return any(isinstance(f, StopLineState) and f.released for f in ctl.filters)

    def close(self, vid: str, how: str) -> None:
        ep = self.open.pop(vid)
        ep["ended_by"] = how
        ep["duration_s"] = ep["end_s"] - ep["start_s"]
        ep.update({f"loss_{k}_s": x for k, x in ep.pop("by_kind").items()})
        self.episodes.append(ep)


def logged_run(exp, condition: str) -> tuple[Log, object]:
    """Run one experiment with every braid car's steps logged."""
    log = Log()

    class Steps(DecisionObserver):
        def commanded(self, controller, obs, steps, u):
            taps = [(type(st.filter), st.before, st.after) for st in steps]
            log.record(controller, obs, u, taps)

    out = spied_run(exp, condition, Steps())
    for vid in list(log.open):
        log.close(vid, "run ended")
    return log, out


def summary(log: Log, out, window: tuple[float, float]) -> str:
    """The tables the tool prints: loss by cause, episodes by how they ended and
    by what the cars waited for."""
    steps = pd.DataFrame(log.steps)
    lo, hi = window
    steps = steps[(steps.time > lo) & (steps.time <= hi)]
    cars = steps.vehicle.nunique()
    by = steps.groupby("cause").loss_s.sum().reindex(CAUSES, fill_value=0.0)
    total = by.sum()
    lines = [f"{cars} braid cars in the window {lo:g}-{hi:g} s; time lost {total:.0f} s"]
    lines.append(f"{'cause':<20} {'s per car':>9} {'share':>6}")
    for cause, x in by.items():
        lines.append(f"{cause:<20} {x / max(cars, 1):9.2f} {x / total if total else 0:6.0%}")
    ep = pd.DataFrame(log.episodes)
    if len(ep):
        ep = ep[(ep.start_s > lo) & (ep.start_s <= hi)]
    if len(ep):
        lines.append(
            f"stop-line episodes: {len(ep)}, median {ep.duration_s.median():.1f} s, "
            f"p90 {ep.duration_s.quantile(0.9):.1f} s; risk at the start: median "
            f"{ep.risk_at_start.median():.2f}"
        )
        for how, n in ep.ended_by.value_counts().items():
            lines.append(f"  ended by {how:<10} {n:5d}")
        kinds = [c for c in ep.columns if c.startswith("loss_") and c != "loss_s"]
        lost = ep[kinds].sum().sort_values(ascending=False)
        share = lost / lost.sum() if lost.sum() else lost
        lines.append("  time lost at the line, by what the car waited for:")
        for c, x in lost.items():
            lines.append(f"    {c[5:-2]:<15} {x:8.0f} s {share[c]:6.0%}")
    m = out.measures
    lines.append(
        f"control delay {m.get('control_delay_mean_s', float('nan')):.1f} s, throughput "
        f"{m.get('throughput_veh_h', float('nan')):.0f} veh/h (the run's measures)"
    )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--condition", required=True, help="a braid condition")
    ap.add_argument("--index", type=int, default=0, help="experiment of the sweep")
    ap.add_argument("--duration", type=float, help="s of the window (default: the file's)")
    ap.add_argument("--csv", help="folder for steps.csv and episodes.csv")
    args = ap.parse_args()
    if conditions.kind_of(args.condition) != "braid":
        raise SystemExit(f"--condition must be a braid condition, got {args.condition!r}")
    sc = load_scenario(args.scenario)
    exp = sc.experiment(args.index)
    if args.duration is not None:
        exp = replace(exp, setup=replace(exp.setup, duration=args.duration))
    log, out = logged_run(exp, args.condition)
    window = (out.measures["window_start_s"], out.measures["window_end_s"])
    print(f"{sc.name} experiment {args.index} under {args.condition}")
    print(summary(log, out, window))
    if args.csv:
        folder = Path(args.csv)
        folder.mkdir(parents=True, exist_ok=True)
        pd.DataFrame(log.steps).to_csv(folder / "steps.csv", index=False)
        pd.DataFrame(log.episodes).to_csv(folder / "episodes.csv", index=False)


if __name__ == "__main__":
    main()
