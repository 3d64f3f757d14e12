"""Plans fitted to an endurance: every flight lasts at most endurance - reserve seconds.

    plan = fit_endurance(plan, Endurance(600.0, RESERVE_S), flyable, pad=(1.0, 1.0))

Flight times are the plan's nominal timing (`planner.verifier.schedule`): a drone flies from
its take-off (t = 0, a spare's `takeoff_s`) until it lands, which a drone that is never
relieved does at the end of the search (the last arrival or landing of the team). A drone whose
flight outlasts its budget B is relieved make-before-break at the moment D = take-off + B:
- where it is at D: the waypoint it holds then (a guard's post, or a waypoint where it waits),
  or, flying a leg, a waypoint put on that leg where it is at D (holding still on a leg keeps
  what it sees, so the information state stays as the plan has it);
- a fresh drone, a spare, takes off from the spares' pad at D minus its transit and flies a
  flyable route (`planner.floors.transit`) to that point, arriving at D;
- the old drone's last waypoint becomes the hand-over point, waiting for the relief's arrival;
  then it lands there (`DronePlan.lands`);
- the relief waits at the hand-over point for what the old drone waited for there and for the
  old drone's own arrival, then flies the rest of the old route; every wait for a later
  waypoint of the old drone now waits for the relief's.
The relief arrives no later than the old drone would have left, so every other event keeps its
nominal time and the search ends when it did. Robust plans hold their views from anywhere
within the position error of a point, so the relief at the same point sees what the old drone
saw; the verifier checks it anyway (`planner.verifier.swaps`). The relief's own flight is
split again when it outlasts B. `EnduranceError` in one line when B cannot fit even a transit.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

from shapely.geometry import Point

from planner.errors import EnduranceError, FloorPlanError
from planner.floors.transit import TransitGraph, route_length_m
from planner.plan_file import DronePlan, Endurance, Plan, Relief, ReliefKind, WaitFor, Waypoint
from planner.verifier.schedule import Timing, event_times

# Kept back from each battery by default: a relief late by its take-off and climb (about 10 s),
# the missions' dwell at each waypoint (1 s, which nominal timing leaves out), a landing, and
# the voltage sag of a worn battery, with a margin.
RESERVE_S = 60.0
SPARE_PREFIX = "s"
MAX_SPARES = 500
SAME_M = 0.05  # a hand-over point this near a waypoint is that waypoint
NOMINAL = Timing("nominal")
TOLERANCE_S = 1e-6


def fit_endurance(plan: Plan, endurance: Endurance, flyable, *, pad: tuple[float, float] | None = None) -> Plan:
    """`plan` with every flight within `endurance.budget_s`, relieved by spares taking off
    from `pad` (default: the first drone's waypoint 0) and flying through `flyable` (where a
    drone's centre may be at the plan's nominal clearance)."""
    budget_s = endurance.budget_s
    if not budget_s > 0:
        raise EnduranceError(
            f"endurance {endurance.endurance_s:g} s leaves no flight after a {endurance.reserve_s:g} s reserve"
        )
    first = plan.drones[0].waypoints[0]
    pad = pad or (first.x, first.y)
    if not flyable.buffer(SAME_M).covers(Point(pad)):
        raise FloorPlanError(f"the spares' pad ({pad[0]:.2f}, {pad[1]:.2f}) is outside the flyable space")
    router = TransitGraph(flyable)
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
        plan = _relieve(plan, drone, at_s, relief, pad, router, endurance)
    return _with_stats(replace(plan, endurance=endurance), budget_s)


def flights_s(plan: Plan) -> dict[str, tuple[float, float]]:
    """Each drone's (take-off, landing) under the nominal timing: a drone that does not land
    before lands at the end of the search."""
    arrive, leave = event_times(plan, NOMINAL)
    ends = {d.id: leave[(d.id, len(d.waypoints) - 1)] for d in plan.drones}
    end_s = max(ends.values())
    return {d.id: (d.takeoff_s, ends[d.id] if d.lands else end_s) for d in plan.drones}


def _first_over(plan: Plan, budget_s: float) -> tuple[str, float] | None:
    """The first drone whose flight outlasts `budget_s`, and when it must be relieved."""
    for drone, (up, down) in flights_s(plan).items():
        if down - up > budget_s + TOLERANCE_S:
            return drone, up + budget_s
    return None


def _relieve(
    plan: Plan,
    drone: str,
    at_s: float,
    relief: str,
    pad: tuple[float, float],
    router: TransitGraph,
    endurance: Endurance,
) -> Plan:
    """`plan` with `relief` taking over from `drone` where it is at `at_s`."""
    plan, k = _hand_over_point(plan, drone, at_s)
    old = plan.drone(drone)
    here = old.waypoints[k]
    corners = router.route(pad, (here.x, here.y))
    transit_s = route_length_m(pad, corners, (here.x, here.y)) / plan.speed_m_s
    if transit_s >= endurance.budget_s:
        raise EnduranceError(
            f"endurance {endurance.endurance_s:g} s - reserve {endurance.reserve_s:g} s cannot fit the "
            f"{transit_s:.0f} s transit from the spares' pad ({pad[0]:.2f}, {pad[1]:.2f}) to {drone}'s hand-over "
            f"at ({here.x:.2f}, {here.y:.2f})"
        )
    j = 1 + len(corners)
    rest = old.waypoints[k:]
    new = DronePlan(
        relief,
        (
            Waypoint(*pad),
            *(Waypoint(x, y) for x, y in corners),
            Waypoint(here.x, here.y, (*here.wait_for, WaitFor(drone, k))),
            *rest[1:],
        ),
        takeoff_s=float(at_s - transit_s),
        lands=old.lands,
    )
    cut = replace(old, waypoints=(*old.waypoints[:k], Waypoint(here.x, here.y, (WaitFor(relief, j),))), lands=True)

    def moved(c: WaitFor) -> WaitFor:
        return WaitFor(relief, j + c.waypoint - k) if c.drone == drone and c.waypoint > k else c

    drones = tuple(
        cut
        if d.id == drone
        else replace(d, waypoints=tuple(replace(w, wait_for=tuple(moved(c) for c in w.wait_for)) for w in d.waypoints))
        for d in plan.drones
    )
    kind = ReliefKind.GUARD if k == len(old.waypoints) - 1 else ReliefKind.LEG
    record = Relief(relief, drone, k, j, kind, new.takeoff_s, float(at_s))
    return replace(plan, drones=(*drones, new), reliefs=(*plan.reliefs, record))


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
