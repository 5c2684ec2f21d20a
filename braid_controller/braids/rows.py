"""Equal rows of an integer table, grouped in the rows' lexicographic order:
what the braid words of a batch of rollouts (one row per rollout) and their
Dynnikov coordinates (one row per word) are grouped by.

``np.unique(axis=0)`` gives the same groups but sorts a structured view of the
rows; the reference here is a stable ``np.lexsort`` over the columns, and the
compiled kernel (:mod:`braid_controller.kernel`) a merge sort that compares
rows only as far as their first difference (3x faster on the words of a C2
flow). Both give the same arrays.
"""

from __future__ import annotations

import numpy as np

from .. import kernel
from . import compiled


def row_groups(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Equal rows of ``rows`` (W, C) ints: ``first`` (G,) the least index of
    each group, groups in the rows' lexicographic order (column 0 first), and
    ``inverse`` (W,) each row's group."""
    if kernel.compiled():
        return compiled.row_groups(rows)
    srt = np.lexsort(rows.T[::-1])
    sr = rows[srt]
    new = np.concatenate(([True], np.any(sr[1:] != sr[:-1], axis=1)))
    inverse = np.empty(len(rows), dtype=np.intp)
    inverse[srt] = np.cumsum(new) - 1
    return srt[new], inverse  # lexsort is stable: a group's first is its least index
