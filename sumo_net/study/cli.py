"""The command line: ``braid-junctions run | sweep | report | paper | conditions``.

Exit codes (README, "Exit codes and outputs"): 0 success; 1 an experiment failed
(SUMO or controller error, recorded) or a bug; 2 invalid input (scenario,
network, options), with one message and no traceback; 130 / 143 interrupted /
terminated.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import logging
import math
import os
import signal
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np

from braid_controller import kernel

from ..errors import NetworkError
from ..spool import Spool
from . import conditions
from .delays import TURNS
from .networks import check_network
from .scenario import Scenario, ScenarioError, load_scenario

#: The paper's scenario files ship inside the package (package data), so that
#: ``paper`` works from an installed wheel; scenarios/ in a checkout links to them.
PAPER_SCENARIOS = Path(str(resources.files(__package__) / "scenarios"))
PAPER = ("s1", "s2", "s3", "s1_inattentive", "s2_inattentive", "s3_inattentive")
#: A checkout's root (the shipped evaluation suites are in its scenarios/evaluate/).
CHECKOUT = Path(__file__).resolve().parents[2]


log = logging.getLogger(__name__)


class UsageError(Exception):
    pass


def _conditions(text: str, option: str = "--conditions") -> list[str]:
    """The conditions a comma-separated ``option`` names, each once, in order;
    an empty item, an unknown name or a repeated one is refused (a repeat would
    run everything twice)."""
    conds = [c.strip() for c in text.split(",")]
    bad = [c for c in conds if c not in conditions.REGISTRY]
    if bad:
        what = f"{bad[0]!r} is not a condition" if bad[0] else f"{text!r} has an empty item"
        raise UsageError(
            f"{option}: {what}; "
            f"allowed: {', '.join(conditions.names())} (braid-junctions conditions lists them)"
        )
    twice = sorted({c for c in conds if conds.count(c) > 1})
    if twice:
        raise UsageError(f"{option}: {', '.join(twice)} named twice in {text!r}")
    return conds


def _load(path: str | Path) -> Scenario:
    """Validate a scenario file and check it against its network (which this
    builds or loads): every input problem is found before anything runs."""
    sc = load_scenario(path)
    check_network(sc)
    return sc


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that SUMO and its outputs are closed
    on the way out (exit code 143, as shells expect)."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated()


def _progress_printer(total: float):
    """A progress line on stderr for long runs: simulated seconds, vehicles in
    the network and arrived (a line every call; the runtime calls it every ~2 s)."""
    tty = sys.stderr.isatty()

    def show(t: float, inside: int, arrived: int) -> None:
        text = f"  t = {t:7.1f} / {total:.0f} s, {inside} in the network, {arrived} arrived"
        print(f"\r{text}" if tty else text, end="" if tty else "\n", file=sys.stderr, flush=True)

    return show


def _check_gui(args) -> None:
    from ..session import display_available

    if getattr(args, "gui", False) and not display_available():
        raise UsageError(
            "--gui needs a display (DISPLAY or WAYLAND_DISPLAY is not set); run without --gui"
        )


def _check_parquet(sc: Scenario) -> None:
    if sc.base.outputs.get("parquet"):
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise UsageError(
                f"{sc.source}: outputs.parquet needs pyarrow: "
                "pip install 'braid-junctions[parquet]'"
            ) from None


def _write_table(df, path: Path, parquet: bool) -> Path:
    """A table as CSV (or Parquet), through a temporary name and a rename."""
    path = path.with_suffix(".parquet" if parquet else ".csv")
    tmp = path.with_name(f".tmp-{path.name}")
    if parquet:
        df.to_parquet(tmp, index=False)
    else:
        df.to_csv(tmp, index=False)
    os.replace(tmp, path)
    return path


def _write_trajectories(res, drivers: dict, path: Path, parquet: bool) -> Path:
    """The run's trajectory table with the controller of every vehicle, chunk by
    chunk (a run with demand streamed it), through a temporary name and a rename."""
    path = path.with_suffix(".parquet" if parquet else ".csv")
    tmp = path.with_name(f".tmp-{path.name}")
    out = Spool(tmp, parquet=parquet)
    for t in res.trajectory_chunks():
        out.append(t.assign(controller=t.vehicle.map(drivers).fillna("sumo:driver")))
    out.close()
    if not out.rows:  # nothing recorded: the empty table with its columns
        empty = res.trajectories.assign(controller=res.trajectories.vehicle)
        return _write_table(empty, path, parquet)
    os.replace(tmp, path)
    return path


def cmd_run(args) -> int:
    from .experiment import run_experiment
    from .provenance import ignored_params

    _check_gui(args)
    sc = _load(args.scenario)
    _check_parquet(sc)
    cond = args.condition or sc.condition
    _conditions(cond, "--condition")
    if not 0 <= args.index < sc.size:
        raise UsageError(
            f"--index {args.index} is out of range; {sc.name} has experiments 0..{sc.size - 1}"
        )
    exp = sc.experiment(args.index)
    out = _writable_out(Path(args.out or f"out/run-{sc.name}-{cond}-{args.index}"))
    ignored = ignored_params(exp, cond)
    if ignored:  # said, not silently dropped (run.json records them as ignored)
        log.warning(
            "%s drives with SUMO's own model: controller.params %s ignored",
            cond,
            ", ".join(sorted(ignored)),
        )
    horizon = exp.setup.warmup + (exp.setup.duration or 0.0) if exp.setup.has_demand else 0.0
    show = _progress_printer(horizon) if horizon > 0 else None
    started = time.time()
    outcome = run_experiment(exp, cond, out_dir=out, keep_result=True, gui=args.gui, progress=show)
    if show is not None and sys.stderr.isatty():
        print(file=sys.stderr)
    if outcome.failed:
        print(
            f"{sc.name} experiment {args.index} under {cond} failed: {outcome.row['error']}",
            file=sys.stderr,
        )
        return 1
    with signals_held():  # the run is computed: its folder is written whole
        _write_run(out, exp, cond, outcome)
        _drop_stale(out, started)
    return 0


@contextlib.contextmanager
def signals_held():
    """Hold SIGINT and SIGTERM while a computed run's outputs are written (a
    few seconds): the folder is then complete, and the signal takes effect
    after (exit 130 / 143) instead of leaving it half written."""
    caught: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if caught:
        print("braid-junctions: outputs written whole before stopping", file=sys.stderr)
        raise KeyboardInterrupt() if caught[0] == signal.SIGINT else Terminated()


def _write_run(out: Path, exp, cond: str, outcome) -> list[Path]:
    """Write a finished run's outputs into ``out`` and print its summary."""
    from .experiment import measures_json
    from .network_map import network_map
    from .provenance import run_info, write_run_info
    from .report import spacetime_figure
    from .store import write_atomic

    res, j, row = outcome.result, outcome.junction, outcome.row
    parquet = exp.setup.outputs["parquet"]
    try:
        out.mkdir(parents=True, exist_ok=True)
        wrote = [_write_trajectories(res, outcome.drivers, out / "trajectories", parquet)]
        for name, table in outcome.tables.items():
            wrote.append(_write_table(table, out / name, parquet))
        write_atomic(out / "measures.json", measures_json(outcome))
        wrote.append(out / "measures.json")
        controlled = list(getattr(j, "junction_ids", None) or (j.id,))
        wrote.append(write_run_info(out, run_info(exp, cond, row, j.net_path, controlled)))
        if "junctions" in outcome.measures:
            per = outcome.measures["junctions"]
            wrote.append(network_map(j.net_path, per, out / "map.png", j.vclass))
        sc = exp.scenario
        print(f"{sc.name} experiment {exp.index}/{sc.size} under {cond} (seed {exp.seed})")
        if exp.vehicles:
            wrote.append(spacetime_figure(res, j, exp.vehicles[0].id, out / "spacetime.png"))
            _print_one_shot(exp, res, row)
    finally:
        if res.trajectory_file is not None:  # the streamed table, kept for this command
            res.trajectory_file.unlink(missing_ok=True)
    if exp.setup.has_demand:
        _print_measures(outcome.measures, row)
    _print_monitors(outcome.measures)
    _print_people(outcome.measures)
    print(f"  wrote                  : {', '.join(str(p) for p in wrote)}")
    return wrote


