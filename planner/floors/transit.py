"""Flyable transit routes: the shortest way between two points that stays in the flyable space
(a drone's flight to a new start: `fleet.manager.replan`, `planner.starts`)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import networkx as nx
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.ops import nearest_points

from planner.errors import NoPlanError

Point = tuple[float, float]

INSIDE_MARGIN_M = 0.02


def _inside(flyable, p: Point) -> Point:
    """`p`, or the nearest point a hair inside the flyable region when `p` is on its edge or
    just outside (near a wall, at a corner): routes from the edge itself graze it."""
    inner = flyable.buffer(-INSIDE_MARGIN_M)
    if inner.covers(ShapelyPoint(p)):
        return p
    q = nearest_points(flyable.buffer(-2 * INSIDE_MARGIN_M), ShapelyPoint(p))[0]
    return (float(q.x), float(q.y))


class TransitGraph:
    """Straight flyable flights between the corners of the flyable region shrunk by a hair,
    built once per re-plan (testing every pair of corners is the costly part); routes attach
    their two ends to it. `check()` is called between batches of segments (a time limit's)."""

    BATCH = 20_000

    def __init__(self, flyable, *, check: Callable[[], None] | None = None):
        self.flyable = flyable
        self.check = check
        self._ends: dict[str, Point] = {}
        inner = flyable.buffer(-INSIDE_MARGIN_M).simplify(INSIDE_MARGIN_M)
        self.corners = [
            (float(x), float(y))
            for part in shapely.get_parts(inner)
            for ring in (part.exterior, *part.interiors)
            for x, y in list(ring.coords)[:-1]
        ]
        shapely.prepare(flyable)
        self.graph = nx.Graph()
        self.graph.add_nodes_from(range(len(self.corners)))
        self._join(list(itertools.combinations(range(len(self.corners)), 2)), self.corners)

    def _join(self, pairs: list[tuple], points: Sequence[Point]) -> None:
        """Adds the pairs (indices into `points`, or a name and an index) a straight flyable flight joins."""
        for k in range(0, len(pairs), self.BATCH):
            if self.check is not None:
                self.check()
            batch = pairs[k : k + self.BATCH]
            ends = [(self._xy(i, points), self._xy(j, points)) for i, j in batch]
            ok = shapely.covers(self.flyable, shapely.linestrings(ends))
            self.graph.add_weighted_edges_from(
                (i, j, math.dist(a, b)) for (i, j), (a, b), good in zip(batch, ends, ok) if good
            )

    def _xy(self, node, points: Sequence[Point]) -> Point:
        return points[node] if isinstance(node, int) else self._ends[node]

    def route(self, start: Point, goal: Point) -> tuple[Point, ...]:
        """The points of a shortest flyable route from `start` to `goal`, both left out (an end
        just outside the flyable region is joined to its nearest flyable point, which is kept)."""
        self._ends = {"a": _inside(self.flyable, start), "b": _inside(self.flyable, goal)}
        pairs = [("a", "b")] + [(e, i) for e in ("a", "b") for i in range(len(self.corners))]
        try:
            self._join(pairs, self.corners)
            try:
                path = nx.shortest_path(self.graph, "a", "b", weight="weight")
            except (nx.NetworkXNoPath, nx.NodeNotFound):
                raise NoPlanError(
                    f"no flyable route from ({start[0]:.1f}, {start[1]:.1f}) to ({goal[0]:.1f}, {goal[1]:.1f})"
                ) from None
        finally:
            self.graph.remove_nodes_from([n for n in ("a", "b") if n in self.graph])
        route = [self._xy(n, self.corners) for n in path]
        return tuple(
            p for i, p in enumerate(route) if not (i == 0 and p == start) and not (i == len(route) - 1 and p == goal)
        )


def transit_route(flyable, start: Point, goal: Point) -> tuple[Point, ...]:
    """The points of a shortest flyable route from `start` to `goal`, both left out (an end
    just outside the flyable region is joined to its nearest flyable point, which is kept):
    a visibility graph over the two ends and the corners of the flyable region shrunk by a
    hair, edges where the straight segment stays flyable."""
    return TransitGraph(flyable).route(start, goal)


def route_length_m(start: Point, route: Sequence[Point], goal: Point) -> float:
    pts = [start, *route, goal]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(pts))
