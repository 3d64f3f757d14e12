"""The static-guard cover: a drone on each post; it always clears, and bounds the count from above."""

from __future__ import annotations

import math

from planner.cooperation.synchronise import drone_ids
from planner.cooperation.take_offs import take_offs
from planner.cooperation.team_method import Attempt, Outcome, Planned, TeamContext, TeamResult
from planner.floors.transit import transit_route
from planner.plan_file import DronePlan, Waypoint


class StaticCover:
    name = "static cover"
    per_size = False

    def applies(self, context: TeamContext) -> bool:
        fewer = context.best is None or len(context.cover) < context.best.drones_needed
        return fewer and len(context.cover) <= context.limit

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        cover, start, flyable = context.cover, context.start, context.structures.flyable
        context.attempts.append(Attempt(len(cover), self.name, Outcome.PLANNED, 0.0))
        if start is None:  # posts closer than the start gap are flown to
            routes = take_offs([(p,) for p in cover], flyable, context.min_gap_m)
            plans = tuple(DronePlan(i, tuple(Waypoint(*p) for p in r)) for i, r in zip(drone_ids(len(cover)), routes))
            lengths = [sum(math.dist(a, b) for a, b in zip(r, r[1:])) for r in routes]
            return Planned(self.name, plans, sum(lengths), max(lengths))
        # d1 flies from the given start to the nearest post; the posts' views cover the floor
        # once every drone holds its post.
        first = min(cover, key=lambda p: (math.dist(start, p), p))
        posts = [first] + [p for p in cover if p != first]
        route = (start, *transit_route(flyable, start, first), first) if first != start else (start,)
        held = [DronePlan(i, (Waypoint(*p),)) for i, p in zip(drone_ids(len(posts)), posts)]
        held[0] = DronePlan("d1", tuple(Waypoint(*p) for p in route))
        length_m = sum(math.dist(a, b) for a, b in zip(route, route[1:]))
        return Planned(self.name, tuple(held), length_m, length_m)
