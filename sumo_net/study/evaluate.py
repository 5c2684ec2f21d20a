"""The evaluation this project judges a driver by (``braid-junctions evaluate``).

A **suite** is a TOML file (``scenarios/evaluate/<name>.toml``) listing cases:
scenario files, which of their experiments to run (``every``: every k-th one),
``[run]`` values to replace (a shorter ``duration`` or ``warmup``) and whether
``--seeds`` sets how many seeds each point runs with (``seeded``, default: the
cases with demand; the one-shot protocols are deterministic experiments).
Every case runs under the driver being judged and under the suite's
``baselines`` (SUMO's junction models) into one results folder, resumable like
a sweep. The summary (:func:`summarize`) has, per case and condition, the mean
and the 95 % interval over the runs of every headline measure and monitor, and
one verdict line per monitor for the judged driver.

``--suite soak`` (:func:`soak_batches`) repeats the soak suite's cases with new
seeds until the judged driver has driven a number of vehicles, and bounds its
collision rate per vehicle (the rule of three when it has none: fewer than
3 / N at 95 %).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .scenario import load_scenario, scenario_ref
from .scenario_types import ScenarioError
from .stats import interval

#: The shipped suites (scenarios/evaluate/<name>.toml).
SUITES = ("quick", "full", "soak", "capacity")

#: The measures of the summary table: (column, what it is).
MEASURES = (
    ("throughput_veh_h", "veh/h served in the window"),
    ("control_delay_mean_s", "control delay, s"),
    ("max_time_to_junction_exit", "one-shot: s until the last car left the box"),
    ("collisions", "collisions (our footprint test)"),
    ("sumo_collisions", "collisions SUMO counted"),
    ("teleports", "SUMO teleports"),
    ("locks", "locks"),
    ("starved_vehicles", "cars that stood over the threshold"),
    ("stand_max_s", "longest stand, s"),
    ("speeding_share_braid", "share of braid steps above the limit"),
    ("speeding_worst_braid_mps", "worst excess over the limit, m/s"),
    ("unobserved", "cars in a box unseen by its scene"),
    ("unlocated", "cars in a box seen without a place on its paths"),
    ("ped_collisions", "vehicles touching people (our geometry)"),
    ("ped_delay_mean_s", "pedestrian delay, s"),
    ("kerb_wait_max_s", "longest wait at a kerb, s"),
)


@dataclass(frozen=True)
class Case:
    """One scenario of a suite: ``every`` k-th experiment, ``run`` overrides."""

    scenario: Path
    every: int = 1
    run: tuple[tuple[str, Any], ...] = ()
    seeded: bool | None = None


@dataclass(frozen=True)
class Suite:
    """A named list of cases and the baselines run beside the judged driver."""

    name: str
    description: str
    cases: tuple[Case, ...]
    baselines: tuple[str, ...]
    #: soak: braid vehicles to reach (``--vehicles`` overrides)
    vehicles: int = 0


def suite_path(name_or_path: str, root: Path) -> Path:
    """A shipped suite's file (``root``/scenarios/evaluate/NAME.toml) or a file."""
    if name_or_path in SUITES:
        return root / "scenarios" / "evaluate" / f"{name_or_path}.toml"
    return Path(name_or_path)


def load_suite(path: Path) -> Suite:
    """Read and check a suite file; every case's scenario is loaded (and so
    validated) with its overrides before anything runs."""
    if not path.is_file():
        raise ScenarioError(f"{path}: suite file not found")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc
    allowed = {"name", "description", "baselines", "case", "vehicles"}
    if extra := sorted(set(data) - allowed):
        raise ScenarioError(f"{path}: unknown key(s) {extra}; allowed: {sorted(allowed)}")
    cases = []
    for i, c in enumerate(data.get("case", [])):
        where = f"{path}: case[{i}]"
        if "scenario" not in c:
            raise ScenarioError(f"{where}: 'scenario' (a scenario file) is required")
        every = c.get("every", 1)
        if not (isinstance(every, int) and every >= 1):
            raise ScenarioError(f"{where}.every must be an integer >= 1, got {every!r}")
        run = {k: c[k] for k in ("duration", "warmup") if k in c}
        if extra := sorted(set(c) - {"scenario", "every", "seeded", *run}):
            raise ScenarioError(f"{where}: unknown key(s) {extra}")
        seeded = c.get("seeded")
        if seeded is not None and not isinstance(seeded, bool):
            raise ScenarioError(f"{where}.seeded must be true or false, got {seeded!r}")
        case = Case((path.parent / c["scenario"]).resolve(), every, tuple(run.items()), seeded)
        try:
            load_scenario(case.scenario, dict(case.run))
        except ScenarioError as exc:
            raise ScenarioError(f"{where}: {exc}") from exc
        cases.append(case)
    if not cases:
        raise ScenarioError(f"{path}: a suite needs at least one [[case]]")
    return Suite(
        data.get("name", path.stem),
        data.get("description", ""),
        tuple(cases),
        tuple(data.get("baselines", ())),
        int(data.get("vehicles", 0)),
    )


