"""The verifier's local work gives exactly what the global work gives, sample by sample:
contamination that grows only from the cells seen at the last sample (not from every unseen
cell), and each ray's nearest wall found among the walls whose angular span holds it and
that it can reach from the walls tried first (not every wall), on catalogue, fuzz-like and
office floors, for one and two drones."""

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
from planner.verifier import contamination, visibility
from planner.verifier.contamination import sweep
from planner.verifier.raster import auto_cell_m, build_raster
from planner.verifier.tracks import Track


def _tracks(polygon: Polygon, drones: int, legs: int, seed: int) -> tuple[Track, ...]:
    """Random flights between points of the free space, each leg inside it."""
    rng = np.random.default_rng(seed)
    inner = polygon.buffer(-0.05)
    shapely.prepare(polygon)
    minx, miny, maxx, maxy = inner.bounds
    out = []
    for d in range(drones):
        pts: list[tuple[float, float]] = []
        while len(pts) < legs + 1:
            p = (float(rng.uniform(minx, maxx)), float(rng.uniform(miny, maxy)))
            if not inner.contains(shapely.Point(p)):
                continue
            if pts and not polygon.covers(shapely.LineString([pts[-1], p])):
                continue
            pts.append(p)
        t = np.cumsum(rng.uniform(0.5, 3.0, len(pts)))
        out.append(Track(f"d{d + 1}", tuple(float(v) for v in t), tuple(pts)))
    return tuple(out)


def _both(polygon: Polygon, tracks, cell_m: float, range_m: float | None = None):
    """(local, global) sweeps' masks after every step, and their outcomes."""
    raster = build_raster(polygon, cell_m)
    walls = visibility.walls_of(polygon)
    real_spread = contamination.spread
    runs = []
    for local in (True, False):
        steps: list[np.ndarray] = []

        def recording(c, passable, neighbours, entry=None, local=local, steps=steps):
            out = real_spread(c, passable, neighbours, entry=entry if local else None)
            steps.append(out & ~np.zeros_like(out))  # a copy: the sweep may clear cells in place
            return out

        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(contamination, "spread", recording)
            if local:  # cull rays with walls wherever a ray could be culled (not only on large floors)
                patch.setattr(visibility, "CULL_PAIRS_PER_RAY", 0)
                patch.setattr(visibility, "CLOSE_WALLS", 2)
            else:
                patch.setattr(visibility, "_nearest_hit", every_wall)
            outcome = sweep(raster, walls, tracks, step_m=cell_m, sensor_range_m=range_m)
        runs.append((steps, outcome))
    (steps_l, out_l), (steps_g, out_g) = runs
    assert len(steps_l) == len(steps_g)
    for a, b in zip(steps_l, steps_g):
        assert np.array_equal(a, b)
    assert out_l.samples == out_g.samples and out_l.cleared_at_s == out_g.cleared_at_s
    assert np.array_equal(out_l.contaminated, out_g.contaminated)
    return out_l


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_local_sweep_matches_the_global_one_on_the_catalogue(name):
    polygon = STANDARD_FLOORS[name]().polygon
    for drones, seed in ((1, 0), (2, 1)):
        _both(polygon, _tracks(polygon, drones, 4, seed), auto_cell_m(polygon) * 2)


def test_local_sweep_matches_the_global_one_on_offices_and_a_warehouse():
    """Floors with hundreds of walls, most of them far from each sample (at a range too)."""
    grew = 0
    for floor, rng in ((corridor_office(24), None), (corridor_office(8, loop=True), 3.0), (warehouse(), None)):
        polygon = floor.polygon
        outcome = _both(polygon, _tracks(polygon, 2, 5, 7), 0.3, rng)
        grew += int(outcome.contaminated.sum() > 0)
    assert grew  # some contamination stays: the sweeps were compared on growing contamination too


@settings(max_examples=25, deadline=None, derandomize=True)
@given(grid_rings, st.integers(0, 3))
def test_local_sweep_matches_the_global_one_on_fuzzed_floors(ring, seed):
    """Near-valid floors from the floor fuzzer's grid (vertices that coincide, line up)."""
    polygon = grid_floor(ring, 4.0)
    if polygon is None:
        return
    _both(polygon, _tracks(polygon, 1 + seed % 2, 3, seed), 0.2)
