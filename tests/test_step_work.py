"""Work shared by every decision of a step (braid_controller.step_work)."""

from __future__ import annotations

import pytest
from scenes import Line, obs_for

from braid_controller.observation import NEGOTIATION
from braid_controller.step_work import step_work


def test_one_step_work_per_scene_shared_by_every_ego():
    mv = [Line(0, (1.8, -50), (0, 1), lane="S"), Line(1, (50, 1.8), (-1, 0), lane="E")]
    a = obs_for(0, [20.0, 10.0], [8, 8], [NEGOTIATION] * 2, mv, ["S", "E"], [0, 1])
    b = obs_for(1, [20.0, 10.0], [8, 8], [NEGOTIATION] * 2, mv, ["S", "E"], [0, 1])
    b.scene = a.scene  # two egos of one step
    work = step_work(a.scene)
    assert step_work(b.scene) is work and a.scene.work is work
    calls = []
    assert work.memo("k", lambda: calls.append(1) or 42) == 42
    assert work.memo("k", lambda: calls.append(1) or 0) == 42 and calls == [1]
    assert work.atlas is step_work(b.scene).atlas  # junction tables: built once
    assert work.zones.last.shape == (2, 2)
    other = obs_for(0, [21.0, 11.0], [8, 8], [NEGOTIATION] * 2, mv, ["S", "E"], [0, 1])
    assert step_work(other.scene) is not work  # the next step starts afresh


def test_movements_out_of_index_order_are_refused():
    mv = [Line(1, (1.8, -50), (0, 1), lane="S"), Line(0, (50, 1.8), (-1, 0), lane="E")]
    o = obs_for(0, [20.0, 10.0], [8, 8], [NEGOTIATION] * 2, mv, ["S", "E"], [0, 1])
    with pytest.raises(ValueError, match="index order"):
        _ = step_work(o.scene).atlas


def test_shared_tables_are_kept_for_every_junction_of_a_town():
    """A network has a movement tuple per junction: each one's tables are built
    once, however many junctions there are (up to SHARED_MAX values)."""
    from braid_controller.geometry import shared_for_paths

    built = []

    def build(paths):
        built.append(paths)
        return len(built)

    tuples = [(object(),) for _ in range(300)]  # 300 distinct movement tuples
    first = [shared_for_paths(t, build) for t in tuples]
    again = [shared_for_paths(t, build) for t in tuples]
    assert first == again and len(built) == 300
