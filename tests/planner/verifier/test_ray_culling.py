"""The verifier's culled ray casting gives, bit for bit, the rings of pairing every ray with
every wall of its span: with guesses from the last viewpoint, with wrong guesses, on
offices, a loop, the warehouse, catalogue floors and fuzzed floors; and it does cull."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon
from verifier_helpers import every_wall, grid_floor, grid_rings

from planner.floors.catalogue import STANDARD_FLOORS
from planner.floors.generated import corridor_office, warehouse
from planner.verifier import visibility


def _walk(polygon: Polygon, steps: int, seed: int, step_m: float = 0.25) -> list[tuple[float, float]]:
    """Viewpoints of a random walk inside the free space, about step_m apart, with a few jumps."""
    rng = np.random.default_rng(seed)
    inner = polygon.buffer(-0.05)
    shapely.prepare(inner)
    minx, miny, maxx, maxy = inner.bounds

    def anywhere() -> tuple[float, float]:
        while True:
            p = (float(rng.uniform(minx, maxx)), float(rng.uniform(miny, maxy)))
            if shapely.contains_xy(inner, *p):
                return p

    out = [anywhere()]
    heading = rng.uniform(0, 2 * np.pi)
    while len(out) < steps:
        if rng.random() < 0.05:
            out.append(anywhere())
            continue
        heading += rng.normal(0, 0.6)
        p = (out[-1][0] + step_m * np.cos(heading), out[-1][1] + step_m * np.sin(heading))
        if shapely.contains_xy(inner, *p):
            out.append((float(p[0]), float(p[1])))
        else:
            heading += np.pi / 2
    return out


def _rings_agree(polygon: Polygon, points, rng: np.random.Generator | None = None) -> int:
    """Casts along `points` with culling on (each from the last one's guess, or a random
    guess with `rng`) and off; asserts identical rings; returns the samples culled."""
    walls = visibility.walls_of(polygon)
    culled = 0
    real = visibility._nearest_distance

    def counting(walls, c):
        nonlocal culled
        culled += 1
        return real(walls, c)

    guess = None
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(visibility, "_nearest_distance", counting)
        for q in points:
            exact, _ = visibility.visibility_ring(walls, q)
            if rng is not None:
                k = len(walls.vertices)
                guess = visibility.Guess(rng.integers(-1, len(walls.a), k), rng.integers(-1, len(walls.a), k))
            with pytest.MonkeyPatch.context() as cull:
                cull.setattr(visibility, "CULL_PAIRS_PER_RAY", 0)
                cull.setattr(visibility, "RETRY_MIN_SHARE", 0)
                cull.setattr(visibility, "CLOSE_WALLS", 2)  # small floors are culled too
                cull.setattr(visibility, "LEVEL_WALLS", 2)
                ring, guess = visibility.visibility_ring(walls, q, guess)
            assert np.array_equal(ring, exact), q
    return culled


@pytest.mark.parametrize(
    "floor", [corridor_office(24), corridor_office(8, loop=True), warehouse()], ids=lambda f: f.name
)
def test_culled_rings_equal_the_exhaustive_ones_on_offices_and_a_warehouse(floor):
    points = _walk(floor.polygon, 120, 0)
    assert _rings_agree(floor.polygon, points) == len(points) - 1  # every view but the first was culled
    _rings_agree(floor.polygon, points[:30], np.random.default_rng(1))  # wrong guesses change nothing


def test_culled_rings_match_every_ray_against_every_wall():
    """The rays of a culled cast meet the walls brute force finds (offices have no ties)."""
    polygon = corridor_office(16).polygon
    walls = visibility.walls_of(polygon)
    guess = None
    seen = []
    real = visibility._nearest_hit

    def both(walls, qx, qy, dx, dy, tried=None, wall_angles=None):
        seg = real(walls, qx, qy, dx, dy, tried, wall_angles)
        seen.append(np.array_equal(seg, every_wall(walls, qx, qy, dx, dy)))
        return seg

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(visibility, "_nearest_hit", both)
        patch.setattr(visibility, "CULL_PAIRS_PER_RAY", 0)
        for q in _walk(polygon, 60, 2):
            _, guess = visibility.visibility_ring(walls, q, guess)
    assert len(seen) == 60 and all(seen)


def test_culling_pairs_far_fewer_rays_with_walls_on_a_long_corridor():
    polygon = corridor_office(48).polygon
    walls = visibility.walls_of(polygon)
    points = _walk(polygon, 40, 3)
    pairs = [0, 0]
    real = visibility._ranges

    def counting(starts, ends, k):
        out = real(starts, ends)
        pairs[k] += len(out)
        return out

    for k, cull in enumerate((False, True)):
        guess = None
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(visibility, "_ranges", lambda s, e, k=k: counting(s, e, k))
            for q in points:
                _, guess = visibility.visibility_ring(walls, q, guess if cull else None)
    assert pairs[1] < pairs[0] / 3


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_culled_rings_equal_the_exhaustive_ones_on_the_catalogue(name):
    polygon = STANDARD_FLOORS[name]().polygon
    _rings_agree(polygon, _walk(polygon, 40, 4, step_m=0.15))


@settings(max_examples=30, deadline=None, derandomize=True)
@given(grid_rings, st.integers(0, 3))
def test_culled_rings_equal_the_exhaustive_ones_on_fuzzed_floors(ring, seed):
    """Near-valid floors from the floor fuzzer's grid (vertices that coincide, line up), and
    viewpoints on the grid's lines (rays through vertices, walls seen edge-on)."""
    polygon = grid_floor(ring, 2.0)
    if polygon is None:
        return
    points = _walk(polygon, 25, seed, step_m=0.2)
    on_lines = [(float(round(x)), y) for x, y in points] + [(x, float(round(y))) for x, y in points]
    points += [p for p in on_lines if shapely.contains_xy(polygon.buffer(-1e-6), *p)]
    _rings_agree(polygon, points)
    _rings_agree(polygon, points[:10], np.random.default_rng(seed))