#: what a ``run`` writes into its folder (an earlier run's copies are removed)
RUN_OUTPUTS = (
    "trajectories.*", "tripinfo.*", "collisions.*", "decisions.*", "ssm.*", "queues.*",
    "measures.json", "run.json", "junctions.*", "crossings.*", "map.png", "spacetime.png",
    "people_hits.*", "people.*",
)  # fmt: skip


def _drop_stale(out: Path, since: float) -> list[str]:
    """Remove the run outputs in ``out`` older than ``since`` (s since the
    epoch): files an earlier run into the same folder wrote and this one did
    not (they were kept beside the new ones without a word), said on stdout.
    Other files stay."""
    gone = []
    for pattern in RUN_OUTPUTS:
        for f in sorted(out.glob(pattern)):
            if f.is_file() and f.stat().st_mtime < since - 1.0:
                f.unlink()
                gone.append(f.name)
    if gone:
        print(f"  removed                : {', '.join(gone)} (an earlier run's, not this one's)")
    return gone


def _print_one_shot(exp, res, row) -> None:
    speeds = ", ".join(f"{v.id} {v.speed:g}" for v in exp.vehicles)
    print(f"  speeds (m/s)           : {speeds}")
    print(
        f"  arrived                : {len(res.arrival_time)}/{len(res.depart_time)}"
        f"{'  (timeout)' if res.timeout else ''}"
    )
    pairs = ", ".join(f"{c.a}-{c.b} at {c.time:.1f} s" for c in res.collisions) or "none"
    print(
        f"  collisions             : {pairs}  (SUMO {'agrees' if res.sumo_agrees else 'DISAGREES'})"
    )
    print(f"  max time to destination: {res.max_time_to_destination:.1f} s")
    label = f"braid from {exp.vehicles[0].id}'s view"
    print(f"  {label:23s}: {row['braid']}")
    if row.get("decisions"):
        print(
            f"  braid decisions        : {row['decisions']} ({row['chose_low']} chose v_low, "
            f"{row['unclassified_rollouts']} of {row['rollouts']} rollouts unclassifiable)"
        )


