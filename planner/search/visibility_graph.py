"""The visibility graph G_v over critical points: an edge where a flyable straight segment
joins two points (so they also see each other), weighted by its length in metres."""

from __future__ import annotations

import math
from collections.abc import Callable

import networkx as nx
import numpy as np
import shapely

from planner.errors import NoPlanError
from planner.floors.transit import TransitGraph
from planner.search.critical_points import CriticalKind, CriticalPoint

VIA_MARGIN_M = 0.005  # chords of the flyable space's rounded corners stay inside this
VIA_REACH_M = 2.0  # corner-to-corner flights tried this far apart before every pair
MAX_CORNER_PAIRS = 2_000_000  # points x flyable corners tried directly; above: transit routes
PAIRS_PER_CHECK = 20_000  # segments tested between two looks at the time limit

Check = Callable[[], None] | None  # called now and then; raises to stop the work (a time limit)


def _straight_graph(
    points: tuple[CriticalPoint, ...],
    flyable,
    *,
    hops_from: int | None = None,
    reach_m: float = math.inf,
    old_pairs: bool = True,
    check: Check = None,
) -> nx.Graph:
    """Edges between every two `points` a straight flyable segment joins; with `hops_from`,
    two points from that index on (VIA corners) are only tried when at most `reach_m` apart,
    and without `old_pairs` two points before it are not tried (their edges are known)."""
    g = nx.Graph()
    for i, p in enumerate(points):
        g.add_node(i, point=p)
    n = len(points) if hops_from is None else hops_from
    first, second = np.triu_indices(n, 1) if old_pairs else (np.zeros(0, int), np.zeros(0, int))
    if hops_from is not None and len(points) > hops_from:
        near_i, far_j = np.meshgrid(np.arange(hops_from), np.arange(hops_from, len(points)), indexing="ij")
        if math.isinf(reach_m):
            a, b = np.triu_indices(len(points) - hops_from, 1)
        else:
            geoms = shapely.points([p.xy for p in points[hops_from:]])
            a, b = shapely.STRtree(geoms).query(geoms, predicate="dwithin", distance=reach_m)
            a, b = a[a < b], b[a < b]
        first = np.concatenate([first, near_i.ravel(), hops_from + a])
        second = np.concatenate([second, far_j.ravel(), hops_from + b])
    xy = np.array([p.xy for p in points]).reshape(-1, 2)
    shapely.prepare(flyable)
    for k in range(0, len(first), PAIRS_PER_CHECK):
        if check is not None:
            check()
        ends_a, ends_b = first[k : k + PAIRS_PER_CHECK], second[k : k + PAIRS_PER_CHECK]
        ok = shapely.covers(flyable, shapely.linestrings(np.stack([xy[ends_a], xy[ends_b]], axis=1)))
        for u, v in zip(ends_a[ok].tolist(), ends_b[ok].tolist()):
            g.add_edge(u, v, weight=math.dist(points[u].xy, points[v].xy))
    return g


def edges_cross_walls(g: nx.Graph, free) -> list[tuple[int, int]]:
    """Edges of `g` whose segment leaves the free space (an invariant check: must be empty)."""
    bad = []
    for i, j in g.edges:
        seg = shapely.LineString([g.nodes[i]["point"].xy, g.nodes[j]["point"].xy])
        if not free.covers(seg):
            bad.append((i, j))
    return bad


def visibility_graph(
    points: tuple[CriticalPoint, ...], flyable, *, check: Check = None
) -> tuple[tuple[CriticalPoint, ...], nx.Graph]:
    """G_v over `points` (all in the connected region `flyable`), made connected.

    Nodes 0..n-1 carry `point`; edges carry `weight` (metres). Where no straight flyable
    segment joins two parts of the graph (a passage barely wider than the drone), corners of
    the flyable space on the shortest flyable route between them are added as VIA points.
    Returns the (possibly extended) points and the graph; `check()` is called between batches of
    segments (it may raise to stop the work).
    """
    g = _straight_graph(points, flyable, check=check)
    if len(points) < 2 or nx.is_connected(g):
        return points, g
    corners = _flyable_corners(flyable)
    if len(points) * len(corners) <= MAX_CORNER_PAIRS:
        via = _corner_routes(g, points, corners, flyable, check)
    else:
        via = _transit_routes(g, points, flyable, check)
    extended = points + via
    return extended, _joined(g, extended, len(points), flyable, check)


