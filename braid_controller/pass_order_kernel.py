"""The order of passage's cap for one ego, compiled with numba: the loop of
:class:`~braid_controller.pass_order._PassOrderFilter` over every other car and
each path it may take, with the same arithmetic in the same order (Python's
``min(a, b)`` is ``b if b < a else a``, kept so even the sign of a zero is the
same). The Python loop stays the reference (:mod:`braid_controller.kernel`);
the tests compare the two on random scenes.

Units: m, s, m/s, m/s^2.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .thresholds import STANDING_SPEED, STOP_MARGIN


@numba.njit(cache=True, nogil=True, inline="always")
def _committed(v, d, b):
    return math.isfinite(b) and v >= STANDING_SPEED and v * v > 2.0 * b * (d - STOP_MARGIN)


@numba.njit(cache=True, nogil=True, inline="always")
def _cannot_stop(v, d, dt, hard):
    return v >= STANDING_SPEED and v * dt + v * v / (2.0 * hard) > d


@numba.njit(cache=True, nogil=True)
def _after(state, j, k, dists, params, dt):
    """Whether the ego k passes after car j (``dists``: m before their bands)."""
    s, speed, in_box, rank, time, idrank = state
    d_j, d_me = dists
    commit, hard, box_standing = params[1], params[6], params[4]
    v_j = speed[j]
    j_committed = _committed(v_j, d_j, commit)
    standing_in_box = box_standing and v_j < STANDING_SPEED and in_box[j]
    me_committed = (not standing_in_box) and _committed(speed[k], d_me, commit)
    if j_committed != me_committed:
        return j_committed
    if j_committed and math.isfinite(hard):
        j_hard = _cannot_stop(v_j, d_j, dt, hard)
        if j_hard != _cannot_stop(speed[k], d_me, dt, hard):
            return j_hard
    if rank[j] != rank[k]:
        return rank[j] < rank[k]
    if abs(time[j] - time[k]) < params[9]:  # ORDER_TIE
        return idrank[j] < idrank[k]
    return time[j] < time[k]


@numba.njit(cache=True, nogil=True)
def _behind(state, j, k, dist, ego, params):
    """The ego's highest speed to reach its band after car j has cleared it."""
    s, speed, in_box, rank, time, idrank = state
    d_me, d_clear, certain = dist
    entry_s = ego[2]
    gap, box_clear, enter_clear, until_revealed = params[0], params[2], params[3], params[5]
    brake, length = params[7], params[8]
    v_j = speed[j]
    me_in_box = in_box[k]
    d_entry = entry_s - s[k]
    if v_j < STANDING_SPEED or (box_clear and not me_in_box and in_box[j]):
        stop = (d_me if me_in_box else d_entry) - STOP_MARGIN
        return math.sqrt(2.0 * brake * (0.0 if 0.0 > stop else stop))  # Python's max
    if d_me <= STOP_MARGIN:
        return 0.0
    d_stop = d_me
    if enter_clear and not me_in_box:
        d_stop = d_entry if d_entry < d_me else d_me
        if d_stop <= STOP_MARGIN:
            return 0.0
    t_clear = (d_clear + length) / v_j
    stoppable = math.sqrt(2.0 * brake * (d_stop - STOP_MARGIN))
    if t_clear > params[10]:  # PLAN_AHEAD
        return stoppable
    cap = d_me / (t_clear + gap)
    if d_stop < d_me:
        other = (d_stop - STOP_MARGIN) / t_clear
        cap = other if other < cap else cap
    if until_revealed and not certain:
        return stoppable if stoppable > cap else cap
    return cap


@numba.njit(cache=True, nogil=True)
def _cap(state, cands, bands, ego, params):
    """The order of passage's cap on command ``ego[4]`` of car ``ego[0]`` (on
    path ``ego[1]``, entry and exit ``ego[2:4]``, step ``ego[5]`` s); ``cands``:
    each car's candidate paths (CSR) and how many are not guessed U-turns;
    ``bands``: the junction's enter / leave tables."""
    s, speed, in_box, rank, time, idrank = state
    start, flat, likely = cands
    enter, leave = bands
    k, own, u, dt, length = ego[0], ego[1], ego[4], ego[5], params[8]
    s_me = s[k]
    cap = u
    for j in range(s.shape[0]):
        if j == k or start[j + 1] == start[j] or not math.isfinite(time[j]):
            continue
        s_j = s[j]
        n_c = start[j + 1] - start[j]
        # the candidate paths that meet the ego's (and how many usual ones)
        count, common = 0, 0
        for i in range(n_c):
            m = flat[start[j] + i]
            mine_in = enter[own, m]
            if not math.isfinite(mine_in) or s_me >= mine_in:
                continue
            if s_j - length > leave[m, own]:
                continue
            count += 1
            common += i < likely[j]
        for i in range(n_c):
            m = flat[start[j] + i]
            mine_in = enter[own, m]
            if not math.isfinite(mine_in) or s_me >= mine_in:
                continue
            theirs_in, theirs_out = enter[m, own], leave[m, own]
            if s_j - length > theirs_out:
                continue
            certain = common == likely[j] if i < likely[j] else count == n_c
            d_j = theirs_in - s_j
            if d_j > 0 and not _after(state, j, k, (d_j, mine_in - s_me), params, dt):
                continue
            behind = _behind(state, j, k, (mine_in - s_me, theirs_out - s_j, certain), ego, params)
            cap = behind if behind < cap else cap
    return cap


def order_cap(arrays: tuple, bands: tuple, ego: tuple, params: tuple) -> float:
    """The compiled cap (see :func:`_cap`); ``arrays``: the step's order keys as
    arrays and candidate lists (:func:`key_arrays`); ``params``: the filter's
    settings (gap, commit_decel, box_clear, enter_clear, box_standing,
    until_revealed, hard_decel, brake, vehicle length, ORDER_TIE, PLAN_AHEAD)."""
    state, cands = arrays
    return float(_cap(state, cands, bands, ego, params))


def key_arrays(keys) -> tuple:
    """An :class:`~braid_controller.pass_order.OrderKeys` as the kernel's arrays:
    (s, speed, in_box, rank, time, id rank) and the candidates as CSR (start,
    flat, likely). The id rank orders cars as their ids do (the order's ties)."""
    n = len(keys.s)
    idrank = np.empty(n, dtype=np.int64)
    idrank[sorted(range(n), key=keys.ids.__getitem__)] = np.arange(n)
    lens = [len(c) for c in keys.cands]
    start = np.zeros(n + 1, dtype=np.int64)
    start[1:] = np.cumsum(lens)
    flat = np.array([m for c in keys.cands for m in c], dtype=np.int64)
    state = (
        np.array(keys.s, dtype=float),
        np.array(keys.speed, dtype=float),
        np.array(keys.in_box, dtype=np.bool_),
        np.array(keys.rank, dtype=np.int64),
        np.array(keys.time, dtype=float),
        idrank,
    )
    return state, (start, flat, np.array(keys.likely, dtype=np.int64))
