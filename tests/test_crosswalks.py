"""A braid car and people at crossings (braid_controller.crosswalks): pure
geometry and kinematics, no SUMO. A car drives north along x = 1.8 m; a
crossing runs along x at y = 50 m (3 m wide)."""

from __future__ import annotations

import math

import numpy as np
from scenes import Line

from braid_controller.crosswalks import (
    QUEUED,
    STOP_GAP,
    WAVE_AFTER,
    CrossingMap,
    Crosswalks,
    People,
    Waved,
    yield_speed,
)
from braid_controller.following import safe_speed
from braid_controller.rollouts import FOLLOW_GAP

DT = 0.1
LENGTH = 4.7
PATH = Line(0, (1.8, 0.0), (0.0, 1.0), length=100.0)


def _walks(priority: bool = True, far_end: float = 3.6) -> Crosswalks:
    return Crosswalks((CrossingMap("c", (-3.6, 50.0), (far_end, 50.0), 3.0, priority),))


def _people(walks, pos, vel) -> People:
    return People(
        np.asarray(pos, float).reshape(-1, 2), np.asarray(vel, float).reshape(-1, 2), walks
    )


def _drive(walks, person, velocity, *, s0=0.0, v0=10.0, seconds=20.0):
    """Drive the car at 10 m/s under the rule (braking at most 9 m/s^2,
    speeding up at most 2.6 m/s^2) while the person walks straight on at
    ``velocity``; returns the car's (s, v) and the person's position per step."""
    s, v = s0, v0
    p = np.asarray(person, float)
    out = []
    for _ in range(int(seconds / DT)):
        cap = yield_speed(s, v, LENGTH, PATH, _people(walks, p, velocity), DT)
        u = min(10.0, cap)
        v = min(max(u, v - 9.0 * DT, 0.0), v + 2.6 * DT)
        s += v * DT
        p = p + np.asarray(velocity, float) * DT
        out.append((s, v, p.copy()))
    return out


def _zone(walks):
    (z,) = walks.zones(PATH)
    return z


def test_where_a_path_meets_a_crossing():
    walks = _walks()
    z = _zone(walks)
    # the strip is y in [48.5, 51.5]; the car's half width (0.9 m) widens it
    assert 47.5 <= z.s_in <= 47.75 and 52.25 <= z.s_out <= 52.5
    # the car's body sweeps x in [0.9, 2.7], i.e. t = x + 3.6 in [4.5, 6.3]
    assert math.isclose(z.t_lo, 4.5, abs_tol=1e-9) and math.isclose(z.t_hi, 6.3, abs_tol=1e-9)


def test_a_car_yields_to_a_person_stepping_onto_a_zebra():
    walks = _walks()
    z = _zone(walks)
    # a person at the kerb's edge (t = -0.5), stepping on at 1 m/s
    run = _drive(walks, (-4.1, 50.0), (1.0, 0.0), s0=10.0)
    band = [(s, p) for s, _, p in run if z.t_lo - 0.5 <= p[0] + 3.6 <= z.t_hi + 0.5]
    assert band, "the person reaches the car's band"
    for s, p in band:  # while the person is in the band the car is before the crossing
        assert s < z.s_in, (s, p)
    stopped = [s for s, v, _ in run if v == 0.0]
    assert stopped and max(stopped) <= z.s_in - STOP_GAP + 1e-6
    assert run[-1][0] > z.s_out + LENGTH  # and it went on once they had passed


def test_a_car_passes_behind_a_person_who_has_crossed_its_lane():
    # a wide road (14.4 m): the person is still on the crossing long after
    # passing the car's band
    walks = _walks(far_end=10.8)
    z = _zone(walks)
    run = _drive(walks, (-2.6, 50.0), (1.3, 0.0))
    off_crossing = next(k for k, (_, _, p) in enumerate(run) if p[0] > 10.8)
    s_then = run[off_crossing][0]
    assert s_then > z.s_out + LENGTH, "the car was across before the person left the crossing"
    for s, _, p in run:  # never beside the person: it passed behind
        if z.s_in <= s <= z.s_out + LENGTH:
            assert p[0] + 3.6 > z.t_hi + 0.5