def suite_tasks(
    suite: Suite, conditions: list[str], seeds: int = 1, first_seed: int = 0
) -> list[tuple[str, str, str, int]]:
    """The sweep tasks of a suite under ``conditions``: every ``every``-th point
    of each case's sweep; a seeded case runs each point with ``seeds`` seeds
    (its ``[run] repeats`` replaced), from the ``first_seed``-th on (the soak's
    batches; seed k is the file's k-th repeat, so seed 0 is the file's own run)."""
    if seeds < 1 or first_seed < 0:
        raise ValueError(f"seeds must be >= 1 and first_seed >= 0, got {seeds}, {first_seed}")
    tasks = []
    for case in suite.cases:
        base = load_scenario(case.scenario, dict(case.run))
        seeded = case.seeded if case.seeded is not None else base.base.has_demand
        run = dict(case.run)
        if seeded:
            run["repeats"] = first_seed + seeds
        sc = load_scenario(case.scenario, run or None)
        ref = scenario_ref(case.scenario, run or None)
        for index in range(sc.size):
            point, repeat = divmod(index, sc.repeats)
            if point % case.every or (seeded and repeat < first_seed):
                continue  # not this case's k-th point, or an earlier batch's seed
            tasks += [(sc.name, ref, c, index) for c in conditions]
    return tasks


def summarize(results: pd.DataFrame, driver: str) -> tuple[pd.DataFrame, list[str]]:
    """The suite's table (one row per case and condition: runs, then per
    measure its mean and 95 % interval) and the judged ``driver``'s verdict
    lines, one per monitor."""
    rows = []
    err = results["error"] if "error" in results else pd.Series(index=results.index)
    ok = results[err.isna() | (err.astype(str) == "")]
    for (scenario, condition), g in ok.groupby(["scenario", "condition"], sort=False):
        row: dict = {"scenario": scenario, "condition": condition, "runs": len(g)}
        for col, _ in MEASURES:
            if col in g:
                row[col], row[f"{col}.ci95"] = interval(g[col])
        rows.append(row)
    table = pd.DataFrame(rows)
    if len(table):
        # the judged driver first within each case, the baselines after it
        table["_first"] = table.condition != driver
        table = table.sort_values(["scenario", "_first"], kind="stable").drop(columns="_first")
    return table, verdicts(ok[ok.condition == driver], len(results) - len(ok))


def _total(df: pd.DataFrame, col: str) -> float:
    return float(pd.to_numeric(df[col], errors="coerce").fillna(0).sum()) if col in df else 0.0


def _where(df: pd.DataFrame, col: str) -> str:
    if col not in df:
        return ""
    hit = df[pd.to_numeric(df[col], errors="coerce").fillna(0) > 0]
    names = sorted(set(hit.scenario))
    return f" (in {', '.join(names)})" if names else ""


def verdicts(mine: pd.DataFrame, failed: int) -> list[str]:
    """One line per monitor over the judged driver's runs: ``clean`` or what
    was found and where."""
    n = len(mine)
    vehicles = _total(mine, "braid_vehicles")
    out = [
        f"runs: {n} of the judged driver, {failed} failed runs in all, "
        f"{vehicles:.0f} braid vehicles"
    ]

    def line(label: str, col: str, unit: str = "") -> None:
        x = _total(mine, col)
        verdict = "clean" if x == 0 else f"FOUND {x:g}{unit}{_where(mine, col)}"
        out.append(f"{label:<12}: {verdict}")

    line("collisions", "collisions")
    line("locks", "locks")
    line("starvation", "starved_vehicles", " starved cars")
    line("teleports", "teleports")
    speeding = pd.to_numeric(mine.get("speeding_share_braid"), errors="coerce")
    worst = pd.to_numeric(mine.get("speeding_worst_braid_mps"), errors="coerce")
    if speeding is None or not (speeding.fillna(0) > 0).any():
        out.append(f"{'speeding':<12}: clean")
    else:
        out.append(
            f"{'speeding':<12}: FOUND up to {100 * speeding.max():.1f} % of braid steps, worst "
            f"+{worst.max():.1f} m/s{_where(mine, 'speeding_share_braid')}"
        )
    missed, unplaced = _total(mine, "unobserved"), _total(mine, "unlocated")
    where = _where(mine, "unobserved") or _where(mine, "unlocated")
    found = f"FOUND {missed:g} not in the scene, {unplaced:g} without a place on its paths{where}"
    out.append(f"{'unobserved':<12}: " + ("clean" if missed + unplaced == 0 else found))
    if "people_entered" in mine:
        hit, kept = _total(mine, "ped_collisions"), _total(mine, "kerb_waits_over_10s")
        found = (
            f"FOUND {hit:g} people touched, {kept:g} kept over 10 s at a kerb"
            f"{_where(mine, 'ped_collisions') or _where(mine, 'kerb_waits_over_10s')}"
        )
        out.append(f"{'people':<12}: " + ("clean" if hit + kept == 0 else found))
    return out


