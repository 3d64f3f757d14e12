"""Greedy static-guard cover: drones parked at flyable posts that together see the whole free
space clear it at t = 0, so the cover size bounds the drones any floor needs.

Posts are G_v nodes, and where those leave some of the floor unseen (a nook no door point of
`room_structures` sees), points along the flyable space's edge (`guard_posts`). With
`min_gap_m`, posts keep that far apart, so that the drones can take off from them
(`planner.starts`; issue 23: a cover of door points 0.7 m apart was refused there)."""

from __future__ import annotations

import heapq
import math

import numpy as np
import shapely

from planner.composed.structures import FloorStructures
from planner.cooperation.guard_posts import boundary_posts
from planner.errors import NoPlanError
from planner.points import Point
from planner.search.critical_points import MIN_UNSEEN_M2, Check

NEAR_M = 1.0  # edge posts this near an unseen part are tried for it,
FAR_M = 4.0  # and this near where none of those sees any of it
EDGE_TRIES = 8  # edge posts whose views are computed per part, at most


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
    unseen = _Unseen(fs.space.free)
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
        gain = unseen.seen_by(polys[best])
        if heap and gain < -heap[0][0]:
            heapq.heappush(heap, (-gain, best))
            continue
        if gain <= MIN_UNSEEN_M2:
            break
        chosen.append(fs.xy(best))
        unseen.remove(polys[best])
    # Slivers left by the greedy order, and what no node sees: each part by the posts seeing most of it.
    views = {fs.xy(n): v for n, v in polys.items()}
    edge = boundary_posts(fs)
    edge_points = shapely.points(edge) if edge else None
    while True:
        parts = sorted((g for g in unseen.parts if g.area > MIN_UNSEEN_M2), key=lambda g: -g.area)
        if not parts:
            return tuple(chosen)
        part = parts[0]
        gain, best = _best(views, part, apart)
        # where no post seen so far sees any of it: the few edge posts nearest it, near ones
        # first, until one sees it whole (a view costs)
        mid = part.representative_point()
        for reach_m in (NEAR_M, FAR_M) if gain <= MIN_UNSEEN_M2 and edge_points is not None else ():
            dist = shapely.distance(edge_points, part)
            near = [p for p, d in zip(edge, dist) if d <= reach_m and p not in views and apart(p)]
            for p in sorted(near, key=lambda p: (mid.distance(shapely.Point(p)), p))[:EDGE_TRIES]:
                if check is not None:
                    check()
                views[p] = fs.view_at(p)
                gain, best = max((gain, best), (views[p].intersection(part).area, p), key=lambda g: g[0])
                if gain >= part.area - MIN_UNSEEN_M2:
                    break
            if gain > MIN_UNSEEN_M2:
                break
        if best is None or gain <= MIN_UNSEEN_M2:
            c = part.representative_point()
            raise NoPlanError(f"no static cover: no post {min_gap_m:.2f} m from the others sees {c.x:.2f},{c.y:.2f}")
        chosen.append(best)
        unseen.remove(views[best])


class _Unseen:
    """The unseen floor as its polygons, with a tree of their boxes: a view meets a few of
    them (on a 96-room office, intersecting the whole unseen floor took 41 of 56 s)."""

    def __init__(self, geometry):
        self._set(list(shapely.get_parts(geometry)))

    def _set(self, parts: list) -> None:
        self.parts = [g for g in parts if g.geom_type == "Polygon" and g.area > 0.0]
        self._tree = shapely.STRtree(self.parts)
        self.area = sum(g.area for g in self.parts)

    def seen_by(self, view) -> float:
        """How much of it `view` sees (the polygons inside the view by their area alone)."""
        near = np.take(self.parts, self._tree.query(view))
        if not len(near):
            return 0.0
        shapely.prepare(view)
        inside = shapely.contains(view, near)
        cut = near[~inside]
        cut = cut[shapely.intersects(view, cut)]
        return float(shapely.area(near[inside]).sum() + shapely.area(shapely.intersection(cut, view)).sum())

    def remove(self, view) -> None:
        near = set(self._tree.query(view).tolist())
        rest = [g for k, g in enumerate(self.parts) if k not in near]
        self._set(rest + [h for k in sorted(near) for h in shapely.get_parts(self.parts[k].difference(view))])


def _best(views: dict, part, apart) -> tuple[float, Point | None]:
    """The post among `views` (apart from those chosen) that sees the most of `part`, and how much."""
    posts = [p for p in views if apart(p)]
    if not posts:
        return 0.0, None
    areas = shapely.area(shapely.intersection(np.asarray([views[p] for p in posts], dtype=object), part))
    k = max(range(len(posts)), key=lambda i: (areas[i], posts[i]))
    return float(areas[k]), posts[k]