def _print_monitors(m: dict) -> None:
    """The monitors' verdicts: locks, starvation, speeding, unseen cars."""
    if "locks" not in m:
        return
    print(
        f"  locks                  : {m['locks']} ({m['lock_time_s']:.0f} s locked)"
        f"; longest stand {m['stand_max_s']:.0f} s, "
        f"{m['starved_vehicles']} starved (stood > threshold)"
    )
    print(
        f"  above the speed limit  : braid {100 * m['speeding_share_braid']:.1f} % of steps "
        f"({m['speeding_vehicles_braid']} vehicles, worst +{m['speeding_worst_braid_mps']:.1f} "
        f"m/s), SUMO {100 * m['speeding_share_sumo']:.1f} %"
    )
    if m["unobserved"] or m["unlocated"]:
        print(
            f"  unseen in a box        : {m['unobserved']} not in the junction's scene, "
            f"{m['unlocated']} in it without a place on its paths"
        )


def _shown(m: dict, key: str, fmt: str = ".1f") -> str:
    """Measure ``key`` of ``m`` formatted with ``fmt``; "n/a" when missing or NaN."""
    v = m.get(key)
    return "n/a" if v is None or (isinstance(v, float) and v != v) else format(v, fmt)


def _print_people(m: dict) -> None:
    """The people's measures: delay and its LOS, kerb waits, vehicles touching them."""
    if "people_entered" not in m:
        return

    f = functools.partial(_shown, m)

    print(
        f"  pedestrians            : {m['people_entered']} set out, {m['people_arrived']} "
        f"arrived; delay mean {f('ped_delay_mean_s')} s, p95 {f('ped_delay_p95_s')} s; "
        f"wait mean {f('ped_wait_mean_s')} s, LOS {m['ped_los'] or 'n/a'}; "
        f"longest kerb wait {f('kerb_wait_max_s')} s "
        f"({m['kerb_waits_over_10s']} over 10 s)"
    )
    print(
        f"  vehicles and people    : {m['ped_collisions']} touching (SUMO: "
        f"{m['ped_collisions_sumo']}); closest {f('ped_closest_m', '.2f')} m, "
        f"{m['ped_close_calls']} closer than 0.5 m; PET min {f('ped_pet_min_s')} s, "
        f"{m['ped_pet_conflicts']} under 2 s"
    )


