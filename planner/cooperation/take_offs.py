"""Take-off points for routes whose first points are closer than the team-start gap
(`planner.starts.min_gap`): such a route gets a flight to its first point from a flyable point
that far from every other drone's start. Only for plans whose clearing does not depend on when
a drone reaches its first point: a static cover (the floor is seen whole once every post is
held, whenever that is) and a division (guards hold their posts from the start, and an
explorer clears nothing before it reaches its route)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import shapely

from planner.errors import NoPlanError
from planner.floors.transit import TransitGraph
from planner.points import Point

LAUNCH_RINGS = 4  # rings round a point searched for a take-off point,
LAUNCH_PER_RING = 24  # this many points on the first, twice on the second, ...
LAUNCH_ROUTES = 8  # take-off points out of the point's sight tried along flyable routes


def take_offs(routes: Sequence[tuple[Point, ...]], flyable, min_gap_m: float) -> list[tuple[Point, ...]]:
    """`routes`, each whose first point is within `min_gap_m` of an earlier route's start
    flown to from the nearest flyable take-off point that far from every start so far (on rings
    round it; in line of sight of it, else along a flyable route; as it is if none is found)."""
    starts: list[Point] = []
    out: list[tuple[Point, ...]] = []
    transit: list[TransitGraph] = []  # built once, for the first point no take-off point sees
    for route in routes:
        if any(math.dist(route[0], q) < min_gap_m for q in starts):
            route = (*_flight(route[0], starts, flyable, min_gap_m, transit)[:-1], *route)
        starts.append(route[0])
        out.append(route)
    return out


def _flight(post: Point, taken: list[Point], flyable, gap_m: float, transit: list[TransitGraph]) -> tuple[Point, ...]:
    """From the nearest flyable point on rings `gap_m` apart round `post`, `gap_m` from every
    point of `taken`, to `post` (just the post if there is none)."""
    flyable_pts: list[Point] = []
    for ring in range(1, LAUNCH_RINGS + 1):
        r = ring * gap_m
        n = LAUNCH_PER_RING * ring
        turns = [2 * math.pi * k / n for k in range(n)]
        pts = [(post[0] + r * math.cos(a), post[1] + r * math.sin(a)) for a in turns]
        pts = [p for p in pts if all(math.dist(p, q) >= gap_m for q in taken)]
        if not pts:
            continue
        pts = [p for p, ok in zip(pts, shapely.covers(flyable, shapely.points(pts))) if ok]
        if not pts:
            continue
        sight = shapely.covers(flyable, shapely.linestrings([[p, post] for p in pts]))
        seen = [p for p, ok in zip(pts, sight) if ok]
        if seen:
            return (seen[0], post)
        flyable_pts += pts
    if not transit:
        transit.append(TransitGraph(flyable))
    for p in flyable_pts[:LAUNCH_ROUTES]:
        try:
            return (p, *transit[0].route(p, post), post)
        except NoPlanError:
            continue
    return (post,)
