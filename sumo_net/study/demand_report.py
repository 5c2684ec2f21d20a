"""Tables and figures of demand studies (runs with flows on one junction):
delay, throughput and conflicts against demand per condition with 95 %
intervals over the seeds, the same per approach and per movement, and the
queue on each approach over one run's time.

A study's demand levels are grouped into *families*: the scenario's name
without a trailing ``_<number>`` (``turning_150`` ... ``turning_900`` form the
family ``turning``; a sweep over one scenario's rate is one family), so that
one curve joins the levels of one layout and a folder holding several layouts
(an evaluation) draws one curve per layout.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from . import conditions
from .delays import TURNS
from .network_report import network_rows
from .stats import interval, value_cell
from .window import level_of_service

#: Measures of a demand study, averaged over an experiment's repeats.
DEMAND_MEANS = (
    "throughput_veh_h",
    "delay_mean_s",
    "delay_p95_s",
    "in_network_end",
    "waiting_to_enter_end",
    "depart_delay_mean_s",
    "control_delay_mean_s",
    "control_delay_p95_s",
    "backlog_growth_veh",
    "collisions_per_1000.junction",
    "collisions_per_1000.rear_end",
    "collisions_per_1000.insertion",
    "sumo_collisions_per_1000.junction",
    "ssm_ttc_per_1000",
    "ssm_pet_per_1000",
    "stand_max_s",
    "starved_vehicles",
    # the people's, where a scenario has pedestrians (NaN in rows without)
    "ped_delay_mean_s",
    "ped_wait_mean_s",
    "kerb_wait_max_s",
    "kerb_waits_over_10s",
    "ped_collisions",
    "ped_collisions_sumo",
    "ped_close_calls",
    "ped_pet_conflicts",
)

#: Per-approach and per-movement columns of a run's row (``*`` an approach
#: edge or a movement: left, straight, right), summarized like the means.
DETAIL_PATTERNS = (
    r"approach\.[^.]+\.throughput_veh_h",
    r"approach\.[^.]+\.demand_veh_h",
    r"approach\.[^.]+\.control_delay_mean_s",
    r"queue_p95\.[^.]+",
    r"queue_max\.[^.]+",
    r"turn\.[^.]+\.control_delay_mean_s",
)

_NUMBER_SUFFIX = re.compile(r"_\d+(\.\d+)?$")


def family(scenario: str) -> str:
    """The layout a scenario's demand level belongs to: its name without a
    trailing ``_<number>``."""
    return _NUMBER_SUFFIX.sub("", scenario) or scenario


def demand_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of runs with demand flows on one junction that did not fail."""
    if df.empty or "demand_veh_h" not in df or "throughput_veh_h" not in df:
        return df.iloc[0:0]
    ok = df[(df["error"].fillna("") == "") & (df["demand_veh_h"].fillna(0) > 0)]
    return ok[~network_rows(ok)]  # networks have their own table


