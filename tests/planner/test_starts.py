"""Plans from starts all over the flyable space of every catalogue floor verify.

Starts are the convex corners of the flyable space (dead ends, bay ends, room corners: where a
drone needs the flyable space's own corners to get out, which sit on the lines of walls) and a
grid across it, thinned evenly to a few per floor so the suite stays quick. `python
tests/fuzz/run_fuzz.py --only starts` runs a dense grid.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from planner.errors import NoPlanError
from planner.floors.catalogue import STANDARD_FLOORS, comb, pillar_room, zigzag
from planner.floors.flyable import flyable_space
from planner.geometry.visibility import visible_area
from planner.planning import PlanOptions, make_plan
from planner.search.shadows import shadow_at
from planner.search.space import Space
from planner.verifier import verify_plan

INSET_M = 0.05  # starts this far inside the flyable space's boundary
PER_FLOOR = {"pillar_room": 4, "rack_hall": 3, "pinwheel": 3}  # team floors: each plan costs seconds
DEFAULT_PER_FLOOR = 10


def flyable_starts(floor, grid_m: float, clearance_m: float = 0.3) -> list[tuple[float, float]]:
    """The convex corners of the flyable space moved `INSET_M` inside, then a `grid_m` grid."""
    fly = flyable_space(floor, clearance_m).reachable
    inner = fly.buffer(-INSET_M, join_style="mitre")
    out = []
    for part in shapely.get_parts(inner.simplify(INSET_M)):
        for ring in (part.exterior, *part.interiors):
            pts = np.asarray(ring.coords)[:-1]
            d_in, d_out = pts - np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0) - pts
            turn = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
            convex = turn > 0 if ring.is_ccw else turn < 0
            out += [(float(x), float(y)) for x, y in pts[convex]]
    minx, miny, maxx, maxy = fly.bounds
    xs, ys = np.meshgrid(np.arange(minx + grid_m / 2, maxx, grid_m), np.arange(miny + grid_m / 2, maxy, grid_m))
    inside = shapely.contains_xy(inner, xs.ravel(), ys.ravel())
    out += [(float(x), float(y)) for x, y in zip(xs.ravel()[inside], ys.ravel()[inside])]
    return out


def thinned(points: list, k: int) -> list:
    if len(points) <= k:
        return points
    return [points[i] for i in np.linspace(0, len(points) - 1, k).round().astype(int)]


def _plan_verifies(floor, start) -> None:
    try:
        outcome = make_plan(floor, PlanOptions(drones=None, start=start, time_limit_s=120.0))
    except NoPlanError:  # then there is none from anywhere (narrow_door: its second room is unreachable)
        with pytest.raises(NoPlanError):
            make_plan(floor, PlanOptions(drones=None, time_limit_s=120.0))
        return
    report = verify_plan(outcome.plan, seeds=(0,))
    assert report.cleared, (start, [[(w.x, w.y) for w in d.waypoints] for d in outcome.plan.drones])


CASES = [
    (name, start)
    for name, make in STANDARD_FLOORS.items()
    for start in thinned(flyable_starts(make(), 2.0), PER_FLOOR.get(name, DEFAULT_PER_FLOOR))
]


@pytest.mark.parametrize(("name", "start"), CASES, ids=[f"{n}-{x:.2f},{y:.2f}" for n, (x, y) in CASES])
def test_plan_from_start_verifies(name, start):
    _plan_verifies(STANDARD_FLOORS[name](), start)


@pytest.mark.parametrize(
    ("floor", "start"),
    [
        (comb(), (2.1, 3.3)),  # deep in a bay: out through corners on the corridor's wall line
        (comb(), (1.75, 4.15)),  # the bay's dead-end corner
        (zigzag(width_m=2.0), (1.0, 1.0)),  # the reported floor: the first leg's dead end
        (pillar_room(), (3.15, 4.501)),  # beside the pillar: the flight to a guard post went through it
    ],
    ids=["comb-bay", "comb-bay-corner", "zigzag-2m-dead-end", "pillar-corner"],
)
def test_dead_end_starts(floor, start):
    """From a dead end the drone gets out through corners of the flyable space that lie on
    the lines of walls; from there each wall is seen edge-on and its corner is no gap, so the
    bays behind must still come out as shadow (they once came out as nothing). Beside the
    pillar, the static cover's first drone must fly round it to its post."""
    _plan_verifies(floor, start)


def test_shadow_seen_from_a_wall_line_is_not_empty():
    """From (2.295, 1.5), on the line of the corridor's wall y = 1.5, the three far bays are
    hidden: every wall corner there is seen edge-on, and once no gap was found the shadow
    was taken to be empty."""
    space = Space(comb().polygon)
    shadow = shadow_at(space, [(2.295, 1.5)])
    hidden = sum(c.area for c in shadow.components)
    assert hidden == pytest.approx(space.free.area - visible_area(space.walls, (2.295, 1.5)), rel=1e-6)
    assert hidden == pytest.approx(3 * 1.2 * 3.0, rel=1e-3)