def test_a_person_waiting_at_a_kerb_holds_cars_at_a_zebra_only():
    kerb = ((-4.6, 50.0), (0.0, 0.0))  # standing 1 m before the crossing
    zebra = yield_speed(20.0, 10.0, LENGTH, PATH, _people(_walks(True), *kerb), DT)
    room = _zone(_walks()).s_in - STOP_GAP - 20.0
    assert zebra == safe_speed(room, 0.0, DT)
    plain = yield_speed(20.0, 10.0, LENGTH, PATH, _people(_walks(False), *kerb), DT)
    assert plain == math.inf
    stepping = ((-4.6, 50.0), (1.3, 0.0))
    held = yield_speed(20.0, 10.0, LENGTH, PATH, _people(_walks(False), *stepping), DT)
    assert held == safe_speed(room, 0.0, DT)


def test_a_person_walking_past_a_zebras_kerb_holds_a_car_that_can_still_stop():
    # on the sidewalk across the crossing's west end, walking along the road (+y):
    # they may turn onto the zebra there without slowing (SUMO's people do)
    walks = _walks()
    room = _zone(walks).s_in - STOP_GAP - 20.0
    passing = _people(walks, (-4.6, 49.0), (0.0, 1.3))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, passing, DT) == safe_speed(room, 0.0, DT)
    # a car too close to stop gently for them goes on (it would stop on the zebra)
    assert yield_speed(44.0, 10.0, LENGTH, PATH, passing, DT) == math.inf
    # at a crossing without priority the same walk does not hold it
    plain = _people(_walks(False), (-4.6, 49.0), (0.0, 1.3))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, plain, DT) == math.inf


def test_a_car_waits_before_a_zebra_when_it_would_stand_on_it_for_the_next():
    # two zebras along the path; a person on the second, in the car's band
    def walks(y2):
        return Crosswalks(
            (
                CrossingMap("a", (-3.6, 50.0), (3.6, 50.0), 3.0, True),
                CrossingMap("b", (-3.6, y2), (3.6, y2), 3.0, True),
            )
        )

    near, far = walks(57.0), walks(75.0)
    first, second = near.zones(PATH)
    on_second = ((1.8, 57.0), (1.3, 0.0))
    # stopping for the second would leave its body on the first: it stops before the first
    got = yield_speed(20.0, 10.0, LENGTH, PATH, _people(near, *on_second), DT)
    assert got == safe_speed(first.s_in - STOP_GAP - 20.0, 0.0, DT)
    # with room between them it drives on to the second and stops there
    _, later = far.zones(PATH)
    got = yield_speed(20.0, 10.0, LENGTH, PATH, _people(far, (1.8, 75.0), (1.3, 0.0)), DT)
    assert got == safe_speed(later.s_in - STOP_GAP - 20.0, 0.0, DT)


def test_people_walking_away_or_elsewhere_do_not_hold_a_car():
    walks = _walks()
    away = _people(walks, (-4.6, 50.0), (-1.3, 0.0))  # leaving the kerb
    assert yield_speed(20.0, 10.0, LENGTH, PATH, away, DT) == math.inf
    far = _people(walks, (-30.0, 50.0), (1.3, 0.0))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, far, DT) == math.inf
    behind = _people(walks, (1.8, 10.0), (0.0, 0.0))  # in the lane, behind the car
    assert yield_speed(20.0, 10.0, LENGTH, PATH, behind, DT) == math.inf
    # beside the car's body, 1.3 m off its path, 0.3 m behind its front
    beside = _people(walks, (0.5, 19.7), (0.0, 0.0))
    assert yield_speed(20.0, 0.0, LENGTH, PATH, beside, DT) == math.inf


