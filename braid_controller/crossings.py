"""Where two paths of a junction cross: each path's band around the crossing,
for every pair of paths (the order of passage reads it every step).

Units: m.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .following import ON_PATH
from .geometry import PathGeometry, shared_for_paths
from .interaction import distance_to_path

#: Two centre lines closer than this (m) are where two bodies would touch: the
#: following cap's ON_PATH (two half widths). At 2.5 m the bands of two opposing
#: left turns on the paper's junction spanned the whole box (their centre lines
#: run within 2.5 m of each other all through it), so no car was ever before its
#: band inside the box.
TOUCH = ON_PATH
#: Sampling step (m) of the paths for the bands.
STEP = 0.25
#: An exit road shorter than this (m, about three car lengths) has no room to
#: change lanes on: two paths from different roads onto different lanes of it
#: are ordered like a merge. Side by side there, two cars that each needed the
#: other's lane for the next turn stood at the lane ends for minutes (a town's
#: 7.8 m two-lane link behind a merge); a road this short is rare on built
#: junctions, whose exits run 50 m and more.
SHORT_EXIT = 15.0


class Crossings:
    """``enter[a, b]`` / ``leave[a, b]``: where (arc length on path a, m) path a's
    band around its crossing with path b starts and ends (NaN: they do not come
    within TOUCH m; the band ends at path a's exit from the box at the latest),
    for every pair of a junction's paths."""

    def __init__(self, paths: Sequence[PathGeometry]) -> None:
        n = len(paths)
        self.enter = np.full((n, n), np.nan)
        self.leave = np.full((n, n), np.nan)
        samples = [np.arange(0.0, p.length + STEP, STEP) for p in paths]
        for a, pa in enumerate(paths):
            pts = pa.point_at(samples[a])
            for b, pb in enumerate(paths):
                if a == b or pa.from_lane == pb.from_lane:
                    continue  # one approach: the following cap's business
                d = distance_to_path(pts, pb)
                k = int(d.argmin())
                if d[k] >= TOUCH:
                    if short_shared_exit(pa, pb):  # the whole box is their band
                        self.enter[a, b], self.leave[a, b] = pa.entry_s, pa.exit_s
                    continue
                lo, hi = k, k
                while lo > 0 and d[lo - 1] < TOUCH:
                    lo -= 1
                while hi + 1 < len(d) and d[hi + 1] < TOUCH:
                    hi += 1
                # a merge's band runs on along the shared exit lane: past the box
                # the following cap keeps the order, so the band ends at the exit
                self.enter[a, b] = samples[a][lo]
                self.leave[a, b] = min(samples[a][hi], pa.exit_s)
        #: the same as nested lists of floats, for the per-car loops of the
        #: order of passage (an element of a list costs a tenth of an array's)
        self.enter_rows: list[list[float]] = self.enter.tolist()
        self.leave_rows: list[list[float]] = self.leave.tolist()


def short_shared_exit(pa: PathGeometry, pb: PathGeometry) -> bool:
    """Whether two paths from different roads leave by one road (their optional
    ``to_edge``) whose part on the paths after the box is shorter than
    :data:`SHORT_EXIT` m for either (see there)."""
    road = getattr(pa, "to_edge", None)
    if road is None or road != getattr(pb, "to_edge", None):
        return False
    if pa.from_lane.rsplit("_", 1)[0] == pb.from_lane.rsplit("_", 1)[0]:
        return False  # one road's lanes side by side: as they came, they go on
    return min(pa.length - pa.exit_s, pb.length - pb.exit_s) < SHORT_EXIT


def crossings(paths: Sequence[PathGeometry]) -> Crossings:
    """The :class:`Crossings` of a movement tuple (built once per process)."""
    return shared_for_paths(paths, Crossings)
