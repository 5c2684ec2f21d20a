"""The pedestrians' part of a demand study: a table and a figure against the
people's rate, from the rows :func:`~.demand_report.demand_summary` groups
(a level of a pedestrian study is its people per hour per flow, beside the
vehicles' demand per approach).

Measures as :mod:`.pedestrian_measures` defines them: pedestrian delay (SUMO's
time loss of a walk, about 4.5 s on the shipped 52 m walks with nobody
waiting), the wait, the longest wait at a kerb, people touched by a vehicle's
body (our geometry, and SUMO's own count), close calls and post-encroachment
conflicts.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .demand_report import line_style, mean_cell, pyplot, save_figure
from .stats import value_cell


def people_rows(summary: pd.DataFrame) -> pd.DataFrame:
    """The demand summary's rows of runs with people walking."""
    if summary.empty or "ped_demand_h_per_flow" not in summary:
        return summary.iloc[0:0]
    return summary[summary["ped_demand_h_per_flow"].notna()]


def people_markdown(rows: pd.DataFrame) -> str:
    """One row per layout, condition, people and vehicle level: the means ±
    their 95 % interval over the runs (counts: per run)."""
    f = value_cell
    lines = [
        "| layout | condition | people/h per flow | veh/h per approach | runs | "
        "control delay s | pedestrian delay s | wait s | longest kerb wait s | "
        "kerb waits > 10 s per run | people touched per run (ours) | "
        "touched per run (SUMO's count) | closer than 0.5 m per run | PET < 2 s per run |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows.to_dict("records"):
        lines.append(
            f"| {r['family']} | {r['condition']} | {r['ped_demand_h_per_flow']:.0f} | "
            f"{r['demand_veh_h_per_approach']:.0f} | {r['runs']} | "
            f"{mean_cell(r, 'control_delay_mean_s')} | {mean_cell(r, 'ped_delay_mean_s', '.2f')} | "
            f"{mean_cell(r, 'ped_wait_mean_s', '.2f')} | {mean_cell(r, 'kerb_wait_max_s')} | "
            f"{f(r['kerb_waits_over_10s'])} | {f(r['ped_collisions'])} | "
            f"{f(r['ped_collisions_sumo'])} | {f(r['ped_close_calls'])} | "
            f"{f(r['ped_pet_conflicts'])} |"
        )
    return "\n".join(lines) + "\n\nMeans ± 95 % interval over the runs (seeds).\n"


#: The panels of a layout's figure: (column, axis label).
PANELS = (
    ("control_delay_mean_s", "vehicle control delay (s/veh)"),
    ("ped_delay_mean_s", "pedestrian delay (s)"),
    ("kerb_wait_max_s", "longest wait at a kerb (s)"),
    ("ped_collisions", "people touched by a vehicle, per run"),
)


def people_figures(rows: pd.DataFrame, out: Path) -> list[Path]:
    """Per layout (family) with people: ``people_<family>.png``, the
    :data:`PANELS` against people per hour per flow, one line per condition
    (SUMO's models dashed), 95 % intervals over the runs as error bars."""
    plt = pyplot()
    paths = []
    for fam, g in rows.groupby("family", sort=True):
        fig, axes = plt.subplots(1, len(PANELS), figsize=(4 * len(PANELS), 3.4))
        for ax, (col, label) in zip(axes, PANELS, strict=True):
            for cond, c in g.groupby("condition", sort=False):
                c = c.sort_values("ped_demand_h_per_flow")
                err = c.get(f"{col}.ci95")
                ax.errorbar(
                    c.ped_demand_h_per_flow,
                    c[col],
                    yerr=None if err is None else err.fillna(0),
                    fmt=line_style(cond),
                    marker="o",
                    capsize=3,
                    label=cond,
                )
            ax.set_xlabel("people per hour per flow")
            ax.set_ylabel(label)
        axes[0].legend(fontsize=7)
        title = f"{fam}: people and vehicles, means and 95 % intervals over seeds"
        paths.append(save_figure(fig, Path(out) / f"people_{fam}.png", title))
    return paths