def _print_queues(m: dict) -> None:
    """The largest queue (and its 95th percentile) per approach, and the delay
    per movement class."""
    queues = ", ".join(
        f"{k.split('.', 1)[1]} {v:.0f} (p95 {m.get('queue_p95.' + k.split('.', 1)[1], 0):.0f})"
        for k, v in m.items()
        if k.startswith("queue_max.")
    )
    if queues:
        print(f"  max queue (vehicles)   : {queues}")
    turns = ", ".join(
        f"{t} {m[f'turn.{t}.control_delay_mean_s']:.1f} s ({m[f'turn.{t}.los_control']})"
        for t in TURNS
        if f"turn.{t}.control_delay_mean_s" in m
    )
    if turns:
        print(f"  delay per movement     : {turns}")


def _print_measures(m: dict, row: dict | None = None) -> None:
    f = functools.partial(_shown, m)

    print(
        f"  window                 : {f('window_start_s', '.0f')}-{f('window_end_s', '.0f')} s, "
        f"{m['vehicles_entered']} entered, {m['vehicles_arrived']} arrived, "
        f"{m['in_network_end']} still in at the end, {m['waiting_to_enter_end']} waiting to enter"
    )
    print(
        f"  throughput             : {f('throughput_veh_h', '.0f')} veh/h "
        f"(demand {f('demand_veh_h', '.0f')} veh/h)"
    )
    if "junctions" in m:
        _print_network(m, f)
    else:
        _print_delays(m, f)
    if m.get("teleports"):
        print(
            f"  teleports              : {m['teleports']} (SUMO moved cars stuck for its "
            "time-to-teleport ahead on their routes: jams the run did not resolve)"
        )
    _print_queues(m)
    print(
        "  collisions per 1000    : "
        + ", ".join(
            f"{k} {m[f'collisions_per_1000.{k}']:.1f}"
            for k in ("junction", "rear_end", "insertion")
        )
        + " (SUMO: "
        + ", ".join(
            f"{k} {m[f'sumo_collisions_per_1000.{k}']:.1f}"
            for k in ("junction", "rear_end", "insertion")
        )
        + ")"
    )
    print(
        f"  SSM conflicts per 1000 : TTC < 1.5 s {f('ssm_ttc_per_1000')}, "
        f"PET < 2 s {f('ssm_pet_per_1000')}"
    )
    print(f"  vehicles               : {m['braid_vehicles']} braid, {m['sumo_vehicles']} SUMO")
    if m["braid_vehicles"]:
        print(
            f"  decisions              : {f('decisions_per_s')} /s, time p50 "
            f"{f('decision_time_ms.p50', '.2f')} ms, p99 {f('decision_time_ms.p99', '.2f')} ms, "
            f"max {f('decision_time_ms.max', '.2f')} ms"
        )
    if row and row.get("decisions"):
        print(
            f"  vehicles modelled      : mean {row['vehicles_modelled_mean']:.1f}, max "
            f"{row['vehicles_modelled_max']}; {row['approximate_decisions']} of "
            f"{row['decisions']} decisions approximate (over the rollout budget; "
            "per decision: decisions.csv)"
        )


def _print_network(m: dict, f, most: int = 12) -> None:
    """A network run's trips, distance and its junctions, the worst first."""
    print(
        f"  trips                  : {m['trips_completed']} completed in the window, "
        f"{m['trips_not_completed']} not completed at the end; travel time mean "
        f"{f('travel_time_mean_s')} s, delay (SUMO timeLoss) mean {f('delay_mean_s')} s, "
        f"p95 {f('delay_p95_s')} s"
    )
    print(
        f"  distance               : {f('vehicle_km', '.1f')} vehicle-km, collisions per "
        f"million vehicle-km {f('collisions_per_million_veh_km', '.1f')}"
    )
    per = m["junctions"]
    def worst(j: str) -> float:
        d = per[j]["delay_mean_s"]
        return -d if isinstance(d, float) and d == d else math.inf

    order = sorted(per, key=worst)
    print(f"  junctions ({len(per)}, worst delay first; all in junctions.csv):")
    for j in order[:most]:
        x = per[j]
        hits = sum(v for k, v in x.items() if k.startswith("collisions."))
        delay = x["delay_mean_s"]
        print(
            f"    {j:12s} {x['crossings']:5d} crossed, delay "
            f"{'n/a' if delay is None or delay != delay else format(delay, '.1f')} s "
            f"(LOS {x['los'] or 'n/a'}), queue max {x['queue_max']:.0f}, collisions {hits}"
        )


