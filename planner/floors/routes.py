"""Shortest flyable paths between points: one `Router`, with the ways of finding a path as
stages tried cheapest first (the division's G_v, then G_v with the flyable space's corners, then
the transit graph of every corner; the composed planner's lazy search over its route points).

    router = Router(flyable, [GraphStage(lambda: gv.copy()), TransitStage(flyable)])
    router.path(a, b)   # [a, ..., b], every leg a straight flyable segment; NoPlanError if none

A straight flight is tested against the flyable space grown by `tolerance_m` (route points on
its boundary keep their straight flights despite float error)."""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from typing import Protocol

import networkx as nx
import numpy as np
import shapely

from planner.errors import NoPlanError
from planner.floors.transit import TransitGraph
from planner.points import Point

Check = Callable[[], None] | None  # called before each search; raises to stop the work


class Stage(Protocol):
    def path(self, router: Router, a: Point, b: Point) -> list[Point] | None:
        """A path from `a` to `b` (both included), or None where this stage finds none."""
        ...


class Router:
    """Paths from the first stage that finds one (`cache`: each pair's path found once)."""

    def __init__(
        self, flyable, stages: Sequence[Stage], *, tolerance_m: float = 0.0, check: Check = None, cache: bool = False
    ):
        self.flyable = flyable.buffer(tolerance_m) if tolerance_m > 0 else flyable
        shapely.prepare(self.flyable)
        self.stages = tuple(stages)
        self.check = check
        self._paths: dict[tuple[Point, Point], list[Point]] | None = {} if cache else None

    def straight(self, a: Point, b: Point) -> bool:
        return a == b or bool(self.flyable.covers(shapely.LineString([a, b])))

    def straights(self, a: Point, points: Sequence[Point]) -> np.ndarray:
        """Which of `points` a straight flight from `a` reaches."""
        return shapely.covers(self.flyable, shapely.linestrings([[a, q] for q in points]))

    def path(self, a: Point, b: Point) -> list[Point]:
        """[a] when they are the same, [a, b] when a straight flight joins them, else a search."""
        if self._paths is not None and (a, b) in self._paths:
            return self._paths[(a, b)]
        if a == b:
            found = [a]
        else:
            if self.check is not None:
                self.check()
            found = [a, b] if self.straight(a, b) else self.search(a, b)
        if self._paths is not None:
            self._paths[(a, b)] = found
        return found

    def search(self, a: Point, b: Point) -> list[Point]:
        """The first stage's path (no straight flight tried first)."""
        for stage in self.stages:
            found = stage.path(self, a, b)
            if found is not None:
                return found
        raise NoPlanError(f"no flyable path from {a[0]:.2f},{a[1]:.2f} to {b[0]:.2f},{b[1]:.2f}")


class GraphStage:
    """A shortest path over a graph of points (nodes carry `point`), `a` and `b` joined to every
    node a straight flight reaches. `graph()` gives the graph: a copy of another's, or one this
    stage may keep (`own`: the two ends are taken out again after the search)."""

    def __init__(self, graph: Callable[[], nx.Graph], *, own: bool = False):
        self.graph = graph
        self.own = own

    def path(self, router: Router, a: Point, b: Point) -> list[Point] | None:
        g = self.graph()
        try:
            for p, name in ((a, "a"), (b, "b")):
                g.add_node(name)
                nodes = [n for n in g.nodes if n not in ("a", "b")]
                qs = [g.nodes[n]["point"].xy for n in nodes]
                if qs:
                    g.add_weighted_edges_from(
                        (name, n, math.dist(p, q)) for n, q, ok in zip(nodes, qs, router.straights(p, qs)) if ok
                    )
            nodes = nx.shortest_path(g, "a", "b", weight="weight")
            return [a, *(g.nodes[n]["point"].xy for n in nodes[1:-1]), b]
        except nx.NetworkXNoPath:
            return None
        finally:
            if self.own:
                g.remove_nodes_from(("a", "b"))


class TransitStage:
    """A shortest path over every tangent corner of `flyable` (`TransitGraph`, built when first asked)."""

    def __init__(self, flyable, check: Check = None):
        self.flyable = flyable
        self.check = check
        self._graph: TransitGraph | None = None

    def path(self, router: Router, a: Point, b: Point) -> list[Point] | None:
        if self._graph is None:
            self._graph = TransitGraph(self.flyable, check=self.check)
        try:
            return [a, *self._graph.route(a, b), b]
        except NoPlanError:
            return None


class PointsStage:
    """A* over a set of points that grows with every end asked for, straight flights tested
    lazily when a point is expanded: to its `near` nearest points first (fast), to every point
    where that finds no path."""

    def __init__(self, points: Sequence[Point], near: int):
        self.points = list(dict.fromkeys(points))
        self.xy = np.asarray(self.points, dtype=float)
        self.index = {p: i for i, p in enumerate(self.points)}
        self.near = near
        self._edges: dict[tuple[int, int | None], np.ndarray] = {}

    def path(self, router: Router, a: Point, b: Point) -> list[Point] | None:
        s, t = self._node(a), self._node(b)
        return self._astar(router, s, t, self.near) or self._astar(router, s, t, None)

    def _node(self, p: Point) -> int:
        if p not in self.index:
            self.index[p] = len(self.points)
            self.points.append(p)
            self.xy = np.vstack([self.xy, np.asarray(p, dtype=float)[None, :]])
            self._edges.clear()
        return self.index[p]

    def _flights(self, router: Router, i: int, near: int | None) -> np.ndarray:
        """The points a straight flight from point i reaches (among its `near` nearest, or all)."""
        key = (i, near)
        if key not in self._edges:
            d = np.hypot(*(self.xy - self.xy[i]).T)
            cand = np.argsort(d, kind="stable")[1 : near + 1] if near is not None else np.flatnonzero(d > 0)
            lines = shapely.linestrings(np.stack([np.broadcast_to(self.xy[i], (len(cand), 2)), self.xy[cand]], axis=1))
            self._edges[key] = cand[shapely.covers(router.flyable, lines)]
        return self._edges[key]

    def _astar(self, router: Router, s: int, t: int, near: int | None) -> list[Point] | None:
        goal = self.xy[t]
        dist = {s: 0.0}
        parent: dict[int, int] = {}
        heap = [(float(np.hypot(*(self.xy[s] - goal))), s)]
        done: set[int] = set()
        while heap:
            _, u = heapq.heappop(heap)
            if u in done:
                continue
            if u == t:
                out = [t]
                while out[-1] != s:
                    out.append(parent[out[-1]])
                return [self.points[k] for k in reversed(out)]
            done.add(u)
            nbrs = self._flights(router, u, near)
            if near is not None and u != t and math.dist(self.points[u], self.points[t]) > 0:
                to_goal = router.straight(self.points[u], self.points[t])
                nbrs = np.union1d(nbrs, np.asarray([t] if to_goal else [], dtype=int))
            d = dist[u] + np.hypot(*(self.xy[nbrs] - self.xy[u]).T)
            for v, dv in zip(nbrs.tolist(), d.tolist()):
                if dv < dist.get(v, math.inf):
                    dist[v] = dv
                    parent[v] = u
                    heapq.heappush(heap, (dv + float(np.hypot(*(self.xy[v] - goal))), v))
        return None