def poisson_upper(k: int, level: float = 0.95) -> float:
    """The one-sided upper confidence bound of a Poisson mean after ``k``
    events: the mean at which k or fewer events have probability 1 - level
    (3.0 for k = 0 at 95 %: the rule of three). Bisection on the CDF (no SciPy
    among the dependencies for one quantile)."""
    alpha = 1.0 - level

    def cdf(lam: float) -> float:
        term = total = math.exp(-lam)
        for i in range(1, k + 1):
            term *= lam / i
            total += term
        return total

    lo, hi = 0.0, k + 10.0 * math.sqrt(k + 1.0) + 10.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cdf(mid) > alpha else (lo, mid)
    return hi


def collision_bound(collisions: int, vehicles: int) -> str:
    """The collision rate per vehicle with its 95 % upper bound (the rule of
    three, about 3 / N, when there was none)."""
    if vehicles <= 0:
        return "no braid vehicle ran"
    upper = poisson_upper(collisions) / vehicles
    return (
        f"{collisions} collisions in {vehicles} braid vehicles: "
        f"{collisions / vehicles:.2e} per vehicle, below {upper:.2e} at 95 %"
    )


def soak_batches(suite: Suite, driver: str, seeds_per_batch: int) -> Iterator[list]:
    """Task batches of the soak: each batch the next ``seeds_per_batch`` seeds
    of every case under the judged driver alone (the caller stops when enough
    vehicles have run)."""
    first = 0
    while True:
        yield suite_tasks(suite, [driver], seeds_per_batch, first_seed=first)
        first += seeds_per_batch


def _num(x: float) -> str:
    """A table cell: whole numbers from 100 on, three significant digits below."""
    if abs(x) < 1e-9:
        return "0"  # a rounding residue (an interval over equal values), not a value
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def table_markdown(table: pd.DataFrame) -> str:
    """The summary table as Markdown: mean +- 95 % interval per measure."""
    cols = [c for c, _ in MEASURES if c in table]
    head = "| scenario | condition | runs | " + " | ".join(cols) + " |"
    lines = [head, "|" + "---|" * (3 + len(cols))]
    for _, r in table.iterrows():
        cells = []
        for c in cols:
            m, h = r[c], r.get(f"{c}.ci95", np.nan)
            if m != m:
                cells.append("")
            elif h == h:
                cells.append(f"{_num(m)} ± {_num(h)}")
            else:
                cells.append(_num(m))
        lines.append(f"| {r.scenario} | {r.condition} | {r.runs} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


@dataclass
class Evaluation:
    """What :func:`run_evaluation` wrote and found: the summary table, the
    verdict lines (and the soak's collision bound), runs done and failed."""

    table: pd.DataFrame
    verdicts: list[str]
    done: int
    failed: int
    files: list[Path]


def run_evaluation(
    suite: Suite,
    driver: str,
    out: Path,
    *,
    seeds: int = 1,
    vehicles: int | None = None,
    run_options: dict | None = None,
) -> Evaluation:
    """Run ``suite`` for ``driver`` beside the suite's baselines into ``out``
    (a sweep folder: ``results.csv``, resumable with ``run_options["resume"]``)
    and write ``evaluation.md`` / ``evaluation.csv``. With ``vehicles`` (the
    soak) the driver alone runs batches of ``seeds`` new seeds per case until
    that many braid vehicles have run. ``run_options``: :func:`run_tasks`'s
    keywords (jobs, resume, executor, scheduler, progress)."""
    from .sweep import run_tasks

    opts = dict(run_options or {})
    done = failed = 0
    if vehicles is None:
        s = run_tasks(suite_tasks(suite, [driver, *suite.baselines], seeds), out, **opts)
        done, failed = s.done, s.failed
    else:
        for batch in soak_batches(suite, driver, seeds):
            s = run_tasks(batch, out, **{**opts, "resume": True})
            done, failed = done + s.done, failed + s.failed
            if _total(_results(out, driver), "braid_vehicles") >= vehicles:
                break
    results = pd.read_csv(out / "results.csv")
    table, lines = summarize(results, driver)
    if vehicles is not None:
        mine = results[results.condition == driver]
        lines.append(
            "soak        : "
            + collision_bound(int(_total(mine, "collisions")), int(_total(mine, "braid_vehicles")))
        )
    md = out / "evaluation.md"
    head = f"# Evaluation of {driver}: suite {suite.name}\n\n{suite.description}\n\n"
    legend = "\n".join(f"- `{c}`: {what}" for c, what in MEASURES)
    verdict = "\n".join(f"- {x}" for x in lines)
    body = f"{verdict}\n\n{table_markdown(table)}\n\nMean ± 95 % interval over runs.\n\n{legend}\n"
    md.write_text(head + body)
    table.to_csv(out / "evaluation.csv", index=False)
    return Evaluation(table, lines, done, failed, [md, out / "evaluation.csv"])


def _results(out: Path, driver: str) -> pd.DataFrame:
    df = pd.read_csv(out / "results.csv")
    return df[df.condition == driver]