def demand_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per family, condition and demand level (veh/h per approach): runs, the
    mean and 95 % interval half width (``<measure>.ci95``) of
    :data:`DEMAND_MEANS` and of the per-approach and per-movement columns over
    the runs, the level of service of the mean delays (the control delay's F
    when most runs were saturated, as the HCM does when demand exceeds
    capacity), the runs that were saturated, the worst approach's LOS over the
    runs, the largest queue on any approach (mean over runs) and the decision
    time p99 (ms, the largest over runs)."""
    ok = demand_rows(df).copy()
    if ok.empty:
        return pd.DataFrame()
    ok["family"] = ok["scenario"].astype(str).map(family)
    ok["demand"] = ok["demand_veh_h_per_approach"].astype(float).round(0)
    # levels of a pedestrian study differ in people, not vehicles (NaN: no people)
    people = ok["ped_demand_h_per_flow"] if "ped_demand_h_per_flow" in ok else np.nan
    ok["people"] = pd.Series(people, index=ok.index, dtype=float).round(0)
    queues = [c for c in ok.columns if c.startswith("queue_max.")]
    ok["queue_max"] = ok[queues].max(axis=1) if queues else np.nan
    detail = [c for c in ok.columns if any(re.fullmatch(p, c) for p in DETAIL_PATTERNS)]
    rows = []
    keys = ["family", "condition", "demand", "people"]
    for (fam, cond, level, walk), g in ok.groupby(keys, sort=False, dropna=False):
        r = {"family": fam, "condition": cond, "demand_veh_h_per_approach": level, "runs": len(g)}
        r["ped_demand_h_per_flow"] = walk
        for c in (*DEMAND_MEANS, *detail):
            r[c], r[f"{c}.ci95"] = interval(g[c]) if c in g else (math.nan, math.nan)
        r["los"] = level_of_service(r["delay_mean_s"])
        r.update(_saturation(g))
        r["los_control"] = (
            "F" if 2 * r["saturated_runs"] > len(g) else level_of_service(r["control_delay_mean_s"])
        )
        r["queue_max"] = float(g["queue_max"].astype(float).mean())
        p99 = g.get("decision_time_ms.p99")
        r["decision_time_ms.p99"] = float(p99.astype(float).max()) if p99 is not None else math.nan
        rows.append(r)
    out = pd.DataFrame(rows)
    order = {c: k for k, c in enumerate(conditions.names())}
    out["order"] = out["condition"].map(order).fillna(len(order))
    by = ["family", "order", "demand_veh_h_per_approach", "ped_demand_h_per_flow"]
    out = out.sort_values(by).drop(columns="order")
    return out.reset_index(drop=True)


def _saturation(g: pd.DataFrame) -> dict:
    """Of one condition and demand level's runs: how many were saturated, and
    the worst approach LOS among them (with its approach)."""
    sat = g["saturated"] if "saturated" in g else pd.Series(dtype=object)
    saturated = int(sat.map(lambda v: v is True or str(v).lower() == "true").sum())
    worst, where = "", ""
    if "los_control_worst" in g:
        for los, e in zip(g["los_control_worst"], g.get("worst_approach", g.index), strict=True):
            if isinstance(los, str) and los and los > worst:
                worst, where = los, str(e)
    return {"saturated_runs": saturated, "los_control_worst": worst, "worst_approach": where}


def mean_cell(r: dict, col: str, fmt: str = ".1f") -> str:
    """A mean with its 95 % interval when there is one; n/a when unknown."""
    m, h = r.get(col, math.nan), r.get(f"{col}.ci95", math.nan)
    if m != m:
        return "n/a"
    return format(m, fmt) + (f" ± {format(h, fmt)}" if h == h else "")


def demand_markdown(summary: pd.DataFrame) -> str:
    """The demand table: one row per family, condition and demand level, the
    means ± their 95 % interval over the runs."""

    f = value_cell
    lines = [
        "| layout | condition | demand veh/h/approach | runs | throughput veh/h | "
        "control delay mean s, every vehicle due | control delay p95 s | LOS | "
        "worst approach LOS | saturated runs | SUMO timeLoss of the arrived: mean (p95) s | "
        "max queue | longest stand s | starved | left in (waiting to enter) | "
        "collisions /1000 junction, rear-end, insertion | "
        "SSM TTC<1.5 / PET<2 per 1000 | decision p99 ms |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in summary.to_dict("records"):
        worst = r.get("los_control_worst") or "n/a"
        if r.get("worst_approach"):
            worst += f" ({r['worst_approach']})"
        layout = r["family"]
        walk = r.get("ped_demand_h_per_flow", math.nan)
        if walk == walk:  # a pedestrian study's level (people.md has their measures)
            layout += f" ({walk:.0f} people/h per flow)"
        lines.append(
            f"| {layout} | {r['condition']} | {r['demand_veh_h_per_approach']:.0f} | "
            f"{r['runs']} | {mean_cell(r, 'throughput_veh_h', '.0f')} | "
            f"{mean_cell(r, 'control_delay_mean_s')} | {mean_cell(r, 'control_delay_p95_s')} | "
            f"{r['los_control'] or 'n/a'} | {worst} | {r.get('saturated_runs', 0)} of "
            f"{r['runs']} | {f(r['delay_mean_s'])} ({f(r['delay_p95_s'])}) | "
            f"{f(r['queue_max'])} | {mean_cell(r, 'stand_max_s', '.0f')} | "
            f"{f(r['starved_vehicles'])} | "
            f"{f(r['in_network_end'])} ({f(r['waiting_to_enter_end'])}) | "
            f"{f(r['collisions_per_1000.junction'])}, "
            f"{f(r['collisions_per_1000.rear_end'])}, {f(r['collisions_per_1000.insertion'])} | "
            f"{f(r['ssm_ttc_per_1000'])} / {f(r['ssm_pet_per_1000'])} | "
            f"{f(r['decision_time_ms.p99'], '.2f')} |"
        )
    return "\n".join(lines) + "\n\nMeans ± 95 % interval over the runs (seeds).\n"


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, title: str = "") -> Path:
    """Lay out, write and close one figure."""
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


def _curve(
    ax, g: pd.DataFrame, col: str, label: str, style: str = "-", *, color: str | None = None
) -> None:
    """One line against demand with its 95 % interval as error bars."""
    if col not in g or g[col].isna().all():
        return
    err = g.get(f"{col}.ci95")
    ax.errorbar(
        g.demand_veh_h_per_approach,
        g[col],
        yerr=None if err is None else err.fillna(0),
        fmt=style,
        marker="o",
        capsize=3,
        label=label,
        color=color,
    )


def line_style(cond: str) -> str:
    return "--" if conditions.kind_of(cond) == "sumo" else "-"


def demand_figures(summary: pd.DataFrame, out: Path) -> list[Path]:
    """Per family: ``demand_<family>.png`` (delay, throughput, longest stand and
    junction collisions against demand, one line per condition, SUMO's models
    dashed), ``approaches_<family>.png`` (per condition: each approach's served
    flow, control delay and queue p95) and ``movements_<family>.png`` (control
    delay of left, straight and right turns per condition). Error bars: 95 %
    intervals over the runs."""
    paths = []
    for fam, g in summary.groupby("family", sort=True):
        paths.append(_overview_figure(g, Path(out) / f"demand_{fam}.png"))
        paths.append(_approach_figure(g, Path(out) / f"approaches_{fam}.png"))
        if any(c.startswith("turn.") for c in g.columns if g[c].notna().any()):
            paths.append(_movement_figure(g, Path(out) / f"movements_{fam}.png"))
    return paths


def _overview_figure(summary: pd.DataFrame, path: Path) -> Path:
    plt = pyplot()
    panels = (
        ("control_delay_mean_s", "control delay, every vehicle due (s/veh)"),
        ("throughput_veh_h", "throughput (veh/h)"),
        ("stand_max_s", "longest stand of a car (s)"),
        ("collisions_per_1000.junction", "junction collisions per 1000 veh"),
    )
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.4))
    for ax, (col, label) in zip(axes, panels, strict=True):
        for cond, g in summary.groupby("condition", sort=False):
            _curve(ax, g, col, cond, line_style(cond))
        ax.set_xlabel("demand (veh/h per approach)")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    return save_figure(fig, path, f"{summary.family.iloc[0]}: means and 95 % intervals over seeds")


def _approaches(summary: pd.DataFrame) -> list[str]:
    """The approach edges with demand somewhere in ``summary``, in column order."""
    out = []
    for c in summary.columns:
        m = re.fullmatch(r"approach\.([^.]+)\.demand_veh_h", c)
        if m and (summary[c].fillna(0) > 0).any():
            out.append(m.group(1))
    return out


def _approach_figure(summary: pd.DataFrame, path: Path) -> Path:
    plt = pyplot()
    rows = (
        ("approach.{}.throughput_veh_h", "served (veh/h)"),
        ("approach.{}.control_delay_mean_s", "control delay (s/veh)"),
        ("queue_p95.{}", "queue p95 (vehicles)"),
    )
    conds = list(dict.fromkeys(summary.condition))
    edges = _approaches(summary)
    fig, axes = plt.subplots(
        len(rows), len(conds), figsize=(3.6 * len(conds), 2.8 * len(rows)), squeeze=False
    )
    for j, cond in enumerate(conds):
        g = summary[summary.condition == cond]
        for i, (column, label) in enumerate(rows):
            ax = axes[i][j]
            for k, edge in enumerate(edges):
                _curve(ax, g, column.format(edge), edge, color=f"C{k}")
            ax.set_ylabel(label)
            if i == 0:
                ax.set_title(cond, fontsize=9)
                ax.legend(fontsize=7)
            if i == len(rows) - 1:
                ax.set_xlabel("demand (veh/h per approach)")
    title = f"{summary.family.iloc[0]}: per approach (95 % intervals over seeds)"
    return save_figure(fig, path, title)


def _movement_figure(summary: pd.DataFrame, path: Path) -> Path:
    plt = pyplot()
    moves = [
        m for m in TURNS if f"turn.{m}.control_delay_mean_s" in summary
    ]
    fig, axes = plt.subplots(1, len(moves), figsize=(4 * len(moves), 3.4), squeeze=False)
    for ax, m in zip(axes[0], moves, strict=True):
        for cond, g in summary.groupby("condition", sort=False):
            _curve(ax, g, f"turn.{m}.control_delay_mean_s", cond, line_style(cond))
        ax.set_title(m)
        ax.set_xlabel("demand (veh/h per approach)")
        ax.set_ylabel("control delay (s/veh)")
    axes[0][0].legend(fontsize=7)
    title = f"{summary.family.iloc[0]}: per movement (95 % intervals over seeds)"
    return save_figure(fig, path, title)


def queue_figure(queues: pd.DataFrame, path: Path, title: str = "") -> Path:
    """One run's queue on each approach over time (``queues``: the run's
    queues table, a ``time`` column in s and one column per approach edge)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.4))
    for edge in (c for c in queues.columns if c != "time"):
        ax.step(queues.time, queues[edge], where="pre", label=edge)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("queued vehicles (most in each bin)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    return save_figure(fig, path)