def _print_delays(m: dict, f) -> None:
    """SUMO's delay of the arrived, the control delay of every vehicle due,
    per approach, and the saturation flag (``f`` formats a measure)."""
    print(
        f"  delay (SUMO timeLoss)  : the {m['vehicles_arrived']} arrived: mean "
        f"{f('delay_mean_s')} s, p95 {f('delay_p95_s')} s, LOS {m.get('los') or 'n/a'}"
    )
    print(
        f"  control delay          : all {m.get('vehicles_due', 0)} due in the window "
        f"({m.get('vehicles_due_unfinished', 0)} not arrived, counted to the end): mean "
        f"{f('control_delay_mean_s')} s, p95 {f('control_delay_p95_s')} s, "
        f"LOS {m.get('los_control') or 'n/a'} (worst approach "
        f"{m.get('worst_approach') or 'n/a'}: LOS {m.get('los_control_worst') or 'n/a'})"
    )
    for e in sorted({k.split(".")[1] for k in m if k.startswith("approach.")}):
        p = f"approach.{e}."
        print(
            f"    {e:<20} : {f(p + 'demand_veh_h', '.0f')} veh/h due, "
            f"{f(p + 'throughput_veh_h', '.0f')} served, delay {f(p + 'control_delay_mean_s')} s, "
            f"LOS {m.get(p + 'los_control') or 'n/a'}, {m.get(p + 'waiting_end', 0)} waiting"
            + (", SATURATED" if m.get(p + "saturated") else "")
        )
    if m.get("saturated"):
        print(
            f"  SATURATED              : vehicles due and not yet arrived grew by "
            f"{f('backlog_growth_veh', '.0f')} over the window; the junction serves less "
            "than the demand (its delays are lower bounds)"
        )


def _tasks(sc, conds, indices):
    return [(sc.name, str(sc.source), c, i) for c in conds for i in indices]


def _indices(sc, quick: bool, limit: int | None) -> list[int]:
    if limit is not None and limit < 1:
        raise UsageError(f"--limit must be >= 1 (experiments), got {limit}")
    idx = list(range(sc.size))
    if quick:
        idx = sorted({int(round(x)) for x in np.linspace(0, sc.size - 1, min(6, sc.size))})
    if limit is not None:
        idx = idx[:limit]
    return idx


def _writable_out(out: Path) -> Path:
    """``out`` if a folder can be written there; refused before any work (it
    was found only after the whole simulation, with a raw OSError)."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file; give a folder")
    probe = next((p for p in (out, *out.parents) if p.exists()), Path.cwd())
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise UsageError(f"--out {out}: {probe} is not a writable folder")
    return out


def _run_sweep(tasks, out: Path, args):
    """run_tasks with the shared sweep options of the command line."""
    from .sweep import run_tasks

    if args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1 (worker processes), got {args.jobs}")
    _writable_out(out)

    return run_tasks(
        tasks,
        out,
        jobs=args.jobs,
        resume=args.resume,
        executor=args.executor,
        scheduler=args.scheduler,
        progress=not args.quiet,
    )


def cmd_sweep(args) -> int:
    sc = _load(args.scenario)
    _check_parquet(sc)
    conds = _conditions(args.conditions) if args.conditions else [sc.condition]
    out = Path(args.out or f"out/{sc.name}")
    tasks = _tasks(sc, conds, _indices(sc, False, args.limit))
    s = _run_sweep(tasks, out, args)
    print(f"{sc.name}: {_summary_line(s)} -> {out / 'results.csv'}")
    return 1 if s.failed else 0


def _summary_line(s) -> str:
    """A sweep's counts in words."""
    again = f" ({s.rerun} replacing stored rows: other inputs, failed or unreadable)"
    return (
        f"{s.done} run{again if s.rerun else ''}, {s.skipped} already done, "
        f"{s.failed} failed, {s.total} in all"
    )


