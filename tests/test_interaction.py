"""The interaction set (braid_controller.interaction)."""

from __future__ import annotations

from scenes import Line

from braid_controller.rollouts import AgentOptions


def test_interaction_set_drops_followers_and_vehicles_past_the_conflicts():
    from braid_controller.interaction import ConflictZones, interaction_set

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")
    zones = ConflictZones([north, west])
    assert 60 < zones.last[0, 1] < 70  # west's path meets north's around x = 1.8
    speeds = ((4.0, 0.3), (8.0, 0.7))
    agents = [
        AgentOptions(((north, 1.0),), speeds, 30.0),  # the ego
        AgentOptions(((north, 1.0),), speeds, 10.0),  # behind it on its lane: a follower
        AgentOptions(((north, 1.0),), speeds, 45.0),  # ahead of it: a leader, kept
        AgentOptions(((west, 1.0),), speeds, 40.0),  # approaching the crossing: kept
        AgentOptions(((west, 1.0),), speeds, 90.0),  # past the crossing: dropped
    ]
    kept, at = interaction_set(agents, 0, zones)
    assert at == 0 and [a.s0 for a in kept] == [30.0, 45.0, 40.0]


def test_interaction_set_drops_a_vehicle_that_cannot_arrive_before_the_ego_has_passed():
    from braid_controller.interaction import ConflictZones, interaction_set

    north = Line(0, (1.8, -60), (0, 1), length=120, entry=57, lane="S")
    west = Line(1, (60, 1.8), (-1, 0), length=120, entry=57, lane="E")
    zones = ConflictZones([north, west])
    assert zones.first[0, 1] < zones.last[0, 1]
    ego = AgentOptions(((north, 1.0),), ((4.0, 0.3), (8.0, 0.7)), 50.0)  # 10 m from x = 1.8
    near = AgentOptions(((west, 1.0),), ((4.0, 0.3), (8.0, 0.7)), 45.0)
    far = AgentOptions(((west, 1.0),), ((2.0, 0.3), (4.0, 0.7)), 0.0)  # ~50 m at <= 4 m/s
    kept, at = interaction_set([ego, near, far], 0, zones, horizon=10.0, length=4.7)
    assert at == 0 and [a.s0 for a in kept] == [50.0, 45.0]
    # without a horizon (C2-C5 below the budget) the far car stays
    assert len(interaction_set([ego, near, far], 0, zones)[0]) == 3
