"""From a floor to a `pursuit-plan/1` Plan, with the structures behind it for debugging."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from missions.geodesy import GeoOrigin
from planner.errors import PlannerError
from planner.floorplan import Floor
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.single_drone import SingleDronePlan, plan_single_drone
from planner.surveillance import Budget


@dataclass(frozen=True)
class PlanOptions:
    drones: int = 1
    start: tuple[float, float] | None = None
    clearance_m: float = 0.3
    speed_m_s: float = 1.0
    altitude_m: float = 1.5
    time_limit_s: float = 60.0
    origin: GeoOrigin | None = None


@dataclass(frozen=True)
class PlanOutcome:
    plan: Plan
    route: SingleDronePlan
    planning_time_s: float
    debug: dict = field(default_factory=dict)


def make_plan(floor: Floor, options: PlanOptions, *, clock: Callable[[], float] = time.perf_counter) -> PlanOutcome:
    """Plan a search of `floor`; raises NoPlanError / PlanningTimeout (see planner.errors)."""
    if options.drones != 1:
        raise PlannerError(f"--drones {options.drones}: only single-drone planning is available so far")
    t0 = clock()
    route = plan_single_drone(
        floor,
        clearance_m=options.clearance_m,
        start=options.start,
        budget=Budget(clock, t0 + options.time_limit_s),
    )
    elapsed = clock() - t0
    origin = options.origin or floor.origin
    plan = Plan(
        environment=floor,
        drones=(DronePlan("d1", tuple(Waypoint(x, y) for x, y in route.waypoints)),),
        origin=origin,
        clearance_m=options.clearance_m,
        speed_m_s=options.speed_m_s,
        altitude_m=options.altitude_m,
        stats={
            "drones": 1,
            "path_length_m": round(route.length_m, 3),
            "makespan_s": round(route.length_m / options.speed_m_s, 3),
            "planning_time_s": round(elapsed, 3),
            "verified": None,
        },
    )
    return PlanOutcome(plan, route, elapsed, debug_info(route))


def debug_info(route: SingleDronePlan) -> dict:
    """CP, G_v and the G_s search, as plain JSON."""
    gv = route.gv
    return {
        "critical_points": [
            {"id": i, "x": round(p.x, 4), "y": round(p.y, 4), "kind": p.kind.value, "vertex": p.vertex}
            for i, p in enumerate(route.critical_points)
        ],
        "visibility_graph": {
            "nodes": gv.number_of_nodes(),
            "edges": [[i, j, round(d["weight"], 4)] for i, j, d in gv.edges(data=True)],
        },
        "surveillance_graph": {
            "states_expanded": route.result.states_expanded,
            "move_maps_computed": route.result.relations_computed,
            "route": list(route.result.path),
            "length_m": round(route.length_m, 4),
        },
    }
