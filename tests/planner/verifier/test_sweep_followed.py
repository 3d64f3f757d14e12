"""The sweep followed as the tracks grow (`Sweep`, what a live view uses) gives what one pass
over the whole tracks gives, however the points are split into calls."""

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon
from verifier_helpers import CELL_M, room_tour, three_room_corridor

from planner.verifier.contamination import Sweep, sweep
from planner.verifier.raster import build_raster
from planner.verifier.tracks import Track
from planner.verifier.visibility import walls_of


def _space():
    polygon = Polygon(three_room_corridor().outer, three_room_corridor().holes)
    shapely.prepare(polygon)
    return build_raster(polygon, CELL_M), walls_of(polygon)


def _tracks(rng) -> tuple[Track, ...]:
    """Two drones touring the rooms at uneven speeds, with reports at their own times."""
    out = []
    for drone, rooms in (("d1", (2.5, 7.0)), ("d2", (11.5,))):
        tour = np.array(room_tour(*rooms))
        t = np.cumsum(rng.uniform(0.3, 1.2, len(tour))) + rng.uniform(0, 0.2)
        out.append(Track(drone, tuple(float(v) for v in t), tuple((float(x), float(y)) for x, y in tour)))
    return tuple(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_following_in_pieces_matches_one_pass(seed):
    raster, walls = _space()
    rng = np.random.default_rng(seed)
    tracks = _tracks(rng)
    whole = sweep(raster, walls, tracks, step_m=CELL_M)
    follow = Sweep(raster, walls, len(tracks), step_m=CELL_M)
    points = sorted((t, i, xy) for i, tr in enumerate(tracks) for t, xy in zip(tr.t_s, tr.xy))
    areas = []
    last: dict[int, float] = {}
    for t, i, xy in points:  # in time order, as a journal brings them, following up to the frontier
        follow.add(i, t, xy)
        last[i] = t
        if len(last) == len(tracks):
            follow.advance(min(last.values()))
            if follow.contaminated is not None:
                areas.append(int(follow.contaminated.sum()))
    follow.advance()
    assert follow.cleared_at_s == whole.cleared_at_s
    assert follow.samples == whole.samples
    assert np.array_equal(follow.contaminated, whole.contaminated)
    assert areas[0] > 0 and len(set(areas)) >= 3  # it was followed along the way, not at the end only


def test_points_followed_cannot_change():
    raster, walls = _space()
    follow = Sweep(raster, walls, 1, step_m=CELL_M)
    follow.add(0, 0.0, (0.75, 0.75))
    follow.add(0, 1.0, (2.5, 0.75))
    follow.add(0, 1.0, (3.0, 0.75))  # the same time: replaces the point not yet followed
    follow.advance(0.5)
    assert follow.followed_s == 0.0
    follow.add(0, 2.0, (3.0, 1.0))
    follow.cut(1.0)  # drops the point at 2 s
    follow.advance()
    assert follow.followed_s == 1.0 and follow.end_s == 1.0
    with pytest.raises(ValueError, match="already followed"):
        follow.add(0, 0.5, (1.0, 0.75))
    with pytest.raises(ValueError, match="already followed"):
        follow.cut(0.5)
