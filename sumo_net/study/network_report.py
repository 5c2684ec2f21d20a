"""The report's table of runs on networks of junctions: per scenario and
condition, the means over the runs of the network's measures."""

from __future__ import annotations

import math

import pandas as pd

from . import conditions
from .stats import value_cell

#: Network measures averaged over the runs (row columns).
NETWORK_MEANS = (
    "junctions_controlled",
    "vehicles_entered",
    "throughput_veh_h",
    "trips_completed",
    "trips_not_completed",
    "teleports",
    "travel_time_mean_s",
    "delay_mean_s",
    "junction_delay_worst_s",
    "vehicle_km",
    "collisions_per_1000.junction",
    "collisions_per_1000.rear_end",
    "collisions_per_million_veh_km",
    "ssm_pet_per_1000",
)


def network_rows(df: pd.DataFrame) -> pd.Series:
    """Which rows are runs on a network of junctions."""
    if "junctions_controlled" not in df:
        return pd.Series(False, index=df.index)
    return df["junctions_controlled"].notna()


def network_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per scenario and condition (network runs that did not fail): runs and
    the means of :data:`NETWORK_MEANS`, the decision time p99 (ms, the largest
    over the runs) and the wall time per simulated second (mean)."""
    ok = df[network_rows(df) & (df["error"].fillna("") == "")]
    rows = []
    for (sc, cond), g in ok.groupby(["scenario", "condition"], sort=False):
        r: dict = {"scenario": sc, "condition": cond, "runs": len(g)}
        for c in NETWORK_MEANS:
            r[c] = float(g[c].astype(float).mean()) if c in g else math.nan
        p99 = g.get("decision_time_ms.p99")
        r["decision_time_ms.p99"] = float(p99.astype(float).max()) if p99 is not None else math.nan
        sim = g["window_end_s"].astype(float)
        r["wall_s_per_sim_s"] = float((g["wall_time"].astype(float) / sim).mean())
        rows.append(r)
    out = pd.DataFrame(rows)
    if out.empty:
        return out
    order = {c: k for k, c in enumerate(conditions.names())}
    out["order"] = out["condition"].map(order).fillna(len(order))
    return out.sort_values(["scenario", "order"]).drop(columns="order").reset_index(drop=True)


def network_markdown(summary: pd.DataFrame) -> str:
    f = value_cell
    lines = [
        "| scenario | condition | runs | junctions | throughput veh/h | trips completed "
        "(not) | teleports | travel time s | delay s | worst junction delay s | collisions /1000 "
        "junction, rear-end | per million veh-km | SSM PET<2 /1000 | decision p99 ms | "
        "wall s / sim s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in summary.to_dict("records"):
        lines.append(
            f"| {r['scenario']} | {r['condition']} | {r['runs']} | "
            f"{f(r['junctions_controlled'], '.0f')} | {f(r['throughput_veh_h'], '.0f')} | "
            f"{f(r['trips_completed'], '.0f')} ({f(r['trips_not_completed'], '.0f')}) | "
            f"{f(r['teleports'], '.0f')} | "
            f"{f(r['travel_time_mean_s'])} | {f(r['delay_mean_s'])} | "
            f"{f(r['junction_delay_worst_s'])} | {f(r['collisions_per_1000.junction'])}, "
            f"{f(r['collisions_per_1000.rear_end'])} | "
            f"{f(r['collisions_per_million_veh_km'])} | {f(r['ssm_pet_per_1000'])} | "
            f"{f(r['decision_time_ms.p99'], '.2f')} | {f(r['wall_s_per_sim_s'], '.3f')} |"
        )
    return "\n".join(lines) + "\n"
