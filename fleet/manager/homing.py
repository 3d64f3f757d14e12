"""`--end home`: each drone's way back to where it took off, through the floor's flyable space."""

from __future__ import annotations

from collections.abc import Callable

from shapely.geometry import Point as ShapelyPoint

from planner.floors.flyable import flyable_space
from planner.floors.transit import TransitGraph
from planner.plan_file import Plan
from planner.points import Point


def homing(plan: Plan) -> Callable[[str, Point, Point], tuple[Point, ...]]:
    """The coordinator's `homing(drone, here, home)`: the points of a shortest flyable route
    from `here` to `home`, home last; a home outside the flyable space (a take-off just outside
    the door) ends the route at the flyable point nearest it, where the drone lands. The
    transit graph is built when first needed. NoPlanError when no flyable route joins them."""
    graphs: list[TransitGraph] = []

    def route(drone: str, here: Point, home: Point) -> tuple[Point, ...]:
        if not graphs:
            graphs.append(TransitGraph(flyable_space(plan.environment, plan.clearance_m).reachable))
        graph = graphs[0]
        corners = graph.route(here, home)
        if graph.flyable.covers(ShapelyPoint(home)):
            return (*corners, home)
        return corners or (here,)

    return route