def test_a_car_too_close_to_stop_goes_on_but_never_into_a_person():
    walks = _walks()
    z = _zone(walks)
    s = z.s_in - STOP_GAP - 3.0  # 3 m before the stop point at 10 m/s: 11 m to stop gently
    kerb = _people(walks, (-4.6, 50.0), (0.0, 0.0))
    assert yield_speed(s, 10.0, LENGTH, PATH, kerb, DT) == math.inf
    # someone in its lane ahead: it stops behind them whatever the crossing
    ahead = _people(walks, (1.8, s + 20.0), (0.0, 0.0))
    assert yield_speed(s, 10.0, LENGTH, PATH, ahead, DT) <= safe_speed(20.0 - 0.24, 0.0, DT)


def test_a_car_too_late_to_stop_gently_brakes_for_a_walker_who_would_reach_it_first():
    walks = _walks()
    z = _zone(walks)
    room = 8.0  # at 10 m/s: 11.1 m to stop gently, 5.6 m braking hard
    s = z.s_in - STOP_GAP - room
    # at the far kerb, 1.7 m beyond the band the car's body sweeps, walking onto
    # the zebra: there within about 0.6 s, before the car clears it (1.9 s)
    far = _people(walks, (4.4, 50.0), (-1.2, 0.0))
    assert yield_speed(s, 10.0, LENGTH, PATH, far, DT) == safe_speed(room, 0.0, DT)
    for front, _, p in _drive(walks, (4.4, 50.0), (-1.2, 0.0), s0=s, seconds=6.0):
        # the person's disc never overlaps the car's body (1.8 m wide)
        assert not (abs(p[0] - 1.8) < 0.9 + 0.24 and front - LENGTH - 0.24 < p[1] < front + 0.24)
    # walking along the sidewalk across the zebra's line 2.2 m beyond its end
    # (past the kerb), 3.1 m from the band: the same
    corner = _people(walks, (5.8, 49.0), (0.0, 1.3))
    assert yield_speed(s, 10.0, LENGTH, PATH, corner, DT) == safe_speed(room, 0.0, DT)
    # at the near kerb, 5.5 m from the band: the car clears the crossing first;
    # and someone walking to the far corner beside the zebra's line is not counted
    near = _people(walks, (-4.6, 50.0), (1.2, 0.0))
    assert yield_speed(s, 10.0, LENGTH, PATH, near, DT) == math.inf
    beside = _people(walks, (4.6, 47.5), (0.0, 1.3))
    assert yield_speed(s, 10.0, LENGTH, PATH, beside, DT) == math.inf
    # with the car still able to stop gently the walker past the kerb does not
    # hold it (a moving car goes on past a walker who may not turn)
    s = z.s_in - STOP_GAP - 12.0
    assert yield_speed(s, 10.0, LENGTH, PATH, corner, DT) == math.inf


def test_a_person_heading_onto_a_zebra_holds_a_car_one_walking_past_does_not():
    walks = _walks()
    room = _zone(walks).s_in - STOP_GAP - 20.0
    # 3.2 m from the zebra's start, walking diagonally onto it (on it in 2.5 s)
    up = _people(walks, (-5.6, 47.5), (0.9, 0.9))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, up, DT) == safe_speed(room, 0.0, DT)
    # walking along the sidewalk past the zebra's end, away from it, and too far
    past = _people(walks, (-4.6, 46.0), (0.0, 1.3))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, past, DT) == math.inf
    away = _people(walks, (-5.6, 47.5), (-0.9, -0.9))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, away, DT) == math.inf
    far = _people(walks, (-9.6, 44.0), (0.9, 0.9))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, far, DT) == math.inf
    # at a crossing without priority nobody on the way holds it
    plain = _walks(False)
    up = _people(plain, (-5.6, 47.5), (0.9, 0.9))
    assert yield_speed(20.0, 10.0, LENGTH, PATH, up, DT) == math.inf