def cmd_report(args) -> int:
    from .report import claims_markdown, write_report

    out = Path(args.dir)
    if not out.is_dir():
        raise UsageError(f"{out} is not a results folder")
    if (out / "run.json").is_file() and (out / "measures.json").is_file():
        return _report_run(out)  # a `run` folder: its summary again
    rep = write_report(out)
    print(rep["markdown"])
    if rep["claims"]:
        print(claims_markdown(rep["claims"]))
    print(f"wrote {', '.join(str(p) for p in rep['files'])}")
    return 1 if rep["failures"] else 0


def cmd_evaluate(args) -> int:
    from .evaluate import SUITES, load_suite, run_evaluation, suite_path

    named = _conditions(args.condition, "CONDITION")
    if len(named) != 1:
        raise UsageError(f"CONDITION: name one driver to judge, got {args.condition!r}")
    (driver,) = named
    path = suite_path(args.suite, CHECKOUT)
    if args.suite in SUITES and not path.is_file():
        raise UsageError(
            f"the shipped suites are in a checkout's scenarios/evaluate/ ({path} not found); "
            "pass a suite file"
        )
    suite = load_suite(path)
    soak = suite.vehicles > 0 or args.vehicles is not None
    vehicles = (args.vehicles or suite.vehicles) if soak else None
    seeds = args.seeds or (3 if suite.name == "full" else 1)
    if seeds < 1 or (vehicles is not None and vehicles < 1):
        raise UsageError("--seeds and --vehicles must be >= 1")
    out = _writable_out(Path(args.out or f"out/evaluate-{suite.name}-{driver}"))
    opts = {
        "jobs": args.jobs,
        "resume": args.resume,
        "executor": args.executor,
        "scheduler": args.scheduler,
        "progress": not args.quiet,
    }
    ev = run_evaluation(suite, driver, out, seeds=seeds, vehicles=vehicles, run_options=opts)
    print(f"{driver} on suite {suite.name}: {ev.done} run, {ev.failed} failed -> {out}")
    for line in ev.verdicts:
        print(f"  {line}")
    print(f"  wrote                  : {', '.join(str(f) for f in ev.files)}")
    return 1 if ev.failed else 0


def _scales(text: str) -> list[float]:
    try:
        scales = [float(x) for x in text.split(",") if x.strip()]
    except ValueError as exc:
        raise UsageError(f"--scales: {text!r} is not a comma-separated list of numbers") from exc
    if not scales or any(not math.isfinite(x) or x <= 0 for x in scales):
        raise UsageError(f"--scales: levels must be positive numbers, got {text!r}")
    return sorted(set(scales))


def cmd_capacity(args) -> int:
    from .capacity import DEFAULT_SCALES, capacity_tasks, write_capacity

    sc = _load(args.scenario)
    default = [sc.condition, conditions.REFERENCE_SUMO]
    conds = _conditions(args.conditions) if args.conditions else default
    scales = _scales(args.scales) if args.scales else list(DEFAULT_SCALES)
    seeds = args.seeds if args.seeds is not None else sc.repeats
    if seeds < 1 or not (args.delay_bound > 0):
        raise UsageError("--seeds must be >= 1 and --delay-bound > 0 (s)")
    try:
        tasks = capacity_tasks(sc, list(dict.fromkeys(conds)), scales, seeds)
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    out = Path(args.out or f"out/capacity-{sc.name}")
    s = _run_sweep(tasks, out, args)
    print(f"{sc.name}: {_summary_line(s)}")
    if s.failed == s.total:
        return 1
    text, files = write_capacity(out, args.delay_bound)
    print(text)
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 1 if s.failed else 0


def _report_run(out: Path) -> int:
    """The summary of a ``run`` folder from its run.json and measures.json."""
    info = json.loads((out / "run.json").read_text())
    m = json.loads((out / "measures.json").read_text())
    m = {k: (math.nan if v is None else v) for k, v in m.items()}  # strict JSON's nulls
    what = ", ".join(f"{k} {info[k]}" for k in ("scenario", "condition", "index") if k in info)
    print(f"{out}: {what}")
    if "vehicles_entered" in m:
        _print_measures(m)
    _print_monitors(m)
    queues = _read_table(out, "queues")
    if queues is not None:
        from .demand_report import queue_figure

        path = queue_figure(queues, out / "queue.png", what)
        print(f"  wrote                  : {path}")
    return 0


