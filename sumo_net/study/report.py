"""Tables, figures and the paper's claims from a results folder."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import conditions
from .network_report import network_markdown, network_rows, network_summary
from .store import load_rows, write_atomic


def summarize(df: pd.DataFrame) -> pd.DataFrame:
    """Per scenario and condition: collision frequency (an experiment with any
    collision counts once) with its Bernoulli std sqrt(p (1 - p)) and standard
    error, maximum time to destination median and 25/75 percentiles (s, over the
    runs without timeout), runs, failures, timeouts, SUMO agreement."""
    if df.empty:
        return pd.DataFrame()
    out = []
    for (sc, cond), g in df.groupby(["scenario", "condition"], sort=False):
        ok = g[g["error"].fillna("") == ""]
        n = len(ok)
        p = float(ok["collided"].astype(bool).mean()) if n else math.nan
        ttd = ok.loc[~ok["timeout"].astype(bool), "max_time_to_destination"].astype(float)
        ttd = ttd[np.isfinite(ttd)]
        out.append(
            {
                "scenario": sc,
                "condition": cond,
                "runs": n,
                "failures": len(g) - n,
                "collision_freq": p,
                "collision_std": math.sqrt(p * (1 - p)) if n else math.nan,
                "collision_sem": math.sqrt(p * (1 - p) / n) if n else math.nan,
                "ttd_median": float(ttd.median()) if len(ttd) else math.nan,
                "ttd_p25": float(ttd.quantile(0.25)) if len(ttd) else math.nan,
                "ttd_p75": float(ttd.quantile(0.75)) if len(ttd) else math.nan,
                "timeouts": int(ok["timeout"].astype(bool).sum()),
                "sumo_disagree": int((~ok["sumo_agrees"].astype(bool)).sum())
                if "sumo_agrees" in ok
                else 0,
            }
        )
    s = pd.DataFrame(out)
    order = {c: k for k, c in enumerate(conditions.names())}
    s["order"] = s["condition"].map(order).fillna(len(order))
    return s.sort_values(["scenario", "order"]).drop(columns="order").reset_index(drop=True)


def markdown(summary: pd.DataFrame) -> str:
    lines = [
        "| scenario | condition | runs | fail | collision freq (std) | "
        "max time to dest. median [p25, p75] s | timeouts | SUMO disagrees |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in summary.itertuples():
        lines.append(
            f"| {r.scenario} | {r.condition} | {r.runs} | {r.failures} | "
            f"{r.collision_freq:.3f} ({r.collision_std:.3f}) | "
            f"{r.ttd_median:.1f} [{r.ttd_p25:.1f}, {r.ttd_p75:.1f}] | {r.timeouts} | "
            f"{r.sumo_disagree} |"
        )
    lines += ["", "Conditions:", ""]
    for name in dict.fromkeys(summary.condition):
        c = conditions.REGISTRY.get(name)
        lines.append(f"- {name}: {c.description if c else 'not a registered condition'}")
    return "\n".join(lines) + "\n"


def _freq(summary: pd.DataFrame, scenario: str, condition: str) -> float:
    m = summary[(summary.scenario == scenario) & (summary.condition == condition)]
    return float(m.collision_freq.iloc[0]) if len(m) else math.nan


def _ttd(summary: pd.DataFrame, scenario: str, condition: str) -> float:
    m = summary[(summary.scenario == scenario) & (summary.condition == condition)]
    return float(m.ttd_median.iloc[0]) if len(m) else math.nan


def claims(summary: pd.DataFrame) -> list[dict]:
    """The paper's claims (docs/design.md, "The paper's claims"), each with the
    measured numbers and whether it held. Inattentive scenarios are named <S>i
    (e.g. S2i)."""
    paper = conditions.paper_braid_names()
    if len(paper) != 5:
        return []  # the claims are about the paper's five conditions
    out = []
    for s in ("S1", "S2", "S3"):
        out += _straight_claims(summary, s, paper)
    for s in ("S2", "S3"):
        out += _inattentive_claims(summary, f"{s}i", paper)
    return out


def _straight_claims(summary: pd.DataFrame, s: str, paper: tuple[str, ...]) -> list[dict]:
    """The claims of one of the straight scenarios S1-S3."""
    c1, c2, _, c4, _ = paper
    f = {c: _freq(summary, s, c) for c in paper}
    t = {c: _ttd(summary, s, c) for c in paper}
    if all(math.isnan(v) for v in f.values()):
        return []
    most = max(f, key=lambda c: -1 if math.isnan(f[c]) else f[c])
    fastest = min(t, key=lambda c: math.inf if math.isnan(t[c]) else t[c])
    target = {"S1": 0.95, "S2": 0.65, "S3": 0.66}[s]
    red = 1 - f[c2] / f[c4] if f[c4] > 0 else math.nan
    out = [
        {
            "claim": f"{s}: {c1} collides most",
            "held": most == c1,
            "numbers": ", ".join(f"{c} {v:.3f}" for c, v in f.items()),
        },
        {
            "claim": f"{s}: {c1} is fastest",
            "held": fastest == c1,
            "numbers": ", ".join(f"{c} {v:.1f} s" for c, v in t.items()),
        },
        {
            "claim": f"{s}: {c2} has {target:.0%} fewer collisions than {c4}",
            "held": bool(red >= target - 1e-9) if not math.isnan(red) else False,
            "numbers": f"{c2} {f[c2]:.3f}, {c4} {f[c4]:.3f}: reduction {red:.0%}"
            if not math.isnan(red)
            else f"{c4} had no collision",
        },
    ]
    if s in ("S2", "S3"):
        comparable = abs(t[c2] - t[c4]) <= 0.25 * t[c4] if t[c4] > 0 else False
        out.append(
            {
                "claim": f"{s}: {c2}'s time is comparable to {c4}'s (within 25 %)",
                "held": bool(comparable),
                "numbers": f"{c2} {t[c2]:.1f} s, {c4} {t[c4]:.1f} s",
            }
        )
    return out


def _inattentive_claims(summary: pd.DataFrame, si: str, paper: tuple[str, ...]) -> list[dict]:
    """The claim of an inattentive scenario (S2i, S3i)."""
    _, c2, c3, c4, c5 = paper
    f = {c: _freq(summary, si, c) for c in (c2, c3, c4, c5)}
    if all(math.isnan(v) for v in f.values()):
        return []
    held = max(f[c2], f[c3]) < 0.5 * min(f[c4], f[c5])
    return [
        {
            "claim": f"{si}: {c2}'/{c3}' below half of {c4}'/{c5}'",
            "held": bool(held),
            "numbers": ", ".join(f"{c}' {v:.3f}" for c, v in f.items()),
        }
    ]


def claims_markdown(rows: list[dict]) -> str:
    lines = ["| claim | held | measured |", "|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['claim']} | {'held' if r['held'] else 'NOT held'} | {r['numbers']} |")
    return "\n".join(lines) + "\n"


def figures(summary: pd.DataFrame, out: Path) -> list[Path]:
    """The paper's bar charts: collision frequency and max time to destination per
    condition, one pair per scenario (homogeneous and with an inattentive car)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for sc, g in summary.groupby("scenario", sort=True):
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
        x = np.arange(len(g))
        a1.bar(x, g.collision_freq, yerr=g.collision_std, capsize=3, color="#c44e52")
        a1.set_xticks(x, g.condition, rotation=30, ha="right")
        a1.set_ylabel("collision frequency")
        a1.set_ylim(0, 1)
        lo = (g.ttd_median - g.ttd_p25).clip(lower=0)
        hi = (g.ttd_p75 - g.ttd_median).clip(lower=0)
        a2.bar(x, g.ttd_median, yerr=[lo, hi], capsize=3, color="#4c72b0")
        a2.set_xticks(x, g.condition, rotation=30, ha="right")
        a2.set_ylabel("max time to destination (s)")
        fig.suptitle(f"{sc}")
        fig.tight_layout()
        p = Path(out) / f"bars_{sc}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def spacetime_figure(result, junction, ego_id: str, path: Path, tilt: float = 1e-3) -> Path:
    """Trajectories of one run projected on ``ego_id``'s lateral axis against time,
    with each crossing labelled by its generator."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from braid_controller.braids import BraidError, crossing_words

    t = result.load_trajectories()
    ego = junction.movement_by_id(result.movement_id(ego_id))
    ang = ego.projection_angle + tilt
    c, s = math.cos(ang), math.sin(ang)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for vid, d in t.groupby("vehicle", sort=False):
        ax.plot(c * d.x + s * d.y, d.time, label=vid)
    # label every crossing of the executed braid with the braid core's generators
    times, _, xy = result.joint_xy(t)
    try:
        cw = crossing_words(xy[None], ang)
        word = cw.word(0)
        ax.set_title(f"braid from {ego_id}'s view: " + (" ".join(map(str, word)) or "e"))
        xp = c * xy[..., 0] + s * xy[..., 1]  # (T, n)
        for g, tk in zip(word, cw.times[0, : len(word)].tolist(), strict=True):
            k = min(int(tk), len(times) - 2)
            f = tk - k
            at = np.sort(xp[k] + f * (xp[k + 1] - xp[k]))  # strands by position
            i = abs(g)
            ax.annotate(
                f"σ{i}" + ("" if g > 0 else "⁻¹"),
                (0.5 * (at[i - 1] + at[i]), times[k] + f * (times[k + 1] - times[k])),
                fontsize=9,
                ha="center",
                va="bottom",
            )
    except BraidError as exc:
        ax.set_title(f"braid: unclassifiable ({type(exc).__name__})")
    ax.set_xlabel(f"position on {ego_id}'s lateral axis (m)")
    ax.set_ylabel("time (s)")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
)


def demand_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per condition and demand level (veh/h per approach; rows of runs with
    demand flows): runs, the means of :data:`DEMAND_MEANS` over the runs, the
    level of service of the mean delays (the control delay's F when most runs
    were saturated, as the HCM does when demand exceeds capacity), the runs
    that were saturated, the worst approach's LOS over the runs, the largest
    queue on any approach (mean over runs) and the decision time p99 (ms, the
    largest over runs)."""
    from .window import level_of_service

    if df.empty or "demand_veh_h" not in df or "throughput_veh_h" not in df:
        return pd.DataFrame()
    ok = df[(df["error"].fillna("") == "") & (df["demand_veh_h"].fillna(0) > 0)]
    ok = ok[~network_rows(ok)].copy()  # networks have their own table
    if ok.empty:
        return pd.DataFrame()
    ok["demand"] = ok["demand_veh_h_per_approach"].astype(float).round(0)
    queues = [c for c in ok.columns if c.startswith("queue_max.")]
    ok["queue_max"] = ok[queues].max(axis=1) if queues else np.nan
    rows = []
    for (cond, level), g in ok.groupby(["condition", "demand"], sort=False):
        r = {"condition": cond, "demand_veh_h_per_approach": level, "runs": len(g)}
        for c in DEMAND_MEANS:
            r[c] = float(g[c].astype(float).mean()) if c in g else math.nan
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
    out = out.sort_values(["order", "demand_veh_h_per_approach"]).drop(columns="order")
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


