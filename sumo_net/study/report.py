"""Tables, figures and the paper's claims from a results folder."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import conditions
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
    out = []
    for s in ("S1", "S2", "S3"):
        f = {c: _freq(summary, s, c) for c in ("C1", "C2", "C3", "C4", "C5")}
        t = {c: _ttd(summary, s, c) for c in ("C1", "C2", "C3", "C4", "C5")}
        if all(math.isnan(v) for v in f.values()):
            continue
        most = max(f, key=lambda c: -1 if math.isnan(f[c]) else f[c])
        fastest = min(t, key=lambda c: math.inf if math.isnan(t[c]) else t[c])
        out.append(
            {
                "claim": f"{s}: C1 collides most",
                "held": most == "C1",
                "numbers": ", ".join(f"{c} {v:.3f}" for c, v in f.items()),
            }
        )
        out.append(
            {
                "claim": f"{s}: C1 is fastest",
                "held": fastest == "C1",
                "numbers": ", ".join(f"{c} {v:.1f} s" for c, v in t.items()),
            }
        )
        target = {"S1": 0.95, "S2": 0.65, "S3": 0.66}[s]
        red = 1 - f["C2"] / f["C4"] if f["C4"] > 0 else math.nan
        out.append(
            {
                "claim": f"{s}: C2 has {target:.0%} fewer collisions than C4",
                "held": bool(red >= target - 1e-9) if not math.isnan(red) else False,
                "numbers": f"C2 {f['C2']:.3f}, C4 {f['C4']:.3f}: reduction {red:.0%}"
                if not math.isnan(red)
                else "C4 had no collision",
            }
        )
        if s in ("S2", "S3"):
            comparable = abs(t["C2"] - t["C4"]) <= 0.25 * t["C4"] if t["C4"] > 0 else False
            out.append(
                {
                    "claim": f"{s}: C2's time is comparable to C4's (within 25 %)",
                    "held": bool(comparable),
                    "numbers": f"C2 {t['C2']:.1f} s, C4 {t['C4']:.1f} s",
                }
            )
    for s in ("S2", "S3"):
        si = f"{s}i"
        f = {c: _freq(summary, si, c) for c in ("C2", "C3", "C4", "C5")}
        if all(math.isnan(v) for v in f.values()):
            continue
        held = max(f["C2"], f["C3"]) < 0.5 * min(f["C4"], f["C5"])
        out.append(
            {
                "claim": f"{si}: C2'/C3' below half of C4'/C5'",
                "held": bool(held),
                "numbers": ", ".join(f"{c}' {v:.3f}" for c, v in f.items()),
            }
        )
    return out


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

    t = result.trajectories
    ego = junction.movement_by_id(result.movement_id(ego_id))
    ang = ego.projection_angle + tilt
    c, s = math.cos(ang), math.sin(ang)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for vid, d in t.groupby("vehicle", sort=False):
        ax.plot(c * d.x + s * d.y, d.time, label=vid)
    # label every crossing of the executed braid with the braid core's generators
    times, _, xy = result.joint_xy()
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


def write_report(out: Path) -> dict:
    """Write summary.csv, summary.md, claims.md and the bar charts into ``out``."""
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
    return {
        "summary": summary,
        "markdown": md,
        "claims": cl,
        "figures": figs,
        "failures": int(df["error"].fillna("").astype(bool).sum()),
    }
