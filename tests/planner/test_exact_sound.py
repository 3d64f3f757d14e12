"""The exact search is sound: every plan it returns verifies, for points (M = 0) and for drones
anywhere within M = 0.3 m of their route."""

from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from planner.errors import NoPlanError
from planner.floors.families import FAMILIES, simple_floor
from planner.floors.floorplan import Floor, load_floor
from planner.geometry.robust import nominal_clearance_m
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.search.moves import Apart
from planner.search.space import Space
from planner.single_drone import plan_exact
from planner.verifier import verify_plan
from planner.verifier.checker import space_of
from planner.verifier.robust_views import Sight, robust_block

DATA = Path(__file__).parent / "data"
SEEDS = (0, 1)
# Floors whose plans failed verification before (a 12-gon error polygon round the error disk,
# no `Apart`, nominal positions M from the walls).
KNOWN = {0.0: (), 0.3: (("c_shape", 4), ("spiral", 3), ("comb", 2), ("zigzag", 2))}


def _verified(floor: Floor, error_m: float = 0.0) -> bool | None:
    """Whether the exact search's plan verifies at its M (None: no plan)."""
    try:
        route = plan_exact(floor, clearance_m=nominal_clearance_m(0.3, error_m), position_error_m=error_m)
    except NoPlanError:
        return None
    waypoints = tuple(Waypoint(x, y) for x, y in route.waypoints)
    plan = Plan(environment=floor, drones=(DronePlan("d1", waypoints),), position_error_m=error_m)
    return verify_plan(plan, seeds=()).cleared


def test_open_c_shape_plan_verifies():
    # Its old plan kept a clear pocket apart from a vanishing contaminated sliver by a seen
    # wedge that narrowed to nothing: 990 of 1,055 m2 contaminated at the verifier's cells.
    assert _verified(load_floor(DATA / "open-c-shape.json"))


@pytest.mark.parametrize("error_m", (0.0, 0.3))
@pytest.mark.parametrize("family", FAMILIES)
def test_every_plan_verifies(family, error_m):
    seeds = (SEEDS if error_m == 0.0 or family != "spiral" else SEEDS[:1]) + tuple(
        s for f, s in KNOWN[error_m] if f == family
    )
    outcomes = {seed: _verified(simple_floor(family, seed), error_m) for seed in seeds}
    assert False not in outcomes.values(), outcomes  # None: no plan, allowed
    assert error_m > 0.0 or all(outcomes.values()), outcomes  # every point plan found


def test_the_planner_counts_seen_only_what_the_verifier_sees():
    # A drone near the tip of a C: from the 12-gon round its error disk the planner saw 4 m2
    # along the outer wall that the verifier's 8-gon does not.
    floor = simple_floor("c_shape", 4)
    q = (-0.7544649109951173, 5.110495871163889)
    check = space_of(floor, None)
    block, _ = robust_block(check.raster, check.walls, q, Sight(None, 0.3))
    seen = check.raster.cells_mask([block])[:-1]
    planner_seen = shapely.contains_xy(Space(floor.polygon, None, 0.3).view(q), check.raster.x, check.raster.y)
    assert not (planner_seen & ~seen).any()


FLOOR = box(0, 0, 10, 10)


def test_apart_joins_across_a_thin_seen_strip_not_through_a_wall():
    apart = Apart(FLOOR, 0.1)
    left, right = box(1, 1, 4, 4), box(4.05, 1, 7, 4)
    assert apart.joins(left, right)
    assert not apart.joins(left, box(4.2, 1, 7, 4))
    walled = Apart(Polygon([(0, 0), (10, 0), (10, 10), (4.04, 10), (4.04, 2), (4.01, 2), (4.01, 10), (0, 10)]), 0.1)
    assert not walled.joins(box(1, 3, 4.01, 4), box(4.04, 3, 7, 4))  # a 3 cm wall between them
    assert walled.joins(box(1, 1, 4, 1.5), box(4.05, 1, 7, 1.5))  # below the wall's end


def _wedge(apex, from_deg: float, to_deg: float) -> Polygon:
    """A 1 m triangle at `apex` between two directions (degrees)."""
    ends = [(apex[0] + np.cos(np.radians(a)), apex[1] + np.sin(np.radians(a))) for a in (from_deg, to_deg)]
    return Polygon([apex, *ends])


def test_apart_joins_shadows_meeting_at_a_corner_only_across_a_narrow_wedge():
    # An L: the wall fills the quadrant up and left of the reflex corner (5, 5).
    apart = Apart(Polygon([(0, 0), (10, 0), (10, 10), (5, 10), (5, 5), (0, 5)]), 0.1)
    v = (5.0, 5.0)
    # One beside each wall: the seen wedge between them spans 268 degrees, the wall 90.
    assert not apart.joins(_wedge(v, 180, 181), _wedge(v, 89, 90))
    assert apart.joins(_wedge(v, -60, -50), _wedge(v, -45, -35))  # a 5 degree seen wedge
