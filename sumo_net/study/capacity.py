"""A junction's capacity under each driver: the scenario's demand scaled through
levels (``flows.*.scale``), every level run under each condition with several
seeds, and per level what was offered, what was served, the control delay and
the worst-served approach; the capacity of a driver is the highest level it
serves with bounded delay and no approach left behind.

Units: veh/h, s. A level is *served* when the throughput reaches
:data:`SERVED_SHARE` of the demand, the mean control delay stays at most the
delay bound (HCM's level of service E at an unsignalized junction begins at
35 s), every approach gets at least :data:`SERVED_SHARE` of its own demand and
no car stood longer than the starvation threshold and the backlog did not grow
over the window in most seeds (the measures' ``saturated``: HCM's v/c < 1
sense); the seeds' means decide.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from .scenario import Scenario, scenario_ref

#: demand levels (times the file's rates) when none are given
DEFAULT_SCALES = (0.5, 0.75, 1.0, 1.25, 1.5)
#: s of mean control delay up to which a level counts as served (HCM: LOS E
#: begins at 35 s at a two-way or all-way stop)
DELAY_BOUND = 35.0
#: share of the demand a level (and each approach) must be served to count
SERVED_SHARE = 0.95
SCALE = "flows.*.scale"


def capacity_tasks(
    sc: Scenario, conditions: Sequence[str], scales: Sequence[float], seeds: int
) -> list[tuple[str, str, str, int]]:
    """The sweep tasks: every condition at every level, ``seeds`` repeats each
    (the file's own sweep is replaced by the levels)."""
    if not sc.base.flows:
        raise ValueError(
            f"{sc.source}: a capacity run scales the [[flows]]; this scenario has none"
        )
    if not scales or any(not np.isfinite(x) or x <= 0 for x in scales):
        raise ValueError(f"demand levels must be positive numbers, got {list(scales)}")
    ref = scenario_ref(sc.source, {"repeats": seeds}, {SCALE: [float(x) for x in scales]})
    n = len(scales) * seeds
    return [(sc.name, ref, c, i) for c in conditions for i in range(n)]


def _approaches(df: pd.DataFrame) -> list[str]:
    return sorted(
        c[len("approach.") : -len(".throughput_veh_h")]
        for c in df.columns
        if c.startswith("approach.") and c.endswith(".throughput_veh_h")
    )


def level_rows(results: pd.DataFrame) -> pd.DataFrame:
    """Per experiment: the level, offered and served (veh/h), delay (s), the
    worst approach's served share of its own demand and its share of all
    served, the longest stand (s), starved cars and junction collisions."""
    df = results[results.get("error", pd.Series(index=results.index)).isna()].copy()
    arms = _approaches(df)
    own = pd.DataFrame(
        {
            a: df[f"approach.{a}.throughput_veh_h"] / df[f"approach.{a}.demand_veh_h"]
            for a in arms
            if f"approach.{a}.demand_veh_h" in df
        }
    )
    total = df[[f"approach.{a}.throughput_veh_h" for a in arms]].sum(axis=1)
    share = pd.DataFrame({a: df[f"approach.{a}.throughput_veh_h"] / total for a in arms})
    return pd.DataFrame(
        {
            "condition": df["condition"],
            "scale": df[SCALE].astype(float),
            "offered_veh_h": df["demand_veh_h"],
            "served_veh_h": df["throughput_veh_h"],
            "delay_s": df["control_delay_mean_s"],
            "worst_served_share": own.min(axis=1) if len(own.columns) else np.nan,
            "worst_share_of_all": share.min(axis=1) if arms else np.nan,
            "saturated": df["saturated"].astype(bool) if "saturated" in df else False,
            "stand_max_s": df["stand_max_s"],
            "starved": df["starved_vehicles"],
            "collisions": df["collisions_per_1000.junction"]
            * df["braid_vehicles"].add(df["sumo_vehicles"], fill_value=0)
            / 1000.0,
        }
    )


def level_table(rows: pd.DataFrame, delay_bound: float = DELAY_BOUND) -> pd.DataFrame:
    """Per condition and level: the seeds' means (served also its min and max),
    the worst stand, starved cars and collisions in all seeds, and whether the
    level is served (module docstring)."""
    g = rows.groupby(["condition", "scale"], sort=True)
    t = g.agg(
        seeds=("served_veh_h", "size"),
        offered_veh_h=("offered_veh_h", "mean"),
        served_veh_h=("served_veh_h", "mean"),
        served_min=("served_veh_h", "min"),
        served_max=("served_veh_h", "max"),
        delay_s=("delay_s", "mean"),
        worst_served_share=("worst_served_share", "mean"),
        worst_share_of_all=("worst_share_of_all", "mean"),
        saturated=("saturated", "mean"),
        stand_max_s=("stand_max_s", "max"),
        starved=("starved", "sum"),
        collisions=("collisions", "sum"),
    ).reset_index()
    t["served"] = (
        (t.served_veh_h >= SERVED_SHARE * t.offered_veh_h)
        & (t.delay_s <= delay_bound)
        & (t.worst_served_share >= SERVED_SHARE)
        & (t.starved == 0)
        & (t.saturated < 0.5)
    )
    return t


def capacities(table: pd.DataFrame) -> pd.DataFrame:
    """Per condition: the highest demand served (the last served level below
    the first level that is not: a level above an unserved one does not count)
    and the most it served at any level (veh/h)."""
    out = []
    for cond, t in table.groupby("condition", sort=False):
        t = t.sort_values("scale")
        ok = t.served.to_numpy()
        first_bad = int(np.argmin(ok)) if not ok.all() else len(ok)
        served = t.iloc[:first_bad]
        out.append(
            {
                "condition": cond,
                "capacity_veh_h": float(served.offered_veh_h.max()) if len(served) else 0.0,
                "at_scale": float(served.scale.max()) if len(served) else np.nan,
                "most_served_veh_h": float(t.served_veh_h.max()),
                "above_every_level": bool(ok.all()),
            }
        )
    return pd.DataFrame(out)


def capacity_markdown(table: pd.DataFrame, caps: pd.DataFrame, delay_bound: float) -> str:
    """The level table and the capacities as markdown."""
    lines = [
        "| condition | level | offered (veh/h) | served (veh/h, min-max) | control delay (s) "
        "| worst approach served | worst share of all | longest stand (s) | starved "
        "| collisions | served |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| {r.condition} | {r.scale:g} | {r.offered_veh_h:,.0f} | {r.served_veh_h:,.0f} "
            f"({r.served_min:,.0f}-{r.served_max:,.0f}) | {r.delay_s:.1f} "
            f"| {r.worst_served_share:.0%} | {r.worst_share_of_all:.0%} | {r.stand_max_s:.0f} "
            f"| {r.starved:.0f} | {r.collisions:.0f} | {'yes' if r.served else 'no'} |"
        )
    lines += ["", f"Capacity (delay at most {delay_bound:g} s, every approach served):", ""]
    for r in caps.itertuples():
        more = " (served at every level: higher levels needed)" if r.above_every_level else ""
        lines.append(
            f"- {r.condition}: {r.capacity_veh_h:,.0f} veh/h{more}; "
            f"most served at any level {r.most_served_veh_h:,.0f} veh/h"
        )
    return "\n".join(lines) + "\n"


def capacity_figure(rows: pd.DataFrame, path: Path, delay_bound: float) -> Path:
    """Served and control delay against offered demand, a line per condition
    (the seeds' means, their range as a band)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    top = float(rows.offered_veh_h.max())
    a.plot([0, top], [0, top], color="0.7", lw=1, ls="--", label="served = offered")
    for cond, d in rows.groupby("condition", sort=False):
        g = d.groupby("offered_veh_h")
        x = np.array(list(g.groups))
        (ln,) = a.plot(x, g.served_veh_h.mean(), marker="o", label=cond)
        a.fill_between(
            x, g.served_veh_h.min(), g.served_veh_h.max(), color=ln.get_color(), alpha=0.2
        )
        b.plot(x, g.delay_s.mean(), marker="o", color=ln.get_color(), label=cond)
    b.axhline(delay_bound, color="0.5", lw=1, ls=":", label=f"{delay_bound:g} s")
    a.set(xlabel="offered (veh/h)", ylabel="served (veh/h)", title="throughput")
    b.set(xlabel="offered (veh/h)", ylabel="mean control delay (s)", title="delay")
    a.legend(fontsize=8)
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_capacity(out: Path, delay_bound: float = DELAY_BOUND) -> tuple[str, list[Path]]:
    """capacity.csv, capacity.md and capacity.png from a capacity run's
    results.csv; returns the markdown and the files written."""
    results = pd.read_csv(out / "results.csv")
    if SCALE not in results:
        raise ValueError(f"{out / 'results.csv'} is not a capacity run's (no {SCALE} column)")
    rows = level_rows(results)
    if rows.empty:
        raise ValueError(f"{out / 'results.csv'}: every experiment failed; nothing to measure")
    table = level_table(rows, delay_bound)
    caps = capacities(table)
    text = capacity_markdown(table, caps, delay_bound)
    files = [out / "capacity.csv", out / "capacity.md"]
    table.to_csv(files[0], index=False)
    files[1].write_text(text)
    files.append(capacity_figure(rows, out / "capacity.png", delay_bound))
    return text, files