def _read_table(out: Path, name: str):
    """A table ``run`` wrote (CSV or Parquet), None when there is none."""
    import pandas as pd

    if (out / f"{name}.parquet").is_file():
        return pd.read_parquet(out / f"{name}.parquet")
    if (out / f"{name}.csv").is_file():
        return pd.read_csv(out / f"{name}.csv")
    return None


def cmd_paper(args) -> int:
    from .report import claims_markdown, write_report

    folder = Path(args.scenarios)
    out = Path(args.out or ("out/paper-quick" if args.quick else "out/paper"))
    reg = conditions.REGISTRY.values()
    braid = [c.name for c in reg if c.paper and c.kind == "braid"]
    native = [c.name for c in reg if c.paper and c.kind == "sumo"]
    tasks = []
    for stem in PAPER:
        sc = _load(folder / f"{stem}.toml")
        conds = list(braid)
        if not args.no_baselines and "inattentive" not in stem:
            conds += native  # SUMO's models: on the homogeneous scenarios only
        tasks += _tasks(sc, conds, _indices(sc, args.quick, args.limit))
    s = _run_sweep(tasks, out, args)
    rep = write_report(out)
    print(rep["markdown"])
    print(claims_markdown(rep["claims"]))
    print(f"{_summary_line(s)} -> {out}")
    return 1 if s.failed else 0


def cmd_animate(args) -> int:
    from .network_map import animate

    run_dir = Path(args.dir)
    if not (run_dir / "run.json").is_file():
        raise UsageError(f"{run_dir} is not a 'braid-junctions run' folder (no run.json)")
    if args.every <= 0 or args.fps <= 0:
        raise UsageError("--every and --fps must be > 0")
    try:
        path = animate(
            run_dir, args.out, fps=args.fps, every=args.every, start=args.start, end=args.end
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    print(f"wrote {path}")
    return 0


_GROUPS = (
    ("recommended", "Recommended for real traffic"),
    ("baseline", "SUMO's own junction models (baselines)"),
    ("paper", "The paper's conditions (the reproduction)"),
    ("history", "Earlier stages of the braid driver (EXPERIMENTS.md has their numbers)"),
)


def cmd_conditions(args) -> int:
    width = max(len(n) for n in conditions.names())
    for group, title in _GROUPS:
        members = [c for c in conditions.REGISTRY.values() if conditions.group_of(c) == group]
        if not members:
            continue
        print(f"{title}:")
        for c in members:
            version = f" [{c.version}]" if c.version != c.name else ""
            print(f"  {c.name:{width}s}  {c.description}{version}")
    return 0


def _animate_parser(sub) -> None:
    an = sub.add_parser("animate", help="an animation (GIF or MP4) of a run folder")
    an.add_argument("dir", help="a folder written by 'braid-junctions run'")
    an.add_argument("--out", help="file to write (default DIR/animation.gif; .mp4 needs ffmpeg)")
    an.add_argument("--every", type=float, default=0.5, help="s of run time per frame")
    an.add_argument("--fps", type=int, default=10, help="frames per second")
    an.add_argument("--start", type=float, default=0.0, help="first frame's run time (s)")
    an.add_argument("--end", type=float, help="last frame's run time (s)")
    an.set_defaults(func=cmd_animate)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="braid-junctions",
        description="Braid-coordinated driving at unsignalized junctions, on SUMO.",
    )
    p.add_argument("-v", "--verbose", action="count", default=0, help="more logging (-vv)")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one experiment and print a summary")
    r.add_argument("scenario", help="scenario file (.toml)")
    r.add_argument(
        "--condition",
        help=f"one of {', '.join(conditions.names())} (default: the scenario's; "
        "braid-junctions conditions describes them)",
    )
    r.add_argument("--index", type=int, default=0, help="experiment of the sweep (default 0)")
    r.add_argument("--gui", action="store_true", help="watch it in sumo-gui (needs a display)")
    r.add_argument("--out", help="output folder (default out/run-<scenario>-<cond>-<index>)")
    r.set_defaults(func=cmd_run)

    def sweep_opts(q):
        q.add_argument(
            "--jobs",
            type=int,
            default=os.cpu_count() or 1,
            help="worker processes (default: all cores)",
        )
        q.add_argument("--resume", action="store_true", help="finish an interrupted sweep")
        q.add_argument("--executor", choices=("local", "dask"), default="local")
        q.add_argument("--scheduler", help="Dask scheduler address ('local': a LocalCluster)")
        q.add_argument("--quiet", action="store_true", help="no progress bar")

    s = sub.add_parser("sweep", help="run every experiment of a scenario's sweep")
    s.add_argument("scenario", help="scenario file (.toml)")
    s.add_argument("--conditions", help="comma-separated conditions (default: the scenario's)")
    s.add_argument("--out", help="results folder (default out/<scenario>)")
    s.add_argument("--limit", type=int, help="only the first N experiments")
    sweep_opts(s)
    s.set_defaults(func=cmd_sweep)

    rp = sub.add_parser("report", help="tables, claims and figures from a results folder")
    rp.add_argument("dir", help="results folder")
    rp.set_defaults(func=cmd_report)

    pp = sub.add_parser("paper", help="the paper's whole protocol, then the report")
    pp.add_argument("--quick", action="store_true", help="6 experiments per scenario")
    pp.add_argument("--out", help="results folder (default out/paper or out/paper-quick)")
    pp.add_argument("--scenarios", default=str(PAPER_SCENARIOS), help="folder of the s1..s3 files")
    pp.add_argument("--limit", type=int, help="only the first N experiments per scenario")
    pp.add_argument("--no-baselines", action="store_true", help="skip the SUMO-native rows")
    sweep_opts(pp)
    pp.set_defaults(func=cmd_paper)

    _animate_parser(sub)
    _evaluate_parser(sub, sweep_opts)
    _capacity_parser(sub, sweep_opts)

    cp = sub.add_parser("conditions", help="list every condition with its description")
    cp.set_defaults(func=cmd_conditions)
    return p