def _corner_routes(g: nx.Graph, points, corners, flyable, check: Check) -> tuple[CriticalPoint, ...]:
    """The corners on shortest routes from each other part of `g` to its first: corner-to-corner
    flights are first tried only between near corners (fast); every pair is tried where that
    finds no route (a long straight leg between two corners)."""
    allpts = points + corners
    h = _near_graph(allpts, len(points), flyable, check)
    full = False
    comps = list(nx.connected_components(g))
    main = comps[0]
    used: set[int] = set()
    for other in comps[1:]:
        path = _route(h, other, main)
        if path is None and not full:
            h, full = _straight_graph(allpts, flyable, check=check), True
            path = _route(h, other, main)
        used.update(i for i in path or () if i >= len(points))
    return tuple(allpts[i] for i in sorted(used))


def _transit_routes(g: nx.Graph, points, flyable, check: Check) -> tuple[CriticalPoint, ...]:
    """On a floor with too many corners to pair with every point (a large building's level):
    the bends of a shortest flyable route (`TransitGraph`, tangent corners only) from each other
    part of `g` to its largest, between their nearest points."""
    transit = TransitGraph(flyable, check=check)
    comps = sorted(nx.connected_components(g), key=lambda c: (-len(c), min(c)))
    main = sorted(comps[0])
    main_xy = np.array([points[i].xy for i in main])
    via: list[CriticalPoint] = []
    for other in comps[1:]:
        near = ((float(d.min()), i, main[int(d.argmin())]) for i in sorted(other) for d in [_dists(main_xy, points[i])])
        _, i, j = min(near)
        try:
            route = transit.route(points[i].xy, points[j].xy)
        except NoPlanError:  # no flyable way between them: the graph stays in parts
            continue
        via += [CriticalPoint(x, y, CriticalKind.VIA) for x, y in route]
    return tuple(via)


def _route(h: nx.Graph, sources: set[int], targets: set[int]) -> list[int] | None:
    """The shortest path in `h` from `sources` to any of `targets` (None if there is none)."""
    dist, path = nx.multi_source_dijkstra(h, sources, weight="weight")
    best = min((n for n in targets if n in path), key=dist.__getitem__, default=None)
    return None if best is None else path[best]


def _dists(xy: np.ndarray, p: CriticalPoint) -> np.ndarray:
    return np.hypot(xy[:, 0] - p.x, xy[:, 1] - p.y)


def _joined(g: nx.Graph, points: tuple[CriticalPoint, ...], new_from: int, flyable, check: Check = None) -> nx.Graph:
    """The straight graph of `points`, knowing `g`, that of the first `new_from`: only pairs with
    a point from `new_from` on are tried (edges in the order `_straight_graph` adds them)."""
    h = _straight_graph(points, flyable, hops_from=new_from, check=check, old_pairs=False)
    out = nx.Graph()
    out.add_nodes_from(h.nodes(data=True))
    out.add_edges_from(sorted([*g.edges(data=True), *h.edges(data=True)], key=lambda e: (min(e[:2]), max(e[:2]))))
    return out


def _near_graph(points: tuple[CriticalPoint, ...], corners_from: int, flyable, check: Check = None) -> nx.Graph:
    return _straight_graph(points, flyable, hops_from=corners_from, reach_m=VIA_REACH_M, check=check)


def cornered_graph(points: tuple[CriticalPoint, ...], flyable, *, check: Check = None) -> nx.Graph:
    """Straight flights between `points` and the flyable space's corners (near corners only),
    for routes through passages that no straight flight between `points` crosses."""
    return _near_graph(points + _flyable_corners(flyable), len(points), flyable, check)


def _flyable_corners(flyable) -> tuple[CriticalPoint, ...]:
    """Reflex corners of the flyable space shrunk by a small margin (where shortest routes bend)."""
    inner = flyable.buffer(-VIA_MARGIN_M, quad_segs=2)
    out = []
    for part in shapely.get_parts(inner):
        for ring in [part.exterior, *part.interiors]:
            pts = list(ring.coords)[:-1]
            ccw = ring.is_ccw
            n = len(pts)
            for k in range(n):
                (ax, ay), (bx, by), (cx, cy) = pts[k - 1], pts[k], pts[(k + 1) % n]
                cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
                if (cross < 0) == ccw:  # turning away from the interior
                    out.append(CriticalPoint(bx, by, CriticalKind.VIA))
    return tuple(out)
