"""Plans fitted to an endurance: every flight lasts at most endurance - reserve seconds.

    plan = fit_endurance(plan, Endurance(600.0, RESERVE_S), flyable, pad=(1.0, 1.0), separation_m=1.1)

Flight times are the plan's nominal timing (`planner.verifier.schedule`): a drone flies from
its take-off (t = 0, a spare's `takeoff_s`) until it lands, which a drone that is never
relieved does at the end of the search (the last arrival or landing of the team, but for a
guard's relief taking its post) or once at its own last waypoint. A drone whose flight
outlasts its budget B is relieved make-before-break, never nearer a teammate than the
separation s (centre to centre, airborne; default `planner.starts.min_gap`, 2 x clearance +
0.5 m, the gap team starts keep: two drones' disks 0.5 m apart; nominal, so the position
error is not in it), at D = take-off + B - r / speed, r = s (or 1.3 s), so that it still has
the flight out of the way left:
- the post P is where it is at D: the waypoint it holds then (a guard's post, or a waypoint
  where it waits), or, flying a leg, a waypoint put on that leg where it is at D (holding
  still on a leg keeps what it sees);
- a fresh drone, a spare, waiting on the ground at its own spot near the spares' pad (spots s
  apart and s from the team's starts: `planner.starts.spots_near`), takes off and flies a
  flyable route (`planner.floors.transit`) to a stand-off point A, r from P, arriving at D (or
  earlier, in steps of r / speed, when taking off at D minus its transit would bring it
  within s of a drone on its way: it then waits at A);
- the old drone holds P until the relief is at A, then flies r away from A to its landing
  point X (opposite A, or at least a right angle from it round P: never nearer A), and lands;
- the relief leaves A only once the old drone reached X, takes P (waiting there for what the
  old drone waited for at P), and flies the rest of the old route; every wait for a later
  waypoint of the old drone now waits for the relief's.
A and X are tried in DIRECTIONS directions round P, at r = s then 1.3 s (clear of an
approach slanted to A), and at HANDOVERS hand-over times D, D - r / speed, ..., where the legs
from P are flyable, until the relief's whole track keeps s from every other airborne drone,
the old drone among them, and so does the old drone's flight to X
(`planner.verifier.separation`, nominal timing); the best A first: the most of what is
robustly seen from P also seen from A (`planner.verifier.robust_views`).
Soundness. With s above twice the position error M no hand-over keeps a drone within M of P
throughout: for 2 s / speed (the old drone's exit, the relief's step onto P) P is held from
A, and then from the relief on its way to P, whose views need not hold all P holds. That
the cleared part stays clear then is not argued but checked: the verifier follows the
information state over the fitted plan's tracks and rejects a hand-over whose gap opens a
hole (and checks every swap's order, `planner.verifier.swaps`); `fleet plan` refuses a plan
it does not verify. Outside the swaps the plan is the old one: a leg relief's route is
delayed by the swap (2 s / speed) where the old drone did not hold P that long, as a slower
leg would be, and every wait still orders what it ordered. The relief's own flight is split
again when it outlasts B. Live timing is not nominal (dwells, accelerations): that spares
keep s when a teammate runs late is not planned for (no live separation waits yet).
`EnduranceError` in one line when B cannot fit a transit and a swap, when no stand-off
keeps the separation, or when the spares find no room at the pad.

Live reliefs (`StandOffs`): a guard whose battery runs low in flight gets a relief that was
not planned; the same stand-off choice (the most of the post's robust view first, with a
landing point out of the way) and a flyable route from where the spare stands.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from planner.errors import EnduranceError, FloorPlanError, NoPlanError
from planner.floors.transit import TransitGraph, route_length_m
from planner.plan_file import DronePlan, Endurance, Plan, Relief, ReliefKind, WaitFor, Waypoint
from planner.starts import min_gap, spots_near
from planner.verifier.checker import Space, space_of
from planner.verifier.robust_views import Sight, robust_block
from planner.verifier.schedule import Timing, event_times, plan_tracks
from planner.verifier.separation import closest_approach
from planner.verifier.tracks import Track

# Kept back from each battery by default: a relief late by its take-off and climb (about 10 s),
# the missions' dwell at each waypoint (1 s, which nominal timing leaves out), a landing, and
# the voltage sag of a worn battery, with a margin.
RESERVE_S = 60.0
SPARE_PREFIX = "s"
MAX_SPARES = 500
SAME_M = 0.05  # a hand-over point this near a waypoint is that waypoint
NOMINAL = Timing("nominal")
TOLERANCE_S = 1e-6
TOLERANCE_M = 1e-6
DIRECTIONS = 16  # stand-offs tried round a post
RADII = (1.0, 1.3)  # stand-offs tried this many separations from the post (farther: clear of a slanted approach)
HANDOVERS = 4  # hand-over times tried, each s / speed before the one before
EARLIER = 6  # take-offs tried per stand-off, each s / speed before the one before
LANDINGS = 3  # landing points tried per stand-off


@dataclass(frozen=True)
class _Setting:
    """What every relief is fitted with."""

    endurance: Endurance
    separation_m: float
    flyable: BaseGeometry
    router: TransitGraph
    space: Space
    sight: Sight


def fit_endurance(
    plan: Plan,
    endurance: Endurance,
    flyable,
    *,
    pad: tuple[float, float] | None = None,
    separation_m: float | None = None,
) -> Plan:
    """`plan` with every flight within `endurance.budget_s`, relieved by spares waiting on the
    ground at spots round `pad` (default: the first drone's waypoint 0; `planner.starts.spots_near`,
    `separation_m` from each other and from the team's starts) and flying through `flyable`
    (where a drone's centre may be at the plan's nominal clearance), airborne drones
    `separation_m` apart in swaps and transits (default: the plan's, else `min_gap` of its
    clearance)."""
    budget_s = endurance.budget_s
    if separation_m is not None and not separation_m >= 2 * plan.clearance_m:
        raise EnduranceError(
            f"a separation of {separation_m:g} m is less than two clearances ({2 * plan.clearance_m:g} m): "
            "two drones' disks would overlap"
        )
    if not budget_s > 0:
        raise EnduranceError(
            f"endurance {endurance.endurance_s:g} s leaves no flight after a {endurance.reserve_s:g} s reserve"
        )
    first = plan.drones[0].waypoints[0]
    pad = pad or (first.x, first.y)
    if not flyable.buffer(SAME_M).covers(Point(pad)):
        raise FloorPlanError(f"the spares' pad ({pad[0]:.2f}, {pad[1]:.2f}) is outside the flyable space")
    separation_m = separation_m if separation_m is not None else plan.separation_m
    setting = _Setting(
        endurance,
        min_gap(plan.clearance_m) if separation_m is None else separation_m,
        flyable,
        TransitGraph(flyable),
        space_of(plan.environment, None),
        Sight(plan.sensor_range_m, plan.position_error_m),
    )
    spots = spots_near(pad, [(d.waypoints[0].x, d.waypoints[0].y) for d in plan.drones], flyable, setting.separation_m)
    spares = (f"{SPARE_PREFIX}{i}" for i in itertools.count(1))
    taken = {d.id for d in plan.drones}
    while True:
        over = _first_over(plan, budget_s)
        if over is None:
            break
        if len(plan.reliefs) >= MAX_SPARES:
            last = plan.reliefs[-1]
            raise EnduranceError(
                f"endurance {endurance.endurance_s:g} s - reserve {endurance.reserve_s:g} s needs more than "
                f"{MAX_SPARES} spares: the last one spent {last.handover_s - last.takeoff_s:.1f} s of its "
                f"{budget_s:g} s on the transit to {last.relieved}"
            )
        drone, at_s = over
        relief = next(s for s in spares if s not in taken)
        taken.add(relief)
        if len(spots) <= len(plan.reliefs):
            raise EnduranceError(
                f"no room for {len(plan.reliefs) + 1} spares {setting.separation_m:g} m apart on the ground near "
                f"the spares' pad ({pad[0]:.2f}, {pad[1]:.2f})"
            )
        plan = _relieve(plan, drone, at_s, relief, spots[len(plan.reliefs)], setting)
    return _with_stats(replace(plan, endurance=endurance, separation_m=setting.separation_m), budget_s)


def flights_s(plan: Plan) -> dict[str, tuple[float, float]]:
    """Each drone's (take-off, landing) under the nominal timing: a drone that does not land
    before lands at the end of the search (the last arrival or landing of the team, but for a
    guard's relief taking its post: holding it is no search event), or once at its post."""
    arrive, leave = event_times(plan, NOMINAL)
    ends = {d.id: leave[(d.id, len(d.waypoints) - 1)] for d in plan.drones}
    guards = {r.relief for r in plan.reliefs if r.kind is ReliefKind.GUARD}
    end_s = max(t for d, t in ends.items() if d not in guards)
    return {d.id: (d.takeoff_s, ends[d.id] if d.lands else max(end_s, ends[d.id])) for d in plan.drones}


def _first_over(plan: Plan, budget_s: float) -> tuple[str, float] | None:
    """The first drone whose flight outlasts `budget_s`, and when it must be relieved."""
    for drone, (up, down) in flights_s(plan).items():
        if down - up > budget_s + TOLERANCE_S:
            return drone, up + budget_s
    return None


def _relieve(plan: Plan, drone: str, over_s: float, relief: str, spot: tuple[float, float], setting: _Setting) -> Plan:
    """`plan` with `relief`, on the ground at `spot` until it takes off, taking over from
    `drone`, whose budget runs out at `over_s`: the latest hand-over first, then earlier ones
    (each s / speed before)."""
    sep_m, budget_s = setting.separation_m, setting.endurance.budget_s
    if over_s - sep_m / plan.speed_m_s <= plan.drone(drone).takeoff_s:
        raise EnduranceError(f"{_budget(setting)} cannot fit {drone}'s {sep_m:g} m flight out of a swap")
    shortest_s, at, posted = math.inf, "", False
    for radius_m, sooner in itertools.product((sep_m * f for f in RADII), range(HANDOVERS)):
        exit_s = radius_m / plan.speed_m_s
        handover_s = over_s - (1 + sooner) * exit_s
        if handover_s <= plan.drone(drone).takeoff_s:
            continue
        moved, k = _hand_over_point(plan, drone, handover_s)
        here = moved.drone(drone).waypoints[k]
        at = at or f"{drone}'s post ({here.x:.2f}, {here.y:.2f})"
        mine = next((r for r in moved.reliefs if r.relief == drone), None)
        if mine is not None and k < mine.relief_waypoint:
            continue  # before it took its own post
        posted = True
        for stand_off, landings in _stand_offs((here.x, here.y), radius_m, setting):
            corners = setting.router.route(spot, stand_off)
            transit_s = route_length_m(spot, corners, stand_off) / plan.speed_m_s
            shortest_s = min(shortest_s, transit_s)
            for landing, wait in itertools.product(landings, range(EARLIER)):
                takeoff_s = handover_s - transit_s - wait * exit_s
                if takeoff_s < 0 or transit_s + (2 + wait) * exit_s >= budget_s:
                    continue
                swapped = _swap(moved, drone, k, relief, (spot, *corners), stand_off, landing, takeoff_s, transit_s)
                if _apart(swapped, drone, relief, k, sep_m):
                    return swapped
    if not posted:
        raise EnduranceError(f"{_budget(setting)} runs out before {drone} took its post: a longer endurance")
    if math.isinf(shortest_s):
        why = f"no stand-off {sep_m:g} m from {at} and landing point out of its way are flyable"
    elif shortest_s + 2 * sep_m / plan.speed_m_s >= budget_s:
        why = (
            f"{_budget(setting)} cannot fit the {shortest_s:.0f} s transit from the spares' pad "
            f"({spot[0]:.2f}, {spot[1]:.2f}) to {at} and a {2 * sep_m / plan.speed_m_s:.1f} s swap"
        )
    else:
        why = (
            f"no stand-off near {at}, nor take-off from the pad, keeps {sep_m:g} m from every airborne drone: "
            "another --spares-at or a lower --separation"
        )
    raise EnduranceError(why)


def _budget(setting: _Setting) -> str:
    e = setting.endurance
    return f"endurance {e.endurance_s:g} s - reserve {e.reserve_s:g} s"


def _stand_offs(
    post: tuple[float, float], sep_m: float, setting: _Setting
) -> list[tuple[tuple[float, float], list[tuple[float, float]]]]:
    """Stand-offs A, `sep_m` from `post` with a flyable leg to it, the most of what is seen
    from `post` also seen from A first, each with up to LANDINGS landing points X: `sep_m` from
    `post` with a flyable leg there, at least a right angle from A round `post` (so the old
    drone's flight to X never nears A), the farthest from A first."""
    around = []
    for i in range(DIRECTIONS):
        angle = 2 * math.pi * i / DIRECTIONS
        q = (post[0] + sep_m * math.cos(angle), post[1] + sep_m * math.sin(angle))
        if setting.flyable.buffer(TOLERANCE_M).covers(LineString([post, q])):
            around.append(q)
    seen = _seen(post, setting)
    coverage = {a: int((seen & _seen(a, setting)).sum()) for a in around}
    out = []
    for a in sorted(around, key=lambda a: -coverage[a]):
        away = [x for x in around if math.dist(a, x) >= math.sqrt(2) * sep_m - TOLERANCE_M]
        out.append((a, sorted(away, key=lambda x: -math.dist(a, x))[:LANDINGS]))
    return [(a, xs) for a, xs in out if xs]


def _seen(q: tuple[float, float], setting: _Setting) -> np.ndarray:
    """The cells robustly seen from `q` (a mask over the space's raster)."""
    raster = setting.space.raster
    block, _ = robust_block(raster, setting.space.walls, q, setting.sight)
    return raster.cells_mask([block])


def _swap(
    plan: Plan,
    drone: str,
    k: int,
    relief: str,
    transit: tuple[tuple[float, float], ...],
    stand_off: tuple[float, float],
    landing: tuple[float, float],
    takeoff_s: float,
    transit_s: float,
) -> Plan:
    """`plan` with `relief` flying `transit` (its spot, then corners) to `stand_off` and taking
    over `drone`'s waypoint k from there, `drone` landing at `landing`."""
    old = plan.drone(drone)
    here = old.waypoints[k]
    j = len(transit)  # the stand-off; the post is j + 1
    new = DronePlan(
        relief,
        (
            *(Waypoint(x, y) for x, y in transit),
            Waypoint(*stand_off, (WaitFor(drone, k + 1),)),
            Waypoint(here.x, here.y, here.wait_for),
            *old.waypoints[k + 1 :],
        ),
        takeoff_s=float(takeoff_s),
        lands=old.lands,
    )
    cut = replace(
        old,
        waypoints=(*old.waypoints[:k], Waypoint(here.x, here.y, (WaitFor(relief, j),)), Waypoint(*landing)),
        lands=True,
    )

    def moved(c: WaitFor) -> WaitFor:
        return WaitFor(relief, j + 1 + c.waypoint - k) if c.drone == drone and c.waypoint > k else c

    drones = tuple(
        cut
        if d.id == drone
        else replace(d, waypoints=tuple(replace(w, wait_for=tuple(moved(c) for c in w.wait_for)) for w in d.waypoints))
        for d in plan.drones
    )
    kind = ReliefKind.GUARD if k == len(old.waypoints) - 1 else ReliefKind.LEG
    record = Relief(relief, drone, k, j + 1, kind, new.takeoff_s, float(takeoff_s + transit_s), j)
    return replace(plan, drones=(*drones, new), reliefs=(*plan.reliefs, record))


def _apart(plan: Plan, drone: str, relief: str, k: int, sep_m: float) -> bool:
    """Do `relief`'s track, and `drone`'s flight from its post (waypoint k) to its landing,
    keep `sep_m` from every other airborne drone under the nominal timing?"""
    tracks = {t.drone: t for t in plan_tracks(plan, NOMINAL)}
    arrive, leave = event_times(plan, NOMINAL)
    old = plan.drone(drone).waypoints
    left_s, down_s = leave[(drone, k)], arrive[(drone, k + 1)]
    exit_track = Track(drone, (left_s, down_s), ((old[k].x, old[k].y), (old[k + 1].x, old[k + 1].y)), left_s, down_s)
    for mover in (tracks[relief], exit_track):
        for other in tracks.values():
            if other.drone in (drone, relief):
                continue
            near = closest_approach((mover, other))
            if near is not None and near.distance_m < sep_m - TOLERANCE_M:
                return False
    near = closest_approach((tracks[relief], tracks[drone]))
    return near is None or near.distance_m >= sep_m - TOLERANCE_M


def _hand_over_point(plan: Plan, drone: str, at_s: float) -> tuple[Plan, int]:
    """The waypoint `drone` holds at `at_s`, or one put on the leg it flies then (the plan
    with it); with its index."""
    arrive, leave = event_times(plan, NOMINAL)
    d = plan.drone(drone)
    w = d.waypoints
    for k in range(len(w)):
        if arrive[(drone, k)] <= at_s and (k == len(w) - 1 or at_s <= leave[(drone, k)]):
            return plan, k
        if k + 1 < len(w) and leave[(drone, k)] < at_s < arrive[(drone, k + 1)]:
            f = (at_s - leave[(drone, k)]) / (arrive[(drone, k + 1)] - leave[(drone, k)])
            a, b = w[k], w[k + 1]
            if math.dist((a.x, a.y), (b.x, b.y)) * f < SAME_M:
                return plan, k
            point = Waypoint(float(a.x + f * (b.x - a.x)), float(a.y + f * (b.y - a.y)))
            return _insert(plan, drone, k + 1, point), k + 1
    raise AssertionError(f"{drone} is nowhere at {at_s} s")  # at_s lies within its flight


def _insert(plan: Plan, drone: str, k: int, point: Waypoint) -> Plan:
    """`point` as `drone`'s waypoint k; waits for its waypoints from k on shift by one."""

    def shifted(c: WaitFor) -> WaitFor:
        return WaitFor(c.drone, c.waypoint + 1) if c.drone == drone and c.waypoint >= k else c

    drones = []
    for d in plan.drones:
        wps = tuple(replace(w, wait_for=tuple(shifted(c) for c in w.wait_for)) for w in d.waypoints)
        drones.append(replace(d, waypoints=(*wps[:k], point, *wps[k:]) if d.id == drone else wps))
    reliefs = tuple(
        replace(
            r,
            waypoint=r.waypoint + (r.relieved == drone and r.waypoint >= k),
            relief_waypoint=r.relief_waypoint + (r.relief == drone and r.relief_waypoint >= k),
        )
        for r in plan.reliefs
    )
    return replace(plan, drones=tuple(drones), reliefs=reliefs)


def _with_stats(plan: Plan, budget_s: float) -> Plan:
    flights = flights_s(plan)
    longest = max(down - up for up, down in flights.values())
    stats = {
        **plan.stats,
        "drones": len(plan.drones),
        "spares": len(plan.reliefs),
        "path_length_m": round(sum(d.path_length_m for d in plan.drones), 3),
        "longest_flight_s": round(float(longest), 3),
        "flight_budget_s": budget_s,
    }
    return replace(plan, stats=stats)


@dataclass(frozen=True)
class StandOff:
    """A live relief's way to a post: `corners` (the flyable route from the spare, ends left
    out) to `stand_off`, where it waits until the guard has left for `landing`; `transit_m`
    from the spare to the stand-off."""

    post: tuple[float, float]
    stand_off: tuple[float, float]
    landing: tuple[float, float]
    corners: tuple[tuple[float, float], ...]
    transit_m: float


class StandOffs:
    """Stand-offs for live reliefs of `plan`'s posts, through `flyable`, `separation_m` from
    the post (default: the plan's, else `min_gap`); the floor's raster and transit graph are
    built when first asked."""

    def __init__(self, plan: Plan, flyable: BaseGeometry, separation_m: float | None = None):
        self.plan = plan
        self.flyable = flyable
        self.separation_m = separation_m or plan.separation_m or min_gap(plan.clearance_m)
        self._setting: _Setting | None = None

    def _ready(self) -> _Setting:
        if self._setting is None:
            plan = self.plan
            self._setting = _Setting(
                Endurance(math.inf, 0.0),
                self.separation_m,
                self.flyable,
                TransitGraph(self.flyable),
                space_of(plan.environment, None),
                Sight(plan.sensor_range_m, plan.position_error_m),
            )
        return self._setting

    def relief(self, post: tuple[float, float], spare: tuple[float, float]) -> StandOff:
        """The best stand-off round `post` (as a planned relief's: the most of what `post`
        robustly sees also seen from it) that a flyable route joins to `spare`. EnduranceError
        when none is flyable."""
        setting = self._ready()
        for radius_m in (self.separation_m * f for f in RADII):
            for stand_off, landings in _stand_offs(post, radius_m, setting):
                try:
                    corners = setting.router.route(spare, stand_off)
                except NoPlanError:
                    continue
                length_m = route_length_m(spare, corners, stand_off)
                return StandOff(post, stand_off, landings[0], tuple(corners), length_m)
        raise EnduranceError(
            f"no stand-off {self.separation_m:g} m from the post ({post[0]:.2f}, {post[1]:.2f}) with a landing "
            f"point out of its way is flyable from the spare at ({spare[0]:.2f}, {spare[1]:.2f})"
        )
