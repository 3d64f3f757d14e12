"""The verifier's sensor range and the planner's agree on the same geometry: a cell counts as
seen when its centre is in sight and within R of the drone's centre; the planner sees the same
but for a band of at most R (1 - RANGE_INNER) at the rim (its range disk is an inscribed
polygon), so all it calls seen the verifier sees too."""

import numpy as np
import pytest
import shapely
from shapely.geometry import Point
from verifier_helpers import l_corridor, pillar_room, three_room_corridor

from planner.geometry.visibility import RANGE_INNER
from planner.search.space import Space
from planner.verifier.raster import build_raster
from planner.verifier.visibility import visible_block, walls_of

FLOORS = {"L": l_corridor, "pillar": pillar_room, "rooms": three_room_corridor}


@pytest.mark.parametrize("range_m", [1.0, 2.5, 4.0])
@pytest.mark.parametrize("name", FLOORS)
def test_verifier_and_planner_see_the_same_cells_within_range(name, range_m):
    poly = FLOORS[name]().polygon
    raster = build_raster(poly, 0.1)
    walls = walls_of(poly)
    space = Space(poly, range_m)
    rng = np.random.default_rng(7)
    inner = poly.buffer(-0.3)
    checked = 0
    while checked < 5:
        q = (float(rng.uniform(*inner.bounds[0::2])), float(rng.uniform(*inner.bounds[1::2])))
        if not inner.contains(Point(q)):
            continue
        checked += 1
        seen = raster.cells_mask([visible_block(raster, walls, q, range_m)[0]])[:-1]
        d = np.hypot(raster.x - q[0], raster.y - q[1])
        assert d[seen].max() <= range_m  # the verifier: within R of the drone's centre, inclusive
        view = space.view(q)
        # Up to a hair (float error at the polygon's edge), what the planner sees the verifier sees ...
        planner_seen = shapely.contains_xy(view.buffer(-1e-6), raster.x, raster.y)
        assert not (planner_seen & ~seen).any()
        # ... and the verifier sees no more than that but for the band at the rim (or a cell
        # whose sight line grazes a wall vertex exactly).
        band = range_m * (1 - RANGE_INNER) + 1e-6
        beyond = seen & ~shapely.contains_xy(view.buffer(band), raster.x, raster.y)
        assert beyond.sum() <= 2
        rim = seen & ~planner_seen
        assert (d[rim] >= range_m * RANGE_INNER - 1e-6).sum() >= rim.sum() - 2
