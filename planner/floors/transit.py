"""Flyable transit routes: the shortest way between two points that stays in the flyable space
(a drone's flight to a new start: `planner.replan`, `planner.starts`)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from planner.errors import NoPlanError
from planner.floors.floorplan import reflex_mask
from planner.points import Point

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
    """Straight flyable flights between the reflex corners of the flyable region shrunk by a
    hair, built once per re-plan; routes attach their two ends to it. A shortest route bends
    only round reflex corners, and a flight it takes to or from a corner is tangent there (both
    of the corner's walls on one side of it), so only those pairs are tested (testing a flight
    is the costly part; the routes are within millimetres of the graph over every corner's:
    `tests/planner/test_transit.py`). `check()` is called between batches of segments (a
    time limit's)."""

    BATCH = 20_000

    def __init__(self, flyable, *, check: Callable[[], None] | None = None):
        self.flyable = flyable
        self.check = check
        self._ends: dict[str, Point] = {}
        inner = flyable.buffer(-INSIDE_MARGIN_M).simplify(INSIDE_MARGIN_M)
        corners, before, after = [], [], []
        for part in shapely.get_parts(inner):
            part = orient(part, 1.0)  # the region on the left of every ring
            for ring in (part.exterior, *part.interiors):
                pts = np.asarray(ring.coords)[:-1]
                prev, nxt = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
                reflex = reflex_mask(pts)  # a wall's corner juts into the region
                corners.append(pts[reflex])
                before.append(prev[reflex])
                after.append(nxt[reflex])
        self._at = np.concatenate(corners) if corners else np.zeros((0, 2))
        self._before = np.concatenate(before) if before else np.zeros((0, 2))
        self._after = np.concatenate(after) if after else np.zeros((0, 2))
        self.corners = [(float(x), float(y)) for x, y in self._at]
        shapely.prepare(flyable)
        self.graph = nx.Graph()
        self.graph.add_nodes_from(range(len(self.corners)))
        i, j = np.triu_indices(len(self.corners), 1)
        keep = self._tangent(i, self._at[j]) & self._tangent(j, self._at[i])
        self._join(list(zip(i[keep].tolist(), j[keep].tolist())), self.corners)

    def _tangent(self, corner: np.ndarray, other: np.ndarray) -> np.ndarray:
        """Per pair, whether the line from `other` through the corner leaves the corner's two
        neighbours on one side (or on the line)."""
        c = self._at[corner]
        d = c - other
        side_a = d[:, 0] * (self._before[corner, 1] - c[:, 1]) - d[:, 1] * (self._before[corner, 0] - c[:, 0])
        side_b = d[:, 0] * (self._after[corner, 1] - c[:, 1]) - d[:, 1] * (self._after[corner, 0] - c[:, 0])
        return side_a * side_b >= 0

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
        every = np.arange(len(self.corners))
        pairs: list[tuple] = [("a", "b")]
        for e in ("a", "b"):
            pairs += [(e, int(i)) for i in every[self._tangent(every, np.asarray(self._ends[e]))]]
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
