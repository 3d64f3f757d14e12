"""Raster and visibility invariants: links never cross walls, views match brute force."""

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon
from verifier_helpers import (
    every_wall,
    l_corridor,
    pillar_room,
    thin_wall_rooms,
    three_room_corridor,
)

from planner.verifier.contamination import components, spread
from planner.verifier.errors import VerifierInputError
from planner.verifier.raster import MAX_CELL_M, MIN_CELL_M, auto_cell_m, build_raster
from planner.verifier.visibility import visible_block, walls_of

FLOORS = {"L": l_corridor, "pillar": pillar_room, "rooms": three_room_corridor, "thin wall": thin_wall_rooms}


def _star(seed: int) -> Polygon:
    """A random star-shaped 40-gon around (5, 5): many reflex vertices at odd angles."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, 40))
    rad = rng.uniform(1.5, 5.0, 40)
    return Polygon(np.column_stack((5 + rad * np.cos(ang), 5 + rad * np.sin(ang))))


def _all_floors():
    return [f().polygon for f in FLOORS.values()] + [_star(s) for s in range(3)]


@pytest.mark.parametrize("cell_m", [0.07, 0.1, 0.13])
@pytest.mark.parametrize("name", FLOORS)
def test_links_stay_in_the_free_space(name, cell_m):
    poly = FLOORS[name]().polygon
    r = build_raster(poly, cell_m)
    assert shapely.contains_xy(poly, r.x, r.y).all()
    i, k = np.nonzero(r.neighbours < r.n)
    j = r.neighbours[i, k]
    ends = np.stack((np.column_stack((r.x[i], r.y[i])), np.column_stack((r.x[j], r.y[j]))), axis=1)
    assert shapely.covers(poly, shapely.linestrings(ends)).all()
    # Links are symmetric: j lists i in the opposite direction.
    assert (r.neighbours[j, 7 - k] == i).all()


@pytest.mark.parametrize("thickness_m", [0.1, 0.03])
@pytest.mark.parametrize("cell_m", [0.07, 0.1, 0.13])
def test_contamination_never_crosses_a_thin_wall(thickness_m, cell_m):
    r = build_raster(thin_wall_rooms(thickness_m).polygon, cell_m)
    south = np.append(r.y < 5, False)
    contaminated = np.append(r.y < 1, False)
    passable = np.append(r.x < 8.5, False)  # the passage round the wall's end (x > 9) is watched
    out = spread(contaminated, passable, r.neighbours)
    assert out[south & passable].all()  # the whole south room is reached ...
    assert not out[~south].any()  # ... and nothing north of the wall
    passable[:] = True
    passable[-1] = False
    assert spread(contaminated, passable, r.neighbours)[:-1].all()  # round the end it flows
    assert len(components(np.append(r.x < 8.5, False), r.neighbours)) == 2


@pytest.mark.parametrize("index", range(7))
def test_visible_cells_match_a_brute_force_segment_test(index):
    poly = _all_floors()[index]
    r = build_raster(poly, 0.1)
    walls = walls_of(poly)
    rng = np.random.default_rng(index)
    picks = rng.choice(r.n, 6, replace=False)
    for q in zip(r.x[picks] + 0.013, r.y[picks] + 0.007):  # off the cell centres' grid lines
        if not poly.contains(shapely.Point(q)):
            continue
        seen = r.cells_mask([visible_block(r, walls, q)[0]])[:-1]
        sight = np.stack((np.broadcast_to(q, (r.n, 2)), np.column_stack((r.x, r.y))), axis=1)
        truth = shapely.covers(poly, shapely.linestrings(sight))
        # Only cells on a sight line grazing a vertex exactly may disagree.
        assert (seen != truth).sum() <= 2


def test_sensor_range_cuts_the_view_to_a_disk():
    poly = l_corridor().polygon
    r = build_raster(poly, 0.1)
    cells = r.cells_mask([visible_block(r, walls_of(poly), (0.75, 0.75), range_m=2.0)[0]])[:-1]
    d = np.hypot(r.x[cells] - 0.75, r.y[cells] - 0.75)
    assert d.max() <= 2.0
    assert len(cells) > 0.9 * (np.hypot(r.x - 0.75, r.y - 0.75) <= 2.0).sum()


def test_cell_size_follows_the_floor_area_within_bounds():
    small = Polygon([(0, 0), (3, 0), (3, 3), (0, 3)])
    big = Polygon([(0, 0), (200, 0), (200, 150), (0, 150)])
    mid = Polygon([(0, 0), (40, 0), (40, 30), (0, 30)])
    assert auto_cell_m(small) == MIN_CELL_M and auto_cell_m(big) == MAX_CELL_M
    assert MIN_CELL_M < auto_cell_m(mid) < MAX_CELL_M
    sparse = Polygon([(0, 0), (2000, 0), (2000, 1), (1, 1), (1, 2000), (0, 2000)])  # a huge thin L
    assert build_raster(sparse, auto_cell_m(sparse)).n > 0
    with pytest.raises(VerifierInputError, match="use a larger cell"):
        build_raster(big, 0.01)


def test_visibility_rings_match_every_ray_against_every_wall():
    """The rays met only by the walls whose angular span holds them give the ring that casting
    each ray against every wall gives (offices, a loop, a rack warehouse)."""
    import random

    from shapely.geometry import Point, Polygon

    from planner.floors.generated import corridor_office, warehouse
    from planner.verifier import visibility

    rng = random.Random(7)
    for floor in (corridor_office(16), corridor_office(8, loop=True), warehouse()):
        polygon = Polygon(floor.outer, floor.holes)
        walls = visibility.walls_of(polygon)
        inner = polygon.buffer(-0.3)
        minx, miny, maxx, maxy = inner.bounds
        seen = 0
        while seen < 25:
            q = (rng.uniform(minx, maxx), rng.uniform(miny, maxy))
            if not inner.contains(Point(q)):
                continue
            seen += 1
            fast = Polygon(visibility.visibility_ring(walls, q)[0])
            original, visibility._nearest_hit = visibility._nearest_hit, every_wall
            try:
                slow = Polygon(visibility.visibility_ring(walls, q)[0])
            finally:
                visibility._nearest_hit = original
            assert fast.symmetric_difference(slow).area < 1e-9, (floor.name, q)
