"""Re-planning after a trouble: a fresh team plan of the whole floor for the drones still able
to fly, each drone given the plan slot it reaches soonest, with a transit route to it.

Pure planning (no I/O, the clock injected): the driver runs it on the real clock outside the
coordinator. Sound and simple: when the team changes, everything counts as contaminated
again (what was cleared may be recontaminated while the team re-stages), and the new plan
clears the floor from scratch, so the worst-case evader is caught whatever happened before.

    planned = plan_floor(floor, max_drones=4, altitude_m=3, speed_m_s=5, clock=time.perf_counter)
    costs = transit_costs(planned, positions)       # (vehicle, slot) -> flyable route, length
    plan, routes = assign(planned, vehicles, costs)  # slots -> vehicles, wait_for renamed
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

from planner.errors import NoPlanError, PlannerError
from planner.floors.floorplan import Floor
from planner.floors.transit import TransitGraph, route_length_m
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint
from planner.planning import PlanOptions, make_team_plan
from planner.points import Point

MAX_EXACT_ASSIGNMENT = 7  # slots assigned by trying every permutation up to this many drones


@dataclass(frozen=True)
class TeamReplan:
    """A fresh plan of the floor (drones named d1..dk) and where its drones may fly."""

    plan: Plan
    flyable: object  # the flyable region (shapely) transit routes stay in
    areas: frozenset[str]  # the critical points' names ("cp0", ...): all contaminated again
    planning_time_s: float

    @property
    def drones_needed(self) -> int:
        return len(self.plan.drones)


def plan_floor(
    floor: Floor,
    *,
    max_drones: int,
    altitude_m: float,
    speed_m_s: float,
    clearance_m: float = 0.3,
    time_limit_s: float = 30.0,
    clock: Callable[[], float] = time.perf_counter,
    sensor_range_m: float | None = None,
    position_error_m: float = 0.0,
) -> TeamReplan | str:
    """The fewest drones the team planner reaches for `floor`, at most `max_drones`, seeing
    within `sensor_range_m` (None: unlimited), robust to `position_error_m` (the first plan's);
    the reason (a string) when there is no such plan."""
    if max_drones < 1:
        return "no drone is left to fly"
    options = PlanOptions(
        drones=max_drones,
        clearance_m=clearance_m,
        speed_m_s=speed_m_s,
        altitude_m=altitude_m,
        time_limit_s=time_limit_s,
        sensor_range_m=sensor_range_m,
        position_error_m=position_error_m,
    )
    try:
        outcome = make_team_plan(floor, options, clock=clock)
    except NoPlanError as exc:
        return str(exc)
    except PlannerError as exc:
        return f"planning failed: {exc}"
    areas = frozenset(f"cp{i}" for i in range(len(outcome.route.critical_points)))
    return TeamReplan(outcome.plan, outcome.route.flyable, areas, outcome.planning_time_s)


def transit_costs(
    replan: TeamReplan, positions: Mapping[str, Point], *, check: Callable[[], None] | None = None
) -> dict[tuple[str, str], tuple[tuple[Point, ...], float]]:
    """(vehicle, slot) -> (transit route, its length in metres) for every vehicle and slot,
    over one `TransitGraph` (`check` as there)."""
    graph = TransitGraph(replan.flyable, check=check)
    out = {}
    for vehicle, pos in positions.items():
        for slot in replan.plan.drones:
            goal = (slot.waypoints[0].x, slot.waypoints[0].y)
            route = graph.route(pos, goal)
            out[(vehicle, slot.id)] = (route, route_length_m(pos, route, goal))
    return out


def assign(
    replan: TeamReplan, vehicles: Sequence[str], costs: Mapping[tuple[str, str], tuple[tuple[Point, ...], float]]
) -> tuple[Plan, dict[str, tuple[Point, ...]]]:
    """The plan flown by `vehicles` (at least as many as slots): each slot given to a vehicle
    so that the longest transit, then the total, is least; drones renamed to their vehicles
    (wait_for too). Returns the plan and each vehicle's transit route."""
    slots = [d.id for d in replan.plan.drones]
    if len(vehicles) < len(slots):
        raise NoPlanError(f"the plan needs {len(slots)} drones, {len(vehicles)} are left")
    vehicles = sorted(vehicles)

    def key(chosen: Sequence[str]) -> tuple[float, float]:
        lengths = [costs[(v, s)][1] for v, s in zip(chosen, slots)]
        return (max(lengths, default=0.0), sum(lengths))

    best: Sequence[str]
    if len(vehicles) <= MAX_EXACT_ASSIGNMENT:
        best = min(itertools.permutations(vehicles, len(slots)), key=key)
    else:  # greedy: each slot in turn to the nearest vehicle left
        left, greedy = list(vehicles), []
        for s in slots:
            v = min(left, key=lambda v: costs[(v, s)][1])
            left.remove(v)
            greedy.append(v)
        best = greedy
    name = dict(zip(slots, best))
    drones = tuple(
        DronePlan(
            name[d.id],
            tuple(
                Waypoint(w.x, w.y, tuple(WaitFor(name[f.drone], f.waypoint) for f in w.wait_for)) for w in d.waypoints
            ),
        )
        for d in replan.plan.drones
    )
    plan = replace(replan.plan, drones=drones)
    return plan, {name[s]: costs[(name[s], s)][0] for s in slots}