def test_a_car_does_not_enter_a_crossing_it_cannot_clear():
    walks = _walks()
    z = _zone(walks)
    room = z.s_in - STOP_GAP - 20.0
    nobody = _people(walks, (-30.0, 20.0), (0.0, 0.0))  # someone far off
    # a car stands 2 m beyond the crossing: no room for this car's body there
    queued = z.s_out + 2.0 - 20.0
    cap = yield_speed(20.0, 10.0, LENGTH, PATH, nobody, DT, queue=queued)
    assert cap == safe_speed(room, 0.0, DT)
    # room for its body and 1 m beyond the crossing, but not for the standstill
    # gap it keeps behind the car ahead: it would stop with its rear on the crossing
    tight = z.s_out + LENGTH + 1.5 - 20.0
    cap = yield_speed(20.0, 10.0, LENGTH, PATH, nobody, DT, queue=tight)
    assert cap == safe_speed(room, 0.0, DT)
    # room enough beyond it, or nobody queued: it goes
    roomy = z.s_out + LENGTH + 1.0 + FOLLOW_GAP + 0.5 - 20.0
    assert yield_speed(20.0, 10.0, LENGTH, PATH, nobody, DT, queue=roomy) == math.inf
    assert yield_speed(20.0, 10.0, LENGTH, PATH, nobody, DT) == math.inf


def test_a_car_held_by_its_decision_waits_before_a_crossing_not_on_it():
    walks = _walks()
    z = _zone(walks)
    nobody = _people(walks, (-30.0, 20.0), (0.0, 0.0))
    s = z.s_in - STOP_GAP - 6.0  # 6 m before the crossing's stop point, at 5 m/s
    held = yield_speed(s, 5.0, LENGTH, PATH, nobody, DT, held=True)
    assert held == safe_speed(6.0, 0.0, DT)
    assert yield_speed(s, 5.0, LENGTH, PATH, nobody, DT) == math.inf
    # too close to stop before it even braking hard: the hold is the decision's own
    assert (
        yield_speed(z.s_in - STOP_GAP - 0.5, 8.0, LENGTH, PATH, nobody, DT, held=True) == math.inf
    )


def test_a_person_standing_beside_the_path_clear_of_the_body_does_not_hold_a_car():
    walks = _walks()
    # 1.4 m from the path, 10 m ahead: 0.26 m clear of the body and the disc
    standing = _people(walks, (0.4, 30.0), (0.0, 0.0))
    assert yield_speed(20.0, 5.0, LENGTH, PATH, standing, DT) == math.inf
    # walking there, the same person keeps the car at a distance
    walking = _people(walks, (0.4, 30.0), (0.0, 1.3))
    assert yield_speed(20.0, 5.0, LENGTH, PATH, walking, DT) == safe_speed(10.0 - STOP_GAP, 0.0, DT)


def test_a_car_standing_a_few_cm_past_its_stop_point_still_waits():
    # SUMO's steps leave a stopped car a few cm beyond where it meant to stop
    walks = _walks()
    stop = _zone(walks).s_in - STOP_GAP
    kerb = _people(walks, (-4.6, 50.0), (0.0, 0.0))
    for s in (stop + 0.05, stop + 0.4):
        assert yield_speed(s, 0.0, LENGTH, PATH, kerb, DT) == safe_speed(0.0, 0.0, DT), s
    # creeping on to the zone's edge, the same: it stops at the edge
    edge = _zone(walks).s_in
    assert yield_speed(edge + 0.05, 0.0, LENGTH, PATH, kerb, DT) == safe_speed(0.0, 0.0, DT)
    # a front well into the zone clears the crossing
    assert yield_speed(edge + 1.0, 0.0, LENGTH, PATH, kerb, DT) == math.inf


def test_a_car_standing_short_of_the_strip_still_stands_before_the_crossing():
    """The order of passage stops cars at the box's entry, which can lie past
    the zone's edge (the strip widened by half the car's width): a car standing
    there, short of the strip, still waits for people; one driving through at
    the same place is at the crossing and clears it."""
    walks = _walks()
    edge = _zone(walks).s_in
    kerb = _people(walks, (-4.6, 50.0), (0.0, 0.0))
    for s in (edge + 0.36, edge + 0.85):  # the strip begins 0.9 m past the edge here
        assert yield_speed(s, 0.0, LENGTH, PATH, kerb, DT) == safe_speed(0.0, 0.0, DT), s
        assert yield_speed(s, 0.9, LENGTH, PATH, kerb, DT) == safe_speed(0.0, 0.0, DT), s
        assert yield_speed(s, 3.0, LENGTH, PATH, kerb, DT) == math.inf, s


