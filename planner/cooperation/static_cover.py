"""Greedy static-guard cover: drones parked at flyable posts that together see the whole free
space clear it at t = 0, so the cover size bounds the drones any floor needs.

Posts are G_v nodes, and where those leave some of the floor unseen (a nook no door point of
`room_structures` sees), points along the flyable space's edge (`guard_posts`). With
`min_gap_m`, posts keep that far apart, so that the drones can take off from them
(`planner.starts`; issue 23: a cover of door points 0.7 m apart was refused there)."""

from __future__ import annotations

import heapq
import math

import shapely

from planner.composed.structures import FloorStructures
from planner.cooperation.guard_posts import boundary_posts
from planner.errors import NoPlanError
from planner.floors.transit import transit_route
from planner.points import Point
from planner.search.critical_points import MIN_UNSEEN_M2, Check

NEAR_M = 1.0  # edge posts this near an unseen part are tried for it,
FAR_M = 4.0  # and this near where none of those sees any of it
LAUNCH_RINGS = 4  # rings round a post searched for a take-off point,
LAUNCH_PER_RING = 24  # this many points on the first, twice on the second, ...


def static_cover(fs: FloorStructures, *, check: Check = None, min_gap_m: float = 0.0) -> tuple[Point, ...]:
    """Posts whose views cover the free space, at least `min_gap_m` apart: G_v nodes chosen
    greedily (largest unseen area first), then for each part left unseen the nodes and edge
    posts seeing most of it. NoPlanError if some of the floor stays unseen. `check()` is
    called at each step (it may raise to stop the work)."""
    polys = {}
    for n in sorted(fs.gv.nodes):
        if check is not None:
            check()
        polys[n] = fs.view(n)
    unseen = fs.space.free
    chosen: list[Point] = []

    def apart(p: Point) -> bool:
        return all(math.dist(p, q) >= min_gap_m for q in chosen)

    # Lazy greedy: a node's gain only shrinks as the cover grows, so a stale gain bounds it.
    heap = [(-p.area, n) for n, p in sorted(polys.items())]
    heapq.heapify(heap)
    while heap and unseen.area > MIN_UNSEEN_M2:
        if check is not None:
            check()
        _, best = heapq.heappop(heap)
        if not apart(fs.xy(best)):
            continue  # never apart again: the cover only grows
        gain = unseen.intersection(polys[best]).area
        if heap and gain < -heap[0][0]:
            heapq.heappush(heap, (-gain, best))
            continue
        if gain <= MIN_UNSEEN_M2:
            break
        chosen.append(fs.xy(best))
        unseen = unseen.difference(polys[best])
    # Slivers left by the greedy order, and what no node sees: each part by the posts seeing most of it.
    views = {fs.xy(n): v for n, v in polys.items()}
    edge = boundary_posts(fs)
    while True:
        parts = sorted((g for g in shapely.get_parts(unseen) if g.area > MIN_UNSEEN_M2), key=lambda g: -g.area)
        if not parts:
            return tuple(chosen)
        part = parts[0]
        gains = ((views[p].intersection(part).area, p) for p in sorted(views) if apart(p))
        gain, best = max(gains, default=(0.0, None))
        # edge posts nearest the part first, until one sees it whole (a view costs; most parts
        # are nooks); farther ones where none near sees any of it apart from the posts chosen
        mid = part.representative_point()
        for reach_m in (NEAR_M, FAR_M):
            if gain > MIN_UNSEEN_M2:
                break
            near = [p for p in edge if p not in views and apart(p) and part.distance(shapely.Point(p)) <= reach_m]
            for p in sorted(near, key=lambda p: (mid.distance(shapely.Point(p)), p)):
                if gain >= part.area - MIN_UNSEEN_M2:
                    break
                if check is not None:
                    check()
                views[p] = fs.view_at(p)
                gain, best = max((gain, best), (views[p].intersection(part).area, p), key=lambda g: g[0])
        if best is None or gain <= MIN_UNSEEN_M2:
            c = part.representative_point()
            raise NoPlanError(f"no static cover: no post {min_gap_m:.2f} m from the others sees {c.x:.2f},{c.y:.2f}")
        chosen.append(best)
        unseen = unseen.difference(views[best])


def cover_flights(cover: tuple[Point, ...], flyable, min_gap_m: float) -> list[tuple[Point, ...]]:
    """A route per post: the post itself, or where posts had to be closer than `min_gap_m`, a
    flight to it from the nearest flyable take-off point that far from every other drone's (on
    rings round the post). Sound as the cover is: once every drone holds its post, the floor is
    seen whole, whenever that is."""
    starts: list[Point] = []
    routes: list[tuple[Point, ...]] = []
    for post in cover:
        route = (
            (post,)
            if all(math.dist(post, q) >= min_gap_m for q in starts)
            else _flight(post, starts, flyable, min_gap_m)
        )
        starts.append(route[0])
        routes.append(route)
    return routes


def _flight(post: Point, taken: list[Point], flyable, gap_m: float) -> tuple[Point, ...]:
    """From the nearest flyable point on rings `gap_m` apart round `post`, `gap_m` from every
    point of `taken`, to `post` (just the post if there is none)."""
    for ring in range(1, LAUNCH_RINGS + 1):
        r = ring * gap_m
        n = LAUNCH_PER_RING * ring
        pts = [
            (post[0] + r * math.cos(2 * math.pi * k / n), post[1] + r * math.sin(2 * math.pi * k / n)) for k in range(n)
        ]
        pts = [p for p in pts if all(math.dist(p, q) >= gap_m for q in taken)]
        for p, ok in zip(pts, shapely.covers(flyable, shapely.points(pts)) if pts else ()):
            if not ok:
                continue
            try:
                return (p, *transit_route(flyable, p, post), post)
            except NoPlanError:
                continue
    return (post,)
