"""The visibility graph G_v over critical points: an edge where a flyable straight segment
joins two points (so they also see each other), weighted by its length in metres."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import shapely

from planner.critical_points import CriticalPoint


def visibility_graph(points: tuple[CriticalPoint, ...], flyable) -> nx.Graph:
    """Nodes 0..n-1 carry `point`; edges carry `weight` (metres)."""
    g = nx.Graph()
    for i, p in enumerate(points):
        g.add_node(i, point=p)
    pairs = list(itertools.combinations(range(len(points)), 2))
    if not pairs:
        return g
    lines = shapely.linestrings([[points[i].xy, points[j].xy] for i, j in pairs])
    shapely.prepare(flyable)
    ok = shapely.covers(flyable, lines)
    for (i, j), good in zip(pairs, ok):
        if good:
            g.add_edge(i, j, weight=math.dist(points[i].xy, points[j].xy))
    return g


def edges_cross_walls(g: nx.Graph, free) -> list[tuple[int, int]]:
    """Edges of `g` whose segment leaves the free space (an invariant check: must be empty)."""
    bad = []
    for i, j in g.edges:
        seg = shapely.LineString([g.nodes[i]["point"].xy, g.nodes[j]["point"].xy])
        if not free.covers(seg):
            bad.append((i, j))
    return bad