def demand_markdown(summary: pd.DataFrame) -> str:
    def f(v: float, fmt: str = ".1f") -> str:
        return "n/a" if v != v else format(v, fmt)

    lines = [
        "| condition | demand veh/h/approach | runs | throughput veh/h | "
        "control delay mean (p95) s, every vehicle due | LOS | worst approach LOS | "
        "saturated runs | SUMO timeLoss of the arrived: mean (p95) s | max queue | "
        "left in (waiting to enter) | collisions /1000 junction, rear-end, insertion | "
        "SSM TTC<1.5 / PET<2 per 1000 | decision p99 ms |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in summary.to_dict("records"):
        worst = r.get("los_control_worst") or "n/a"
        if r.get("worst_approach"):
            worst += f" ({r['worst_approach']})"
        lines.append(
            f"| {r['condition']} | {r['demand_veh_h_per_approach']:.0f} | {r['runs']} | "
            f"{f(r['throughput_veh_h'], '.0f')} | {f(r['control_delay_mean_s'])} "
            f"({f(r.get('control_delay_p95_s', math.nan))}) | {r['los_control'] or 'n/a'} | "
            f"{worst} | {r.get('saturated_runs', 0)} of {r['runs']} | "
            f"{f(r['delay_mean_s'])} ({f(r['delay_p95_s'])}) | {f(r['queue_max'])} | "
            f"{f(r['in_network_end'])} ({f(r['waiting_to_enter_end'])}) | "
            f"{f(r['collisions_per_1000.junction'])}, "
            f"{f(r['collisions_per_1000.rear_end'])}, {f(r['collisions_per_1000.insertion'])} | "
            f"{f(r['ssm_ttc_per_1000'])} / {f(r['ssm_pet_per_1000'])} | "
            f"{f(r['decision_time_ms.p99'], '.2f')} |"
        )
    return "\n".join(lines) + "\n"


def demand_figures(summary: pd.DataFrame, out: Path) -> list[Path]:
    """Delay, throughput and conflicts against demand, one line per condition
    (SUMO's models beside the braid conditions)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (
        ("control_delay_mean_s", "control delay, every vehicle due (s/veh)"),
        ("throughput_veh_h", "throughput (veh/h)"),
        ("collisions_per_1000.junction", "junction collisions per 1000 veh"),
        ("ssm_ttc_per_1000", "SSM conflicts TTC < 1.5 s per 1000 veh"),
    )
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.4))
    for ax, (col, label) in zip(axes, panels, strict=True):
        for cond, g in summary.groupby("condition", sort=False):
            style = "--" if conditions.kind_of(cond) == "sumo" else "-"
            ax.plot(g.demand_veh_h_per_approach, g[col], style, marker="o", label=cond)
        ax.set_xlabel("demand (veh/h per approach)")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    p = Path(out) / "demand.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return [p]


def write_report(out: Path) -> dict:
    """Write summary.csv, summary.md, claims.md and the bar charts into ``out``;
    for runs with demand flows also demand.csv, demand.md and demand.png; for
    runs on networks of junctions networks.csv and networks.md."""
    out = Path(out)
    df = load_rows(out)
    if df.empty:
        raise FileNotFoundError(f"{out} holds no results (expected rows/<scenario>/...)")
    summary = summarize(df)
    write_atomic(out / "summary.csv", summary.to_csv(index=False))
    md = markdown(summary)
    cl = claims(summary)
    write_atomic(out / "summary.md", md)
    write_atomic(out / "claims.md", claims_markdown(cl))
    figs = figures(summary, out)
    demand = demand_summary(df)
    if not demand.empty:
        write_atomic(out / "demand.csv", demand.to_csv(index=False))
        dmd = demand_markdown(demand)
        write_atomic(out / "demand.md", dmd)
        md += "\nDemand study (means over runs):\n\n" + dmd
        figs += demand_figures(demand, out)
    networks = network_summary(df)
    if not networks.empty:
        write_atomic(out / "networks.csv", networks.to_csv(index=False))
        nmd = network_markdown(networks)
        write_atomic(out / "networks.md", nmd)
        md += "\nNetworks of junctions (means over runs):\n\n" + nmd
    return {
        "summary": summary,
        "markdown": md,
        "networks": networks,
        "claims": cl,
        "figures": figs,
        "demand": demand,
        "failures": int(df["error"].fillna("").astype(bool).sum()),
    }
