"""Transit routes: the graph over reflex corners and tangent flights finds the routes that the
visibility graph over every corner finds, and every leg of them is flyable."""

import itertools
import math
import random
from pathlib import Path

import networkx as nx
import pytest
import shapely

from planner.floors.floorplan import load_floor
from planner.floors.flyable import flyable_space
from planner.floors.generated import corridor_office, warehouse
from planner.floors.transit import INSIDE_MARGIN_M, TransitGraph, route_length_m

HOUSE = Path(__file__).parents[2] / "examples" / "houseexpo" / "0a1b29dba355df2ab02630133187bfab.json"


def _every_corner_m(flyable, a, b) -> float:
    """The brute force: a straight flight between every two corners of the shrunk region and
    the two ends, where it is flyable; the shortest route's length."""
    inner = flyable.buffer(-INSIDE_MARGIN_M).simplify(INSIDE_MARGIN_M)
    points = [a, b] + [
        xy for part in shapely.get_parts(inner) for ring in (part.exterior, *part.interiors) for xy in ring.coords[:-1]
    ]
    pairs = list(itertools.combinations(range(len(points)), 2))
    ok = shapely.covers(flyable, shapely.linestrings([(points[i], points[j]) for i, j in pairs]))
    g = nx.Graph()
    g.add_weighted_edges_from((i, j, math.dist(points[i], points[j])) for (i, j), good in zip(pairs, ok) if good)
    return nx.shortest_path_length(g, 0, 1, weight="weight")


@pytest.mark.parametrize(
    "floor",
    [corridor_office(8, loop=True), warehouse(30.0, 20.0, rows=4), load_floor(HOUSE)],
    ids=["office-8-loop", "warehouse", "house"],
)
def test_routes_are_the_shortest_over_every_corner_and_flyable(floor):
    flyable = flyable_space(floor, 0.3).reachable
    graph = TransitGraph(flyable)
    rng = random.Random(5)
    x0, y0, x1, y1 = flyable.bounds
    inside = flyable.buffer(-0.05)
    points: list[tuple[float, float]] = []
    while len(points) < 12:
        p = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        if inside.contains(shapely.Point(p)):
            points.append(p)
    for a, b in zip(points[::2], points[1::2]):
        route = graph.route(a, b)
        for u, v in itertools.pairwise([a, *route, b]):
            assert flyable.covers(shapely.LineString([u, v])), (a, b, route)
        # Its corners and flights are some of the brute force's: never shorter; and the
        # shortest bends only round reflex corners, so no longer, but for the hair of the margin.
        best = _every_corner_m(flyable, a, b)
        assert best - 1e-9 <= route_length_m(a, route, b) <= best + 5e-3
