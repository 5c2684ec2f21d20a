"""Pictures of a network run: a map of the network with every controlled
junction coloured by its delay and by its conflicts, and an animation of the
run from its trajectory table (the network, the cars coloured by what drives
them and whether they are slowing down).

Coordinates are SUMO's network coordinates (m); lanes are drawn from
sumolib's shapes, internal lanes left out.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..junction import UNIT_SEP, read_net

#: Controller label prefixes and their colours in pictures.
COLOURS = {"braid": "tab:blue", "sumo": "tab:orange"}
#: A car commanded this much (m/s) below its speed is drawn as slowing down.
SLOWING = 0.5


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _draw_roads(ax, net, vclass: str = "passenger") -> None:
    """Every normal edge's lanes that ``vclass`` may use as thin grey lines
    (footpaths and rails left out)."""
    for e in net.getEdges():
        if e.getFunction():
            continue
        for lane in e.getLanes():
            if not lane.allows(vclass):
                continue
            xy = np.array(lane.getShape())
            ax.plot(xy[:, 0], xy[:, 1], color="0.75", lw=0.8, zorder=1)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def network_map(
    net_path: Path, per_junction: dict[str, dict], path: Path, vclass: str = "passenger"
) -> Path:
    """The network (the roads ``vclass`` may use) with each controlled junction
    a disc: left coloured by its mean delay (s), right by its conflicts (our
    collisions plus SSM conflict pairs with PET < 2 s); junctions without
    crossings are hollow."""
    plt = _plt()
    net = read_net(Path(net_path))
    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    panels = (
        ("mean delay per crossing (s)", lambda m: m.get("delay_mean_s"), "viridis"),
        ("conflicts: collisions + SSM PET < 2 s", _conflicts, "magma_r"),
    )
    # a coordination unit's id joins its nodes' ids: drawn at their mean
    nodes = {j: [j] if net.hasNode(j) else j.split(UNIT_SEP) for j in per_junction}
    ids = [j for j in per_junction if all(net.hasNode(n) for n in nodes[j])]
    xy = np.array(
        [np.mean([net.getNode(n).getCoord()[:2] for n in nodes[j]], axis=0) for j in ids]
    ).reshape(-1, 2)
    for ax, (title, value, cmap) in zip(axes, panels, strict=True):
        _draw_roads(ax, net, vclass)
        vals = np.array([_number(value(per_junction[j])) for j in ids])
        ok = np.isfinite(vals)
        if ok.any():
            sc = ax.scatter(
                xy[ok, 0], xy[ok, 1], c=vals[ok], cmap=cmap, s=60, zorder=3, edgecolor="k"
            )
            fig.colorbar(sc, ax=ax, shrink=0.7)
        ax.scatter(xy[~ok, 0], xy[~ok, 1], facecolor="none", edgecolor="k", s=40, zorder=3)
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _number(x) -> float:
    return float(x) if isinstance(x, int | float) and x is not None else math.nan


def _conflicts(m: dict) -> float:
    hits = sum(v for k, v in m.items() if k.startswith("collisions."))
    pet = m.get("ssm_pet")
    return float(hits + (pet if isinstance(pet, int | float) and pet == pet else 0))


def animate(
    run_dir: Path,
    out: Path | None = None,
    *,
    fps: int = 10,
    every: float = 0.5,
    start: float = 0.0,
    end: float | None = None,
) -> Path:
    """An animation (GIF, or MP4 when ``out`` ends in .mp4 and ffmpeg is
    installed) of a ``braid-junctions run`` folder: a frame every ``every`` s
    of run time from ``start`` to ``end`` (s), cars as dots coloured by their
    controller, a ring where one is commanded slower than it drives, people
    (``people.csv`` or ``.parquet``, where the run had some) as small green dots."""
    from matplotlib import animation

    plt = _plt()
    run_dir = Path(run_dir)
    info = json.loads((run_dir / "run.json").read_text())
    table = _trajectories(run_dir)
    if end is not None:
        table = table[table.time <= end]
    table = table[table.time >= start]
    times = np.unique(table.time.to_numpy())
    if not len(times):
        raise ValueError(f"{run_dir}: no trajectory samples between {start} and {end} s")
    step = max(1, int(round(every / float(np.median(np.diff(times))) if len(times) > 1 else 1)))
    frames = times[::step]
    by_time = dict(tuple(table.groupby("time", sort=True)))
    net = read_net(Path(info["net"]))
    fig, ax = plt.subplots(figsize=(7, 7))
    _draw_roads(ax, net)
    dots = ax.scatter([], [], s=18, zorder=4)
    rings = ax.scatter([], [], s=70, facecolor="none", edgecolor="red", lw=1.0, zorder=5)
    walkers = _walkers(ax, run_dir)
    label = ax.set_title("")

    def draw(t):
        walking = walkers(t)
        d = by_time[t]
        dots.set_offsets(d[["x", "y"]].to_numpy())
        dots.set_color([COLOURS.get(str(c).split(":")[0], "k") for c in d.controller])
        slow = d[d.command < d.speed - SLOWING]
        rings.set_offsets(slow[["x", "y"]].to_numpy() if len(slow) else np.zeros((0, 2)))
        label.set_text(
            f"t = {t:.1f} s, {len(d)} cars (blue braid, orange SUMO; red: slowing){walking}"
        )
        return dots, rings, label

    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    target = Path(out) if out is not None else run_dir / "animation.gif"
    if target.suffix == ".mp4":
        anim.save(target, writer=animation.FFMpegWriter(fps=fps))
    else:
        anim.save(target, writer=animation.PillowWriter(fps=fps))
    plt.close(fig)
    return target


def _walkers(ax, run_dir: Path):
    """A frame's people as green dots at their latest position (kept every
    half second): ``draw(t)`` sets them and returns the title's words for
    them ("" for a run without people)."""
    people = _people(run_dir)
    dots = ax.scatter([], [], s=6, color="green", zorder=6)

    def draw(t: float) -> str:
        if people is None:
            return ""
        k = int(np.searchsorted(people[0], t, side="right"))
        xy = people[1][k - 1] if k else np.zeros((0, 2))
        dots.set_offsets(xy)
        return f", {len(xy)} people (green)"

    return draw


def _people(run_dir: Path) -> tuple[np.ndarray, list[np.ndarray]] | None:
    """A run's people (``people.csv``) as their sample times and, per time,
    the positions (k, 2) m; None without people."""
    found = [p for p in (run_dir / "people.parquet", run_dir / "people.csv") if p.is_file()]
    if not found:
        return None
    p, cols = found[0], ["time", "x", "y"]
    if p.suffix == ".parquet":
        table = pd.read_parquet(p, columns=cols)
    else:
        table = pd.read_csv(p, usecols=cols)
    if not len(table):
        return None
    groups = [(t, g[["x", "y"]].to_numpy()) for t, g in table.groupby("time", sort=True)]
    return np.array([t for t, _ in groups]), [xy for _, xy in groups]


def _trajectories(run_dir: Path) -> pd.DataFrame:
    for name in ("trajectories.parquet", "trajectories.csv"):
        p = run_dir / name
        if p.is_file():
            cols = ["time", "x", "y", "speed", "command", "controller"]
            if p.suffix == ".parquet":
                return pd.read_parquet(p, columns=cols)
            return pd.read_csv(p, usecols=cols)
    raise FileNotFoundError(f"{run_dir}: no trajectories.csv or .parquet (a 'run' folder?)")
