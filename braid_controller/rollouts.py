"""Lightweight rollouts: every vehicle moves along a hypothesised path at a
constant speed from its current arc length, sampled every ``dt``.

At the end of its path a vehicle either drives on straight along the path's last
direction (``after_end="extend"``, the default) or stays there (``"stay"``). With
"stay", two vehicles that leave by the same exit end up at one point, which
braidlab's semantics reject as coincident particles: on a 4-car C2 run over 500
rollouts per run could not be classified that way, so the default lets finished
vehicles keep driving, as they do once they leave the network.

A rollout is one choice, per vehicle, of a (path, speed) option; the rollouts are
all combinations. Each vehicle's options are sampled once into small tables, and
the (R, T) arrays of all rollouts are gathered from them by index, so nothing
loops over rollouts or samples in Python. Braids are computed on the same
tables (:func:`braid_controller.braids.product.product_crossing_words`).

Units: m, s, m/s, rad. Positions are front bumpers; ``d_min`` uses footprint
centres (half a vehicle length behind the front along the path).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from . import kernel, rollout_kernel
from .braids.product import layout
from .geometry import PathGeometry
from .speed_limits import limited_arcs


@dataclass(frozen=True)
class AgentOptions:
    """What a rollout may do with one vehicle: ``paths`` as (path, probability),
    ``speeds`` as (speed m/s, probability), from arc length ``s0`` (m).

    ``leader``: index (in the same agent list) of the vehicle ahead on the same
    approach lane that this one follows in the rollouts, keeping ``gap`` m
    front to front (None: it drives freely; see :func:`link_followers`).

    ``v0``: its speed now (m/s); ``accel``: m/s^2; above 0, a rollout changes
    from ``v0`` to the option's speed at ``accel`` (speeding up) or
    :data:`SLOW_DOWN` (slowing down) instead of driving at the option's speed
    from the start (0: the paper's constant-speed rollouts).

    ``limited``: its speed on each lane of a path is scaled to the lane's
    limit (:func:`braid_controller.speed_limits.limited_arcs`: slower on a turn
    limited below the approach; False: the paper's speed along the whole path)."""

    paths: tuple[tuple[PathGeometry, float], ...]
    speeds: tuple[tuple[float, float], ...]
    s0: float
    leader: int | None = None
    gap: float = 0.0
    v0: float = 0.0
    accel: float = 0.0
    limited: bool = False


#: Standstill margin (m) a follower keeps behind its leader's rear.
FOLLOW_GAP = 2.5
#: Deceleration (m/s^2) of a rollout that slows from its speed now to its option's
#: (with ``AgentOptions.accel``): SUMO's default decel, as the following cap's.
SLOW_DOWN = 4.5


def arc_lengths(
    s0: np.ndarray,
    v: np.ndarray,
    times: np.ndarray,
    v0: np.ndarray | None = None,
    accel: np.ndarray | None = None,
) -> np.ndarray:
    """Arc length (m) of every option row at ``times`` (s): ``s0 + v t``, or, for
    rows with ``accel`` > 0, speeding up (at ``accel``) or slowing down (at
    :data:`SLOW_DOWN`) from ``v0`` to ``v`` first (m, m/s, m/s^2; (rows,) each)."""
    if accel is None or not (accel > 0).any():
        return s0[:, None] + v[:, None] * times  # the paper's rollouts, one array op
    dv = v - v0
    rate = np.where(dv > 0, accel, SLOW_DOWN)
    on = accel > 0
    t_end = np.where(on, np.abs(dv) / np.where(on, rate, 1.0), 0.0)[:, None]  # s until at v
    t = np.minimum(times[None, :], t_end)
    change = (v0[:, None] * t + 0.5 * np.sign(dv)[:, None] * rate[:, None] * t * t)
    return s0[:, None] + change + v[:, None] * (times[None, :] - t)


def link_followers(
    agents: Sequence[AgentOptions], vehicle_length: float, **changes: object
) -> list[AgentOptions]:
    """``agents`` with every vehicle linked to the nearest vehicle ahead of it on
    its approach lane (the first path's ``from_lane``; arc lengths of paths from
    one lane share their origin), so that its rollouts never drive through it;
    ``changes``: other fields to set on every agent in the same copy.

    The gap kept is a vehicle length plus :data:`FOLLOW_GAP`, or today's gap if
    that is smaller (so that no rollout starts with a jump)."""
    lane = [ag.paths[0][0].from_lane for ag in agents]
    s0 = [ag.s0 for ag in agents]
    if any(s != s for s in s0):  # NaN: no order on the lane (never in practice)
        return _linked_slowly(agents, lane, vehicle_length, changes)
    # per lane, (s0, index) sorted: the leader of j is the first entry beyond
    # s0[j], the nearest ahead (lowest index among equal s0, as min() gave) --
    # a scan of every agent for every agent was quadratic in standing queues
    by_lane: dict[str, list[tuple[float, int]]] = {}
    for j, ln in enumerate(lane):
        by_lane.setdefault(ln, []).append((s0[j], j))
    for entries in by_lane.values():
        entries.sort()
    out = []
    for j, ag in enumerate(agents):
        entries = by_lane[lane[j]]
        k = bisect.bisect_right(entries, (s0[j], math.inf))
        if k == len(entries):
            out.append(_relinked(ag, None, 0.0, changes))
            continue
        i = entries[k][1]
        gap = min(vehicle_length + FOLLOW_GAP, s0[i] - ag.s0)
        out.append(_relinked(ag, i, gap, changes))
    return out


def _linked_slowly(agents, lane, vehicle_length: float, changes: dict) -> list[AgentOptions]:
    """:func:`link_followers` by scanning every agent for every agent."""
    out = []
    for j, ag in enumerate(agents):
        ahead = [i for i, other in enumerate(agents) if lane[i] == lane[j] and other.s0 > ag.s0]
        if not ahead:
            out.append(replace(ag, leader=None, gap=0.0, **changes))
            continue
        i = min(ahead, key=lambda x: agents[x].s0)
        gap = min(vehicle_length + FOLLOW_GAP, agents[i].s0 - ag.s0)
        out.append(replace(ag, leader=i, gap=gap, **changes))
    return out


def _relinked(ag: AgentOptions, leader: int | None, gap: float, changes: dict) -> AgentOptions:
    """``ag`` following ``leader`` at ``gap`` m with ``changes``: the
    constructor directly where the changes are the modelling's own (accel,
    limited), ``dataclasses.replace`` (ten times slower) otherwise."""
    if changes.keys() <= {"accel", "limited"}:
        return AgentOptions(
            ag.paths,
            ag.speeds,
            ag.s0,
            leader,
            gap,
            ag.v0,
            changes.get("accel", ag.accel),
            changes.get("limited", ag.limited),
        )
    return replace(ag, leader=leader, gap=gap, **changes)


def follow_leaders(
    agents: Sequence[AgentOptions], sizes: Sequence[int], arc: np.ndarray
) -> np.ndarray:
    """Arc lengths ``arc`` (sum K_j, T) of every option with followers held behind
    their leaders (a car-following rollout that keeps the product structure).

    A follower may not come closer than its gap to where its leader is at the
    leader's slowest option (so it never passes the leader, whatever option the
    leader takes), while that point is still on the part of the road they share:
    the whole path when the leader is on the same path, else up to the
    junction entry. Once held back it keeps the delay it took and drives on at
    its own speed (it never jumps forward)."""
    off = np.concatenate(([0], np.cumsum(sizes)))
    order = sorted(range(len(agents)), key=lambda x: -agents[x].s0)  # leaders first
    if kernel.compiled():
        return _compiled_follow(agents, off, order, arc)
    arc = arc.copy()
    for j in order:
        ag = agents[j]
        if ag.leader is None:
            continue
        lead = agents[ag.leader]
        bound = arc[off[ag.leader] : off[ag.leader + 1]].min(axis=0) - ag.gap  # (T,)
        lead_paths = {p.index for p, _ in lead.paths}
        shared = np.array(
            [
                np.inf if lead_paths == {p.index} else p.entry_s
                for p, _ in ag.paths
                for _ in ag.speeds
            ]
        )[:, None]
        rows = arc[off[j] : off[j + 1]]
        lag = np.where(bound[None] <= shared, np.maximum(rows - bound[None], 0.0), 0.0)
        arc[off[j] : off[j + 1]] = rows - np.maximum.accumulate(lag, axis=1)
    return arc


def _compiled_follow(agents: Sequence[AgentOptions], off, order: list, arc) -> np.ndarray:
    """:func:`follow_leaders` by the compiled loop (the same arithmetic)."""
    leader = np.array([-1 if a.leader is None else a.leader for a in agents], np.int64)
    gap = np.array([a.gap for a in agents], dtype=float)
    shared = []
    for ag in agents:
        lead = {p.index for p, _ in agents[ag.leader].paths} if ag.leader is not None else set()
        for p, _ in ag.paths:
            shared += [np.inf if lead == {p.index} else p.entry_s] * len(ag.speeds)
    links = (off.astype(np.int64), leader, gap)
    return rollout_kernel.follow(arc, links, np.array(order, np.int64), np.array(shared, float))


@dataclass
class Rollouts:
    """All rollouts of one decision.

    ``option`` (R, n): each vehicle's option index (path-major, speed-minor);
    ``ego_speed`` (R,): index into the ego's speeds; ``weight`` (R,): P(T) P(U_-ego),
    the product over the other vehicles of path and speed probabilities;
    ``xp_tab``, ``yp_tab``: per vehicle, projected coordinates (K_j, T) of its
    options; ``d_min`` (R,) m: the least distance between any two vehicles;
    ``d_min_ego`` (R,) m: between the ego and any other (None unless asked).
    """

    option: np.ndarray
    ego_speed: np.ndarray
    weight: np.ndarray
    X: np.ndarray  # (sum K_j, T): x' of every option, vehicle after vehicle
    Y: np.ndarray
    sizes: tuple[int, ...]
    d_min: np.ndarray
    times: np.ndarray
    #: every combination enumerated (False: sampled above the budget)
    exact: bool = True
    d_min_ego: np.ndarray | None = None

    @property
    def count(self) -> int:
        return len(self.weight)

    @property
    def xp_tab(self) -> list[np.ndarray]:
        """Per vehicle, x' of its options (K_j, T)."""
        return np.split(self.X, np.cumsum(self.sizes)[:-1])

    @property
    def yp_tab(self) -> list[np.ndarray]:
        return np.split(self.Y, np.cumsum(self.sizes)[:-1])

    def expanded(self) -> tuple[np.ndarray, np.ndarray]:
        """x', y' of every rollout, shape (n, R, T) (for inspection and tests)."""
        xp = np.stack([t[self.option[:, j]] for j, t in enumerate(self.xp_tab)])
        yp = np.stack([t[self.option[:, j]] for j, t in enumerate(self.yp_tab)])
        return xp, yp


def option_count(agents: Sequence[AgentOptions]) -> int:
    """Rollouts an exact enumeration of these agents' options builds."""
    return math.prod(len(a.paths) * len(a.speeds) for a in agents)


def horizon_samples(agents: Sequence[AgentOptions], cap: float, dt: float) -> int:
    """Samples T: until every vehicle could have finished its path at its slowest
    option, capped at ``cap`` s."""
    need = 0.0
    for ag in agents:
        for path, _ in ag.paths:
            rest = max(path.length - ag.s0, 0.0)
            for v, _ in ag.speeds:
                need = max(need, rest / v if v > 0 else math.inf)
    h = min(need, cap)
    return int(math.ceil(h / dt - 1e-9)) + 1 if h > 0 else 2


class PathAtlas:
    """Every path of a junction in one set of arrays, so that the points of all
    rollout options come out of one vectorised lookup per decision (instead of a
    few numpy calls per path and option). Row k of the atlas is ``paths[k]``; for a
    junction's movement tuple that is the movement with ``index`` k."""

    def __init__(self, paths: Sequence[PathGeometry]) -> None:
        polys = [p.polyline for p in paths]
        base, cum, pts, dirs, lo, hi = 0.0, [], [], [], [], []
        start = 0
        self.base = np.empty(len(polys))
        for k, pl in enumerate(polys):
            self.base[k] = base
            cum.append(pl.cum + base)
            pts.append(pl.points)
            seg = pl.directions
            dirs.append(np.vstack([seg, seg[-1:]]))
            lo.append(start)
            hi.append(start + len(seg) - 1)
            start += len(pl.points)
            base += pl.length + 1.0
        self.cum = np.concatenate(cum)
        self.points = np.concatenate(pts)
        self.dirs = np.concatenate(dirs)
        self.lo, self.hi = np.array(lo), np.array(hi)
        self.length = np.array([pl.length for pl in polys])
        self.end_dir = np.array([pl.end_direction for pl in polys])
        #: the same arrays as the compiled lookup takes them (rollout_kernel.points)
        bounds = np.array([lo, hi], dtype=np.int64).reshape(2, -1)
        self.arrays = (
            self.cum, self.base, self.points, self.dirs, bounds, self.length, self.end_dir
        )

    def points_at(self, path: np.ndarray, s: np.ndarray, after_end: str) -> np.ndarray:
        """Points (Q, T, 2) of paths ``path`` (Q,) at arc lengths ``s`` (Q, T)."""
        if kernel.compiled():
            return rollout_kernel.points(self, path, s, after_end == "extend")
        L = self.length[path][:, None]
        sc = np.minimum(np.maximum(s, 0.0), L)
        g = sc + self.base[path][:, None]
        idx = np.searchsorted(self.cum, g, side="right") - 1
        idx = np.minimum(np.maximum(idx, self.lo[path][:, None]), self.hi[path][:, None])
        pts = self.points[idx] + (g - self.cum[idx])[..., None] * self.dirs[idx]
        if after_end == "extend":
            pts += np.maximum(s - L, 0.0)[..., None] * self.end_dir[path][:, None, :]
        return pts


@dataclass
class OptionTables:
    """Every option of every vehicle sampled once: the rows of vehicle j are
    ``rows(j)`` (path-major, speed-minor), ``X``, ``Y`` (sum K_j, T) its front's
    projected coordinates, ``C`` (sum K_j, T) its footprint centre as a complex
    number (m), ``weights[j]`` (K_j,) the probability of each option (ones for
    the ego, whose options are not uncertain to itself), ``times`` (T,) s."""

    X: np.ndarray
    Y: np.ndarray
    C: np.ndarray
    sizes: tuple[int, ...]
    weights: list[np.ndarray]
    times: np.ndarray
    ego: int
    ego_speeds: int  # the ego's speed options (its option index mod this)

    def __post_init__(self) -> None:
        #: each vehicle's first row (and the end), for the compiled pair loops
        self.row_starts = np.concatenate(([0], np.cumsum(self.sizes))).astype(np.int64)
        self._starts = self.row_starts.tolist()

    def rows(self, j: int) -> slice:
        return slice(self._starts[j], self._starts[j + 1])

    def subset(self, keep: Sequence[int]) -> OptionTables:
        """The tables of vehicles ``keep`` (increasing indices, the ego among them),
        in that order."""
        keep = list(keep)
        idx = np.concatenate([np.arange(self._starts[j], self._starts[j + 1]) for j in keep])
        return OptionTables(
            self.X[idx],
            self.Y[idx],
            self.C[idx],
            tuple(self.sizes[j] for j in keep),
            [self.weights[j] for j in keep],
            self.times,
            keep.index(self.ego),
            self.ego_speeds,
        )


def option_tables(
    agents: Sequence[AgentOptions],
    ego: int,
    angle: float,
    *,
    horizon: float,
    dt: float,
    vehicle_length: float = 4.7,
    after_end: str = "extend",
    atlas: PathAtlas | None = None,
) -> OptionTables:
    """The :class:`OptionTables` of ``agents`` projected on the axis at ``angle``
    (rad), sampled every ``dt`` s until every vehicle could have finished its
    path at its slowest option (at most ``horizon`` s); followers held behind
    their leaders (:func:`follow_leaders`).

    ``atlas``: the junction's paths (row k = the path with ``index`` k), built
    once per junction by the caller; without one, an atlas of the agents' own
    paths is built for this call."""
    if after_end not in ("extend", "stay"):
        raise ValueError(f"after_end must be 'extend' or 'stay', got {after_end!r}")
    T = horizon_samples(agents, horizon, dt)
    times = np.arange(T) * dt
    c, s = math.cos(angle), math.sin(angle)
    half = 0.5 * vehicle_length
    sizes = [len(ag.paths) * len(ag.speeds) for ag in agents]
    # one row per (vehicle, path, speed) option, path-major within a vehicle
    path_obj = [p for ag in agents for p, _ in ag.paths for _ in ag.speeds]
    arc = _option_arcs(agents, path_obj, times)  # (options, T) m
    if any(ag.leader is not None for ag in agents):
        arc = follow_leaders(agents, sizes, arc)
    w_rows = [
        np.ones(k) if j == ego else np.array([pp * pv for _, pp in ag.paths for _, pv in ag.speeds])
        for j, (ag, k) in enumerate(zip(agents, sizes, strict=True))
    ]
    if atlas is not None:
        pidx = np.array([p.index for p in path_obj])
    else:
        distinct = list({id(p): p for p in path_obj}.values())
        atlas = PathAtlas(distinct)
        row = {id(p): k for k, p in enumerate(distinct)}
        pidx = np.array([row[id(p)] for p in path_obj])
    both = atlas.points_at(
        np.concatenate((pidx, pidx)), np.concatenate((arc, arc - half)), after_end
    )
    front, centre = both[: len(arc)], both[len(arc) :]
    X = c * front[..., 0] + s * front[..., 1]  # (sum K_j, T)
    Y = -s * front[..., 0] + c * front[..., 1]
    C = centre[..., 0] + 1j * centre[..., 1]
    return OptionTables(X, Y, C, tuple(sizes), w_rows, times, ego, len(agents[ego].speeds))


def _option_arcs(
    agents: Sequence[AgentOptions], path_obj: Sequence[PathGeometry], times: np.ndarray
) -> np.ndarray:
    """Arc lengths (options, T) m of every option row (path-major, speed-minor
    within a vehicle; ``path_obj`` each row's path) before car following:
    :func:`arc_lengths`, then each lane's limit for the agents that keep them."""

    def per_row(value) -> np.ndarray:
        return np.array([value(ag, v) for ag in agents for _ in ag.paths for v, _ in ag.speeds])

    s0 = per_row(lambda ag, v: ag.s0)
    v = per_row(lambda ag, v: v)
    if any(ag.accel > 0 for ag in agents):
        v0, acc = per_row(lambda ag, v: ag.v0), per_row(lambda ag, v: ag.accel)
        arc = arc_lengths(s0, v, times, v0, acc)
    else:
        arc = arc_lengths(s0, v, times)
    if any(ag.limited for ag in agents):
        rows = np.flatnonzero(per_row(lambda ag, v: ag.limited))
        arc = arc.copy()
        arc[rows] = limited_arcs([path_obj[r] for r in rows], s0[rows], arc[rows])
    return arc


def build_rollouts(
    agents: Sequence[AgentOptions],
    ego: int,
    angle: float,
    *,
    horizon: float,
    dt: float,
    vehicle_length: float = 4.7,
    after_end: str = "extend",
    atlas: PathAtlas | None = None,
    draws: int | None = None,
    rng: np.random.Generator | None = None,
) -> Rollouts:
    """All rollouts of ``agents`` projected on the axis at ``angle`` (rad)
    (:func:`option_tables`, then :func:`rollouts_of`)."""
    tab = option_tables(
        agents,
        ego,
        angle,
        horizon=horizon,
        dt=dt,
        vehicle_length=vehicle_length,
        after_end=after_end,
        atlas=atlas,
    )
    return rollouts_of(tab, draws, rng)


def rollouts_of(
    tab: OptionTables,
    draws: int | None = None,
    rng: np.random.Generator | None = None,
    *,
    ego_pairs: bool = False,
) -> Rollouts:
    """The rollouts of option tables ``tab``.

    With ``draws`` None every combination of options is enumerated, each
    weighted by the probability of the others' options. Otherwise ``draws //
    K_ego`` combinations of the others' options are drawn by their
    probabilities (with ``rng``; :func:`sample_options`): an unbiased estimate
    of the same belief's masses, with a standard error that falls as
    1/sqrt(draws) (``Rollouts.exact`` says which). How many to draw is the
    budget's choice (:func:`braid_controller.budget.draws_for`). ``ego_pairs``:
    also the least distance between the ego and the others (``d_min_ego``).
    """
    sizes, ego, n = list(tab.sizes), tab.ego, len(tab.sizes)
    exact = draws is None
    if exact:
        option = np.indices(sizes).reshape(n, -1).T  # (R, n)
        weight = np.ones(len(option))
        for j in range(n):
            if j != ego:
                weight *= tab.weights[j][option[:, j]]
    else:
        option, weight = sample_options(sizes, ego, tab.weights, draws, rng)
    # A pair's distance depends only on the two vehicles' options: compute it for
    # every (pair, option pair) at once, then take the minimum over pairs.
    d_min = np.full(len(option), np.inf)
    d_ego = d_min if ego_pairs else None
    if n >= 2:
        lay = layout(tuple(sizes))
        seg = pair_minima(tab.C, lay.ga, lay.gb)  # per combo
        per_pair = seg[lay.combos(option)]  # (R, P)
        d_min = per_pair.min(axis=1)
        if ego_pairs:
            d_ego = per_pair[:, (lay.pa == ego) | (lay.pb == ego)].min(axis=1)
    ego_speed = option[:, ego] % tab.ego_speeds
    return Rollouts(
        option, ego_speed, weight, tab.X, tab.Y, tuple(sizes), d_min, tab.times, exact, d_ego
    )


def sample_options(
    sizes: Sequence[int],
    ego: int,
    w_rows: Sequence[np.ndarray],
    draws: int,
    rng: np.random.Generator | None,
) -> tuple[np.ndarray, np.ndarray]:
    """``draws // sizes[ego]`` combinations of the others' options, drawn
    independently by their probabilities ``w_rows[j]``, and the same combinations
    for every ego option (common random numbers: the two options' beliefs, whose
    difference decides, are estimated on the same futures of the others).
    Combinations drawn more than once are one rollout with their summed weight;
    each ego option's weights sum to 1, as exactly."""
    rng = rng if rng is not None else np.random.default_rng(0)
    k_ego = sizes[ego]
    m = max(draws // k_ego, 1)
    others = np.empty((m, len(sizes)), dtype=np.intp)
    others[:, ego] = 0
    cols = [j for j in range(len(sizes)) if j != ego]
    if not (kernel.compiled() and cols and rollout_kernel.choose(w_rows, cols, m, rng, others)):
        for j in cols:
            p = w_rows[j] / w_rows[j].sum()
            others[:, j] = rng.choice(sizes[j], size=m, p=p)
    drawn, count = _unique_rows(others, sizes)
    option = np.repeat(drawn[None], k_ego, axis=0).reshape(-1, len(sizes))
    option[:, ego] = np.repeat(np.arange(k_ego), len(drawn))
    return option, np.tile(count / m, k_ego)


def _unique_rows(rows: np.ndarray, sizes: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(rows, axis=0, return_counts=True)`` for option rows (column j
    in 0..sizes[j] - 1): each row as one mixed-radix integer, first column most
    significant, so that the integers sort as the rows do. np.unique with an
    axis sorts a structured view of the rows: 3.5 ms on 1,296 rows of eight
    options, against 0.15 ms for the integers."""
    if math.prod(sizes) >= 1 << 62:  # the integers would overflow
        return np.unique(rows, axis=0, return_counts=True)
    place = np.ones(len(sizes), dtype=np.int64)
    for j in range(len(sizes) - 2, -1, -1):
        place[j] = place[j + 1] * sizes[j + 1]
    _, first, count = np.unique(rows @ place, return_index=True, return_counts=True)
    return rows[first], count


def min_distance(ctr: np.ndarray) -> np.ndarray:
    """Minimum distance (m) between any two vehicles over each rollout.

    ``ctr`` (n, R, T) complex positions. Between samples the relative motion is
    taken as linear, and the minimum over each segment is exact for it.
    """
    n, R, T = ctr.shape
    if n < 2:
        return np.full(R, np.inf)
    i, j = np.triu_indices(n, 1)
    return segment_min((ctr[i] - ctr[j]).transpose(1, 0, 2))


def pair_minima(C: np.ndarray, ga: np.ndarray, gb: np.ndarray) -> np.ndarray:
    """Per combo c the least distance (m) over the horizon between option rows
    ``ga[c]`` and ``gb[c]`` of footprint centres ``C`` (rows, T) complex."""
    if kernel.compiled():
        return rollout_kernel.pair_minima(C, ga, gb)
    return segment_min((C[ga] - C[gb])[:, None, :])


def segment_min(rel: np.ndarray) -> np.ndarray:
    """min over axes 1 and 2 of |rel| with exact minima between samples, for
    ``rel`` (R, P, T) complex relative positions: (R,)."""
    if rel.shape[2] < 2:
        return np.abs(rel).min(axis=(1, 2))
    p = rel[..., :-1]
    q = rel[..., 1:] - p
    qq = np.maximum(q.real * q.real + q.imag * q.imag, 1e-300)  # q = 0: tau = 0
    tau = np.minimum(np.maximum(-(p.real * q.real + p.imag * q.imag) / qq, 0.0), 1.0)
    return np.abs(p + tau * q).min(axis=(1, 2))
