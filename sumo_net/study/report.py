"""Tables, figures and the paper's claims from a results folder."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import conditions
from .demand_report import demand_figures, demand_markdown, demand_summary
from .network_report import network_markdown, network_rows, network_summary
from .people_report import people_figures, people_markdown, people_rows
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
        if not n:  # every run failed: a failed row has no measures (nor their columns)
            need = ["collided", "timeout", "max_time_to_destination"]
            ok = ok.reindex(columns=list(dict.fromkeys([*ok.columns, *need])))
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


def one_shot_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of one-shot experiments (the paper's scenarios and protocols:
    no demand flows, one junction), whose measures the paper's bars and claims
    are about."""
    flows = df["demand_veh_h"].fillna(0) > 0 if "demand_veh_h" in df else False
    return df[~(flows | network_rows(df))]


def write_report(out: Path) -> dict:
    """Write the report of a results folder into it and return what was
    found (``files``: the paths written). One-shot experiments (the paper's
    scenarios): summary.csv, summary.md, claims.md (when the paper's straight
    or inattentive scenarios are there) and bars_<scenario>.png. Runs with
    demand flows: demand.csv, demand.md and the figures of
    :func:`demand_report.demand_figures`; with people walking, people.md and
    the figures of :func:`people_report.people_figures`. Networks of junctions: networks.csv
    and networks.md."""
    out = Path(out)
    df = load_rows(out)
    if df.empty:
        raise FileNotFoundError(f"{out} holds no results (expected rows/<scenario>/...)")
    files: list[Path] = []
    md = ""
    summary = summarize(one_shot_rows(df))
    cl = claims(summary) if not summary.empty else []
    figs: list[Path] = []
    if not summary.empty:
        md = markdown(summary)
        files += _written(out / "summary.csv", summary.to_csv(index=False))
        files += _written(out / "summary.md", md)
        if cl:
            files += _written(out / "claims.md", claims_markdown(cl))
        figs = figures(summary, out)
    demand = demand_summary(df)
    if not demand.empty:
        dmd = demand_markdown(demand)
        files += _written(out / "demand.csv", demand.to_csv(index=False))
        files += _written(out / "demand.md", dmd)
        md += "\nDemand study:\n\n" + dmd
        figs += demand_figures(demand, out)
        people = people_rows(demand)
        if not people.empty:
            pmd = people_markdown(people)
            files += _written(out / "people.md", pmd)
            md += "\nPeople at crossings:\n\n" + pmd
            figs += people_figures(people, out)
    networks = network_summary(df)
    if not networks.empty:
        nmd = network_markdown(networks)
        files += _written(out / "networks.csv", networks.to_csv(index=False))
        files += _written(out / "networks.md", nmd)
        md += "\nNetworks of junctions (means over runs):\n\n" + nmd
    return {
        "summary": summary,
        "markdown": md,
        "networks": networks,
        "claims": cl,
        "figures": figs,
        "files": files + figs,
        "demand": demand,
        "failures": int(df["error"].fillna("").astype(bool).sum()),
    }


def _written(path: Path, text: str) -> list[Path]:
    write_atomic(path, text)
    return [path]
