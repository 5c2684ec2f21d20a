"""Work shared by every vehicle's decision of one simulation step.

All controllers of a step observe the same :class:`~braid_controller.observation.Scene`.
What does not depend on the ego (the junction's path atlas and conflict zones
today; each vehicle's options, their sampled points and the pair tables between
any two vehicles' options are what belongs here next) is computed once for the
step and served to every ego's decision; what is the ego's own (its projection,
its view of others' paths and speeds, its hypotheses) stays in its controller.

A :class:`StepWork` lives on its scene (``Scene.work``), so it is dropped with
the step and two runs in one process never share one.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any

from .geometry import shared_for_paths
from .interaction import ConflictZones, conflict_zones
from .observation import EXECUTION, Scene
from .rollouts import PathAtlas


class StepWork:
    """The shared work of one scene: junction-wide tables (built once per
    process per movement tuple) and a memo for anything else computed once per
    step (:meth:`memo`)."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self._memo: dict[Hashable, Any] = {}

    @property
    def atlas(self) -> PathAtlas:
        """Every path of the junction in one set of arrays (row k = movement k)."""
        return shared_for_paths(self.scene.movements, _atlas_of)

    @property
    def zones(self) -> ConflictZones:
        """The junction's conflict zones."""
        return conflict_zones(self.scene.movements)

    def memo(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """``build()``, computed once per step for ``key`` and then shared."""
        if key not in self._memo:
            self._memo[key] = build()
        return self._memo[key]


def step_work(scene: Scene) -> StepWork:
    """The :class:`StepWork` of ``scene``, made on first use."""
    work = scene.work
    if work is None:
        work = scene.work = StepWork(scene)
    return work


def _atlas_of(movements) -> PathAtlas:
    """A junction's :class:`PathAtlas`, after checking that row k is the
    movement with ``index`` k (built once per movement tuple)."""
    bad = next((k for k, m in enumerate(movements) if m.index != k), None)
    if bad is not None:
        raise ValueError(
            f"observation movements must be in index order: movements[{bad}] "
            f"has index {movements[bad].index}"
        )
    return PathAtlas(movements)


def lane_fronts(scene: Scene) -> dict[str, int]:
    """Approach lane -> index of its first car before the junction (the largest
    s there, the first such car on a tie), computed once per step: the stop
    line's quiet junction and the hold schedule's queued cars both ask it."""
    return step_work(scene).memo("lane fronts", lambda: _lane_fronts(scene))


def _lane_fronts(scene: Scene) -> dict[str, int]:
    s = scene.s.tolist()
    out: dict[str, int] = {}
    for j, (lane, z) in enumerate(zip(scene.approach, scene.zone.tolist(), strict=True)):
        if z < EXECUTION and lane:
            f = out.get(lane)
            if f is None or s[j] > s[f]:
                out[lane] = j
    return out
