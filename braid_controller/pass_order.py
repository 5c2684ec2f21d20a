"""Who passes first, before and inside the junction: a command filter.

Every car computes the same order from what every car observes, so that the
second of two cars whose paths cross passes *behind* the first instead of
stopping at its line (a car standing at its line looks to the rollouts, which
move every car at a constant speed, like one about to cross; waiting for the
risk to fall served conflicting movements one car at a time):

* **The order.** Every car near the junction gets a key: cars in the box come
  first (the one with the most negative time to the entry first), then the cars
  before it by their place in their lane's queue (the first car of each approach
  lane, then the second ones, ...: one car of each approach in turn, as at an
  all-way stop), then by the time they need to reach the box entry at their
  speed now (a car slower than :data:`ORDER_CRAWL` counts at it: a car standing at its
  line goes before one still a few seconds away) less ``wait_weight`` times the
  time it has stood before the box (``Scene.waited``: anyone watching sees how
  long a car has stood; a car that has waited goes before one that has not,
  however regular the cross stream), ties (:data:`ORDER_TIE` s) by vehicle id.
  Positions, speeds, approach lanes, ids and how long each car has stood are in
  every observation, so every car derives the same order and no message is needed.
* **Commitment.** A car whose front is in its band for a pair, or that moves and
  could stop before its band only braking harder than ``commit_decel``, goes
  first for that pair whatever the order (nobody pulls out in front of a car
  that would have to brake hard; SUMO's drivers in mixed traffic keep their
  right of way). A car that stands is never committed, and (``box_standing``)
  a car does not count itself committed against one standing in the box.
* **Yielding.** For every car before it (or committed) whose paths can meet the
  ego's (its revealed path, or any path from its approach lane while it is
  unrevealed, as the rollouts hypothesise) and that has not cleared the crossing
  (its rear past its band, the stretch where the two centre lines are within two
  half widths, :class:`~braid_controller.crossings.Crossings`), the ego reaches
  its own band no sooner than ``order_gap`` s after the other's rear leaves the
  other's band at the other's speed now: it slows to pass behind, planning so
  only when the other clears within :data:`PLAN_AHEAD` s (until then it only
  keeps able to stop before its band). An earlier car that stands has not
  started: the ego stops before the box entry (or, in the box, before its band)
  until it moves; with ``box_clear`` it also waits before the entry while the
  other is in the box, and with ``enter_clear`` it times its arrival at the
  entry, not only at its band, after the other's clearing: it never enters the
  box while an earlier car on its path has not passed. With ``until_revealed``
  an earlier car that only may be on a meeting path (unrevealed, and some of
  its lane's paths miss the ego's) is not passed behind before it reveals its
  path: the ego only stays able to stop. A yielding car brakes at no more than
  ``commit_decel``, or it would look committed while it means to stop.
* **Held by people** (``people_held``). A head of queue standing before the box
  because people at a crossing on its path hold it there
  (:func:`~braid_controller.crosswalks.held_by_people`, every path it may
  take) leaves the order while they do: the others do not wait for a car that
  cannot go (a car kept at its zebra held every crossing stream at the box
  entry). It comes back, with the time it has waited, once they let it go.

The braid decision still picks the ego's speed option (the recipe's modelling,
objective and hold schedule, before the box); this filter only caps it, as the following
cap does after it. The keys are computed once per step for every car
(:func:`order_keys`, on the step's shared work).

Units: m, s, m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import kernel, pass_order_kernel
from .config import BraidConfig
from .crossings import crossings
from .crosswalks import held_by_people
from .decision import Decision
from .following import FOLLOW_DECEL
from .geometry import movements_from
from .observation import EXECUTION, Observation, Scene
from .step_work import step_work
from .thresholds import STANDING_SPEED, STOP_MARGIN

# a car below STANDING_SPEED counts as not started (standing); a waiting car
# stops STOP_MARGIN before the box entry (before its band once in the box)

#: Below this speed (m/s) a car's time to the box entry counts at this speed.
#: With a distance-only order (every car at 13.9 m/s) a car far away that had
#: chosen its slow option held the faster cars behind it for tens of metres (T2).
ORDER_CRAWL = 1.0
#: Keys closer than this (s) are a tie, broken by vehicle id.
ORDER_TIE = 0.05
#: Front to front (m): a head of queue this close behind the last car of its
#: lane in the box moves up as part of its batch (``PassOrder.platoon``).
PLATOON_REACH = 15.0
#: An earlier car that clears the crossing within this time (s) at its speed now
#: is passed behind by slowing; one that needs longer only keeps the ego able to
#: stop before its band.
PLAN_AHEAD = 4.0


@dataclass(frozen=True)
class PassOrder:
    """The order of passage's settings. Defaults: the recommended driver's
    (``braid``); what each setting was measured to prevent is in EXPERIMENTS.md.

    order_gap: s between the earlier car's rear leaving its band and the
        ego's front reaching its own (a post-encroachment time; 0.5 s at the
        paper's speeds is 4-5 m).
    commit_decel: m/s^2; a car that could stop before its band only braking
        harder than this is committed and goes first, whatever the order: a
        car does not pull out in front of one that would have to brake hard,
        and SUMO's drivers in mixed traffic keep their right of way (inf: only
        a car already in its band is committed).
    box_clear: a car also waits before the box entry while an earlier car
        whose path meets its own is in the box and has not cleared the
        crossing (off: ``enter_clear`` already times its entry after that car
        has cleared, and a wait at the entry makes the next car start from a
        crawl).
    enter_clear: a car before the box reaches its entry no sooner than an
        earlier car whose path meets its own has cleared the crossing (at that
        car's speed now): it never stands in the box waiting for a car that
        stopped on its path (SUMO's drivers stop in the box where the order
        would not).
    box_standing: a car does not count itself committed against one standing
        in the box (that car is an obstacle the following cap stops it for
        anyway; counted, the two could lock the box).
    until_revealed: an earlier car that only *may* be on a path that meets the
        ego's (its path unrevealed, and not every path from its lane meets the
        ego's) is not passed behind at once: the ego keeps only able to stop
        before its band (its entry with ``enter_clear``) until that car reveals
        its path by entering the box, and passes behind it only if the
        revealed path meets its own (slowing for every path it might take
        costs time for paths it is not on).
    hard_decel: m/s^2; when both cars of a pair are committed (at
        ``commit_decel``), the one that could not stop before its band (driving
        one step at its speed, then braking at this rate, the following cap's)
        goes first, if the other could; otherwise (both or neither) the order
        (inf: the order alone). Without it two committed cars could each stop
        with its front on the other's path, and stand there for good.
    """

    order_gap: float = 0.5
    commit_decel: float = 3.0
    box_clear: bool = False
    enter_clear: bool = True
    box_standing: bool = True
    until_revealed: bool = True
    hard_decel: float = FOLLOW_DECEL
    #: s of the order's time key per s a car has stood at the head of its
    #: lane's queue beyond ``wait_after`` (0: off). Without it a car standing
    #: at its line kept yielding to a regular cross stream at 13 m/s: each car
    #: of it that slowed for the standing one came within a second of the entry
    #: and so went first (an approach starved, uniform arrivals at 700 veh/h
    #: per approach)
    wait_weight: float = 1.0
    #: s a head of queue stands before its waiting counts: the longest a
    #: stream keeps going while a cross car waits (with ``platoon``, the length
    #: of a batch; counted from the first second, streams alternated car by
    #: car, each from a standstill: 1,584 of 2,800 veh/h served)
    wait_after: float = 20.0
    #: s; the head of a lane's queue moving up within PLATOON_REACH m behind the
    #: last car of its lane in the box comes at most this long after that car in
    #: the order: a queue discharges as a batch (inf: off, the default). At 2 s
    #: (braid-3) it served no more on the through layouts (through_1000_uniform:
    #: 3,989 veh/h with it, 3,996 without) and tripled the delay of turning
    #: traffic (turning_600: 18.2 s, 6.4 s without): a turning queue's batch
    #: kept crossing streams waiting (EXPERIMENTS.md, braid-4)
    platoon: float = math.inf
    #: a head of queue that people hold before the box leaves the order while
    #: they do (see the module). Off, a car kept at its zebra held every
    #: crossing stream at the box entry (zebra_400, 3 seeds: 420 veh/h served
    #: and 205.5 s control delay off, 664 veh/h and 138.4 s on; EXPERIMENTS.md,
    #: braid-7)
    people_held: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.order_gap) and self.order_gap >= 0.0):
            raise ValueError("PassOrder: order_gap must be a finite number of s >= 0")
        if not (math.isfinite(self.wait_weight) and self.wait_weight >= 0.0):
            raise ValueError("PassOrder: wait_weight must be a finite number >= 0")
        if not (math.isfinite(self.wait_after) and self.wait_after >= 0.0):
            raise ValueError("PassOrder: wait_after must be a finite number of s >= 0")
        if not self.platoon >= 0.0:
            raise ValueError("PassOrder: platoon must be a number of s >= 0 (inf: off)")
        if not self.commit_decel > 0.0:
            raise ValueError("PassOrder: commit_decel must be > 0 m/s^2 (inf: off)")
        if not self.hard_decel >= self.commit_decel:
            raise ValueError(
                "PassOrder: hard_decel must be >= commit_decel m/s^2 (inf: off), got "
                f"{self.hard_decel!r}"
            )

    def build(self, config: BraidConfig) -> _PassOrderFilter:
        return _PassOrderFilter(self, config.vehicle_length)


class OrderKeys:
    """Every car's place in the order of one scene (computed once per step and
    shared by every ego): ``rank[j]`` (0: in the box; 1 + place in its lane's
    queue before it), ``time[j]`` (s, see the module; with ``params``, its
    waiting and its batch count, see :class:`PassOrder`), ``cands[j]`` (the
    movements car j can be on; empty: no path through this junction)."""

    def __init__(
        self, scene: Scene, params: PassOrder | None = None, length: float | None = None
    ) -> None:
        n = len(scene.ids)
        known = scene.known_movement
        # lists of floats, not arrays: every ego's filter reads them car by car
        # (an element of a list costs a tenth of an array's; the same values)
        self.s: list[float] = scene.s.tolist()
        self.speed: list[float] = scene.speed.tolist()
        self.in_box: list[bool] = (scene.zone >= EXECUTION).tolist()
        self.rank: list[int] = [0] * n
        self.time: list[float] = [math.inf] * n
        self.cands: list[list[int]] = []
        #: how many of ``cands[j]`` (the first ones) are not U-turns guessed for
        #: a car that has not revealed its path (see ``_PassOrderFilter``)
        self.likely: list[int] = []
        lanes: dict[str, list[tuple[float, int]]] = {}
        # per approach lane, the last of its cars to enter the box: (m before its entry, j)
        box_last: dict[str, tuple[float, int]] = {}
        for j in range(n):
            m = int(known[j])
            likely = 1
            if m >= 0:
                c = [m]
            elif scene.approach[j]:
                # U-turns too: one nobody expected merged into a car's exit
                # while that car took the merge (SUMO's bs3d network)
                c = movements_from(scene.movements, scene.approach[j], turnarounds=True)
                turns = [i for i in c if getattr(scene.movements[i], "turnaround", False)]
                likely = len(c) - len(turns) or len(c)
            else:
                c = []
                likely = 0
            self.cands.append(c)
            self.likely.append(likely)
            s = self.s[j]
            if not c or not math.isfinite(s):
                continue
            d = scene.movements[c[0]].entry_s - s
            self.time[j] = d / max(self.speed[j], ORDER_CRAWL)
            if not self.in_box[j]:
                lanes.setdefault(scene.approach[j], []).append((-s, j))
            elif scene.approach[j] and d > box_last.get(scene.approach[j], (-math.inf, 0))[0]:
                box_last[scene.approach[j]] = (d, j)
        heads = []
        for lane, queue in lanes.items():
            queue.sort()
            for place, (_, j) in enumerate(queue):
                self.rank[j] = 1 + place
            heads.append((lane, queue[0][1], -queue[0][0]))
        if params is not None:
            self._batch_and_wait(scene, params, heads, box_last)
            if params.people_held and length is not None:
                self._people_hold(scene, [h for _, h, _ in heads], length)
        self.ids = scene.ids
        self._arrays: tuple | None = None

    @property
    def arrays(self) -> tuple:
        """These keys as the compiled filter's arrays (made once per step)."""
        if self._arrays is None:
            self._arrays = pass_order_kernel.key_arrays(self)
        return self._arrays

    def _batch_and_wait(
        self, scene: Scene, params: PassOrder, heads: list, box_last: dict
    ) -> None:
        """Each head of queue (``heads``: lane, car, its s): moving up right
        behind the last car of its lane in the box, it comes at most
        ``platoon`` s after it (its batch); standing longer than ``wait_after``,
        it comes ``wait_weight`` s earlier per s beyond."""
        waited = scene.waited
        for lane, h, s_h in heads:
            if not math.isfinite(self.time[h]):
                continue
            last = box_last.get(lane)
            if last is not None and self.speed[h] >= STANDING_SPEED:
                d_last, k = last
                d_h = scene.movements[self.cands[h][0]].entry_s - s_h
                if d_h - d_last < PLATOON_REACH:
                    self.time[h] = min(self.time[h], self.time[k] + params.platoon)
            if waited is not None and params.wait_weight:
                over = float(waited[h]) - params.wait_after
                if over > 0.0:
                    self.time[h] -= params.wait_weight * over

    def _people_hold(self, scene: Scene, heads: list[int], length: float) -> None:
        """Heads of queue standing where people hold them on every path they
        may take leave the order (an infinite time key) while they do."""
        people = scene.people
        if people is None or not len(people.position):
            return
        for h in heads:
            if self.speed[h] >= STANDING_SPEED or not math.isfinite(self.time[h]):
                continue
            paths = [scene.movements[m] for m in self.cands[h]]
            if all(held_by_people(self.s[h], p, people, length, scene.step_length) for p in paths):
                self.time[h] = math.inf

    def earlier(self, j: int, k: int) -> bool:
        """Whether car j comes before car k in the order."""
        rj, rk = self.rank[j], self.rank[k]
        if rj != rk:
            return rj < rk
        tj, tk = self.time[j], self.time[k]
        if abs(tj - tk) < ORDER_TIE:
            return self.ids[j] < self.ids[k]
        return tj < tk


def order_keys(
    scene: Scene, params: PassOrder | None = None, length: float | None = None
) -> OrderKeys:
    """The :class:`OrderKeys` of ``scene`` (under ``params``' waiting, batches
    and people, cars ``length`` m long), computed once per step."""
    return step_work(scene).memo(
        ("pass order", params, length), lambda: OrderKeys(scene, params, length)
    )


class _PassOrderFilter:
    def __init__(self, params: PassOrder, length: float) -> None:
        self.gap = params.order_gap
        self.commit_decel = params.commit_decel
        self.box_clear = params.box_clear
        self.enter_clear = params.enter_clear
        self.box_standing = params.box_standing
        self.until_revealed = params.until_revealed
        self.hard = params.hard_decel
        self.params = params
        # a yielding car brakes no harder than commitment allows, or it would look
        # committed (to others and to itself) while it still means to stop: a
        # SUMO driver then took the crossing it was yielding (mixed traffic, 600 veh/h)
        self.brake = min(FOLLOW_DECEL, params.commit_decel)
        self.length = length
        # the same settings for the compiled loop (pass_order_kernel.order_cap)
        self.settings = (
            float(self.gap),
            float(self.commit_decel),
            bool(self.box_clear),
            bool(self.enter_clear),
            bool(self.box_standing),
            bool(self.until_revealed),
            float(self.hard),
            float(self.brake),
            float(length),
            ORDER_TIE,
            PLAN_AHEAD,
        )

    def __call__(self, obs: Observation, u: float, last: Decision | None) -> float:
        k = obs.ego
        mine = obs.movements[obs.own_movement]
        keys = order_keys(obs.scene, self.params, self.length)
        s_me = keys.s[k]
        if not math.isfinite(s_me) or s_me >= mine.exit_s:
            return u
        cr = crossings(obs.movements)
        own = mine.index
        if kernel.compiled():
            ego = (k, own, float(mine.entry_s), float(mine.exit_s), float(u), obs.step_length)
            bands = (cr.enter, cr.leave)
            return pass_order_kernel.order_cap(keys.arrays, bands, ego, self.settings)
        enter_mine, enter, leave = cr.enter_rows[own], cr.enter_rows, cr.leave_rows
        in_box = keys.in_box[k]
        cap = u
        for j in range(obs.n):
            if j == k or not keys.cands[j] or not math.isfinite(keys.time[j]):
                continue
            s_j = keys.s[j]
            cands, likely = keys.cands[j], keys.likely[j]
            meets = []
            common = 0
            for i, m in enumerate(cands):
                mine_in = enter_mine[m]
                if not math.isfinite(mine_in) or s_me >= mine_in:
                    continue  # no crossing, or the ego is in its band: it goes on
                theirs_in, theirs_out = enter[m][own], leave[m][own]
                if s_j - self.length > theirs_out:
                    continue  # j's rear has left the crossing
                meets.append((mine_in, theirs_in, theirs_out, i < likely))
                common += i < likely
            # every path j can still take meets the ego's (one, once revealed); a
            # guessed U-turn never makes j's other paths less certain
            for mine_in, theirs_in, theirs_out, usual in meets:
                certain = common == likely if usual else len(meets) == len(cands)
                d_j = theirs_in - s_j
                if d_j > 0 and not self._after(obs, j, keys, d_j, mine_in - s_me):
                    continue  # the ego goes first
                dist = (mine_in - s_me, theirs_out - s_j)
                cap = min(cap, self._behind(obs, keys, j, dist, in_box, certain))
        return cap

    def _after(self, obs: Observation, j: int, keys: OrderKeys, d_j: float, d_me: float) -> bool:
        """Whether the ego passes after car j, neither in its band yet (``d_j``,
        ``d_me``: m before their bands): the one of the two that can no longer
        stop before its band at ``commit_decel`` goes first (with
        ``box_standing`` the ego's own commitment does not count against a car
        j standing in the box); otherwise (both or neither) the order."""
        v_j = keys.speed[j]
        j_committed = self._committed(v_j, d_j)
        # the ego's own commitment does not count against a car standing in the
        # box: that car is an obstacle the following cap stops the ego for anyway
        # (counted, a car entered over one standing in the box, was stopped a metre
        # in, and the two locked it with their fronts on each other's paths: 900
        # veh/h, hold_near 0); our cars can stop at once, SUMO's committed cars
        # are still yielded to
        standing_in_box = self.box_standing and v_j < STANDING_SPEED and keys.in_box[j]
        v_me = keys.speed[obs.ego]
        me_committed = not standing_in_box and self._committed(v_me, d_me)
        if j_committed != me_committed:
            return j_committed
        if j_committed and math.isfinite(self.hard):
            # both committed: the one that could not stop even braking hard goes
            # first, or the other, yielding, stops inside its band on its path
            dt = obs.step_length
            j_hard = self._cannot_stop(v_j, d_j, dt)
            if j_hard != self._cannot_stop(v_me, d_me, dt):
                return j_hard
        return keys.earlier(j, obs.ego)

    def _committed(self, v: float, d: float) -> bool:
        # a car that stands is never committed: it has stopped (counting cars that
        # stood within STOP_MARGIN of their bands as committed locked four first
        # cars at their lines, each yielding to the next)
        b = self.commit_decel
        return math.isfinite(b) and v >= STANDING_SPEED and v * v > 2.0 * b * (d - STOP_MARGIN)

    def _cannot_stop(self, v: float, d: float, dt: float) -> bool:
        # before the band itself, not STOP_MARGIN before it, and after one step at
        # v (the command acts from the next step): with the margin a car creeping
        # 1.3 m before its band at 1.6 m/s counted as unable to stop, and a car
        # arriving at 8 m/s 3 m before its own was told to yield to it (and ended
        # in its band: the lock again, mixed traffic at 600 veh/h per approach)
        return v >= STANDING_SPEED and v * dt + v * v / (2.0 * self.hard) > d

    def _behind(
        self,
        obs: Observation,
        keys: OrderKeys,
        j: int,
        dist: tuple[float, float],
        in_box: bool,
        certain: bool = True,
    ) -> float:
        """The ego's highest speed (m/s) to reach its band (``dist[0]`` m ahead)
        after car j, ``dist[1]`` m from its band's end with its front, has
        cleared it: at j's speed now plus the gap. If j stands (it has not
        started) the ego stops before the box entry (before its band once in
        the box); if j would clear only after PLAN_AHEAD s, the ego keeps the
        speed from which it can still stop before its band, and plans to pass
        behind once j is nearer (a car far away and slow says little about
        when it will have passed). With ``enter_clear`` (before the box) the
        same holds for the entry instead of the band, and the ego reaches its
        entry no sooner than j has cleared. ``certain``: every path j can still
        take meets the ego's; if not, with ``until_revealed`` the ego may keep
        the higher speed from which it can still stop."""
        d_me, d_clear = dist
        v_j = keys.speed[j]
        s_me = keys.s[obs.ego]
        d_entry = obs.movements[obs.own_movement].entry_s - s_me
        if v_j < STANDING_SPEED or (self.box_clear and not in_box and keys.in_box[j]):
            stop = (d_me if in_box else d_entry) - STOP_MARGIN
            return math.sqrt(2.0 * self.brake * max(stop, 0.0))
        if d_me <= STOP_MARGIN:
            return 0.0
        # before the box with enter_clear the ego waits before the entry, not
        # before its band
        d_stop = d_me
        if self.enter_clear and not in_box:
            d_stop = min(d_me, d_entry)
            if d_stop <= STOP_MARGIN:
                return 0.0
        t_clear = (d_clear + self.length) / v_j
        stoppable = math.sqrt(2.0 * self.brake * (d_stop - STOP_MARGIN))
        if t_clear > PLAN_AHEAD:
            return stoppable
        cap = d_me / (t_clear + self.gap)
        if d_stop < d_me:
            cap = min(cap, (d_stop - STOP_MARGIN) / t_clear)
        if self.until_revealed and not certain:
            # j may not meet the ego at all: the higher of passing behind it and
            # staying able to stop until it reveals its path
            return max(cap, stoppable)
        return cap
