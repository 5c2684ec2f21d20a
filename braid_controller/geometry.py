"""Path geometry the controllers work on: polylines with vectorised arc-length
queries (the rollouts' hot path), the braid projection angle of a path, and the
movements that start on an approach lane.

Pure numpy, so that the controller needs nothing from the simulator side;
``sumo_net.junction.Movement`` builds its paths from these.

Units and conventions: m for positions and arc lengths, rad for angles, headings
counter-clockwise from +x (east).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Callable, Sequence
from typing import Protocol, TypeVar

import numpy as np


class Polyline:
    """A 2-D polyline (m) parametrised by arc length ``s`` in [0, length].

    ``point_at`` / ``heading_at`` take numpy arrays of any shape and clamp ``s``
    to the ends. Public arrays (read-only by convention): ``points`` (M, 2),
    ``cum`` (M,) arc length at each point, ``directions`` (M - 1, 2) unit direction
    of each segment, ``segment_length`` (M - 1,), ``segment_heading`` (M - 1,) rad.
    """

    __slots__ = (
        "points",
        "cum",
        "length",
        "end_direction",
        "directions",
        "segment_heading",
        "segment_length",
        "last_segment",
    )

    def __init__(self, points: np.ndarray) -> None:
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError(f"a polyline needs at least 2 points of shape (M, 2), got {pts.shape}")
        # drop repeated points: zero-length segments have no heading
        keep = np.r_[True, np.any(np.abs(np.diff(pts, axis=0)) > 1e-9, axis=1)]
        pts = pts[keep]
        if len(pts) < 2:
            raise ValueError("a polyline needs two distinct points")
        seg = np.diff(pts, axis=0)
        seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.points = pts
        self.segment_length = seg_len
        self.cum = np.r_[0.0, np.cumsum(seg_len)]
        self.length = float(self.cum[-1])
        self.directions = seg / seg_len[:, None]
        self.segment_heading = np.arctan2(seg[:, 1], seg[:, 0])
        self.last_segment = len(seg_len) - 1
        #: unit direction (2,) of the last segment: where the path leads on
        self.end_direction = self.directions[-1].copy()

    def _segment(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # np.minimum/maximum rather than np.clip: clip's wrapper costs more than
        # the work on the few hundred points of a rollout table
        s = np.minimum(np.maximum(np.asarray(s, dtype=float), 0.0), self.length)
        idx = np.minimum(np.searchsorted(self.cum, s, side="right") - 1, self.last_segment)
        return s, idx

    def point_at(self, s: np.ndarray | float) -> np.ndarray:
        """Points (m) at arc lengths ``s``: shape ``s.shape + (2,)``."""
        s, idx = self._segment(s)
        return self.points[idx] + (s - self.cum[idx])[..., None] * self.directions[idx]

    def heading_at(self, s: np.ndarray | float) -> np.ndarray:
        """Heading (rad, CCW from +x) of the segment at arc lengths ``s``."""
        _, idx = self._segment(s)
        return self.segment_heading[idx]

    def project(self, xy: np.ndarray) -> np.ndarray:
        """Arc length of the closest point of the polyline to each point ``xy``
        (shape (..., 2)), vectorised over points and segments."""
        # x and y apart: a reduction over an axis of two costs more than the sum
        # it makes (the same arithmetic, so the same bits)
        p = np.asarray(xy, dtype=float)
        px, py = p[..., 0, None], p[..., 1, None]  # (..., 1)
        ax, ay = self.points[:-1, 0], self.points[:-1, 1]
        dx, dy = self.directions[:, 0], self.directions[:, 1]
        t = np.minimum(np.maximum((px - ax) * dx + (py - ay) * dy, 0.0), self.segment_length)
        ex, ey = px - (ax + t * dx), py - (ay + t * dy)
        k = np.argmin(ex * ex + ey * ey, axis=-1)
        flat = t.reshape(-1, t.shape[-1])
        return self.cum[k] + flat[np.arange(len(flat)), k.ravel()].reshape(k.shape)


def lateral_axis(heading: float) -> np.ndarray:
    """Unit vector (2,) to the driver's right of a vehicle driving at ``heading``
    (rad): +x for a northbound car, as in the paper."""
    return np.array([math.sin(heading), -math.cos(heading)])


def projection_angle(axis: np.ndarray) -> float:
    """Angle (rad, CCW from +x) of a lateral axis: the ``angle`` of braidlab's
    projection ``x' = cos(angle) x + sin(angle) y`` for a vehicle on that path."""
    return math.atan2(axis[1], axis[0])