def test_a_car_moving_off_waits_for_someone_walking_to_the_zebras_corner():
    # on the sidewalk 2.7 m beyond the zebra's east end (outside its 2 m kerb),
    # the end by the car's lane, walking along it (+y) towards the zebra's axis:
    # SUMO's people turn onto the zebra from there without slowing
    walks = _walks()
    stop = _zone(walks).s_in - STOP_GAP
    corner = _people(walks, (6.3, 47.5), (0.0, 1.3))
    assert yield_speed(stop, 0.0, LENGTH, PATH, corner, DT) == safe_speed(0.0, 0.0, DT)
    # a car driving at speed is not held by them (it is across before they turn)
    assert yield_speed(20.0, 10.0, LENGTH, PATH, corner, DT) == math.inf
    # walking away from the axis, still far from it, beyond 3 m of the end, at
    # the far end (they reach the car's lane after it has gone), walking away
    # from the zebra, or at a crossing without priority: the car goes
    for pos, vel, priority in (
        ((6.3, 47.5), (0.0, -1.3), True),
        ((6.3, 45.0), (0.0, 1.3), True),
        ((7.0, 47.5), (0.0, 1.3), True),
        ((-6.3, 47.5), (0.0, 1.3), True),
        ((5.0, 48.5), (1.0, 0.8), True),
        ((6.3, 47.5), (0.0, 1.3), False),
    ):
        w = _walks(priority)
        assert yield_speed(stop, 0.0, LENGTH, PATH, _people(w, pos, vel), DT) == math.inf, pos


def test_a_car_in_the_box_goes_once_a_person_standing_at_the_kerb_waits_for_it():
    """SUMO's people wait at a zebra's kerb for a car already in the junction:
    a car standing in the box before that zebra, held only by someone standing
    still at its kerb, goes after WAVE_AFTER s; anyone who moves holds it."""
    walks = _walks()
    stand = _zone(walks).s_in - STOP_GAP  # its stop point, past the box's entry (45 m)
    kerb = ((-4.6, 50.0), (0.0, 0.0))

    def standing(path, person, wave, seconds):
        caps = []
        for _ in range(round(seconds / DT)):
            caps.append(
                yield_speed(stand, 0.0, LENGTH, path, _people(walks, *person), DT, wave=wave)
            )
        return caps

    wave = Waved()
    caps = standing(PATH, kerb, wave, WAVE_AFTER)
    assert max(caps) < QUEUED  # it waits for them first
    assert standing(PATH, kerb, wave, 0.2) == [math.inf, math.inf]  # then takes their wait
    assert wave.crossings == {"c"}
    # someone moving at the kerb holds it even then (walking along it, towards the zebra)
    walking = ((-4.6, 50.0), (0.0, 1.0))
    assert max(standing(PATH, walking, wave, 0.2)) < QUEUED
    # without the memory, or before the box's entry, a standing person holds it for good
    assert max(standing(PATH, kerb, None, 2 * WAVE_AFTER)) < QUEUED
    before = Line(0, (1.8, 0.0), (0.0, 1.0), length=100.0, entry=48.0)
    late = Waved()
    assert max(standing(before, kerb, late, 2 * WAVE_AFTER)) < QUEUED and not late.crossings
    # a car that does not stand (creeping) keeps waiting; its count starts again
    creep = Waved()
    for _ in range(round(2 * WAVE_AFTER / DT)):
        yield_speed(stand - 0.3, 0.5, LENGTH, PATH, _people(walks, *kerb), DT, wave=creep)
    assert creep.mutual == 0.0 and not creep.crossings