def _evaluate_parser(sub, sweep_opts) -> None:
    ev = sub.add_parser(
        "evaluate", help="judge a driver: a suite of scenarios beside SUMO's models, with verdicts"
    )
    ev.add_argument("condition", help="the driver to judge (a condition)")
    ev.add_argument(
        "--suite",
        default="quick",
        help="quick, full, soak (scenarios/evaluate/) or a suite file (default quick)",
    )
    ev.add_argument("--seeds", type=int, help="seeds per flow (1; full: 3; soak: per batch)")
    ev.add_argument("--vehicles", type=int, help="soak: braid vehicles to reach (the suite's)")
    ev.add_argument("--out", help="results folder (default out/evaluate-<suite>-<condition>)")
    sweep_opts(ev)
    ev.set_defaults(func=cmd_evaluate)


def _capacity_parser(sub, sweep_opts) -> None:
    ca = sub.add_parser(
        "capacity",
        help="a junction's capacity: the scenario's flows scaled through demand levels, "
        "served against offered per condition",
    )
    ca.add_argument("scenario", help="scenario file (.toml) with [[flows]]")
    ca.add_argument(
        "--conditions",
        help="comma-separated conditions (default: the scenario's and SUMO-priority)",
    )
    ca.add_argument(
        "--scales", help="demand levels, times the file's rates (default 0.5,0.75,1,1.25,1.5)"
    )
    ca.add_argument("--seeds", type=int, help="seeds per level (default: the file's repeats)")
    ca.add_argument(
        "--delay-bound",
        type=float,
        default=35.0,
        help="s of mean control delay a served level may have (default 35: HCM's LOS E)",
    )
    ca.add_argument("--out", help="results folder (default out/capacity-<scenario>)")
    sweep_opts(ca)
    ca.set_defaults(func=cmd_capacity)


def _check_kernel() -> None:
    """A bad BRAID_KERNEL is refused before anything runs (not in a worker)."""
    try:
        kernel.current()
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(
        level=(logging.WARNING, logging.INFO, logging.DEBUG)[min(args.verbose, 2)],
        format="%(levelname)s %(name)s: %(message)s",
    )
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    resumable = ("sweep", "paper", "evaluate", "capacity")
    hint = " (rerun with --resume to finish)" if args.command in resumable else ""
    try:
        _check_kernel()
        return args.func(args)
    except (ScenarioError, NetworkError, UsageError, FileExistsError, FileNotFoundError) as exc:
        print(f"braid-junctions: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"braid-junctions: interrupted{hint}", file=sys.stderr)
        return 130
    except Terminated:
        print(f"braid-junctions: terminated{hint}", file=sys.stderr)
        return 143
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["main"]