class PathGeometry(Protocol):
    """A movement's path as the controllers use it (``sumo_net.Movement`` is one).

    ``index`` is the path's position in the junction's movement tuple (the tuple
    an :class:`~braid_controller.observation.Observation` carries);
    ``from_lane`` the approach lane id; ``entry_s`` / ``exit_s`` (m) where the path
    enters and leaves the junction; ``lateral_axis`` (2,) the unit vector to the
    driver's right on the approach; ``polyline`` the path itself; ``limits``
    per lane of the path in driving order (arc length m where it starts, speed
    limit m/s), empty when unknown. A path may also say ``turnaround`` (True:
    a U-turn, which :func:`movements_from` leaves out of the guesses; a path
    without the attribute is none) and ``to_edge`` (the road it leaves by: two
    paths onto a short one are ordered like a merge, see
    :data:`braid_controller.crossings.SHORT_EXIT`).
    """

    index: int
    from_lane: str
    entry_s: float
    exit_s: float
    lateral_axis: np.ndarray
    polyline: Polyline

    @property
    def limits(self) -> tuple[tuple[float, float], ...]: ...

    @property
    def length(self) -> float: ...

    @property
    def projection_angle(self) -> float: ...

    def point_at(self, s: np.ndarray) -> np.ndarray: ...


def movements_from(
    movements: Sequence[PathGeometry], approach_lane: str, turnarounds: bool = False
) -> list[int]:
    """Indices (``index``) of the movements that start on ``approach_lane``, the
    hypotheses of a car seen there: U-turns (``turnaround``) left out unless
    ``turnarounds`` (then last), since a car rarely makes one and each would add
    a path to every car's guesses; a car on one is modelled on it once it shows
    it by entering the junction. The order of passage asks for them (a U-turn
    nobody expected merged into a car's exit, see :mod:`.pass_order`)."""
    by_lane = shared_for_paths(movements, _ByLane)  # asked for every car every step
    common = by_lane.common.get(approach_lane, [])
    if not turnarounds:
        return list(common)
    return common + by_lane.turns.get(approach_lane, [])


class _ByLane:
    """A movement tuple's indices per approach lane, in tuple order: U-turns
    (``turnaround``) apart."""

    def __init__(self, movements: Sequence[PathGeometry]) -> None:
        self.common: dict[str, list[int]] = {}
        self.turns: dict[str, list[int]] = {}
        for m in movements:
            by = self.turns if getattr(m, "turnaround", False) else self.common
            by.setdefault(m.from_lane, []).append(m.index)


T = TypeVar("T")

# Process-local: every value is a pure function of a junction's movement tuple
# (which all observations of a junction share) and never mutated. Keyed by the
# builder and the tuple's id, holding the tuple so that the id stays valid. A
# network run has one tuple per junction (a town: hundreds), so the oldest entry
# goes first past SHARED_MAX (a whole clear made a 25-junction town rebuild its
# tables every few steps).
_SHARED: OrderedDict[tuple[object, int], tuple[Sequence[PathGeometry], object]] = OrderedDict()
#: Most values kept (three builders per junction: atlas, zones, box crossings).
SHARED_MAX = 4096


def shared_for_paths(paths: Sequence[PathGeometry], build: Callable[[Sequence], T]) -> T:
    """``build(paths)``, made once per process for this movement tuple and shared
    by every controller (conflict zones, the path atlas)."""
    key = (build, id(paths))
    hit = _SHARED.get(key)
    if hit is None or hit[0] is not paths:
        while len(_SHARED) >= SHARED_MAX:
            _SHARED.popitem(last=False)
        hit = _SHARED[key] = (paths, build(paths))
    else:
        _SHARED.move_to_end(key)
    return hit[1]  # type: ignore[return-value]
