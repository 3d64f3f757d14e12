"""The line sweep at a limited range (issue 27): a line of drones abreast, ceil(W / 2r) of them
across a hall W wide, splitting round racks and joining again, verified at its range; and the
range lower bound on shapes where it is known."""

import math

import pytest
from shapely import affinity

from planner.cooperation.line_sweep import line_sweep, range_lower_bound
from planner.floors import catalogue
from planner.floors.floorplan import floor_from_rings
from planner.plan_file import Plan
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan

SEEDS = (0, 1, 2)


def test_a_rack_hall_is_swept_by_ceil_w_over_2r_drones_abreast_and_verifies():
    """14 m wide, 20 m deep, two racks across it: at 4 m two drones abreast sweep it (the lower
    bound: it has holes), one each side of a rack between its ends; the static cover takes many."""
    floor = catalogue.rack_hall(14.0, 20.0, racks=2)
    outcome = make_plan(floor, PlanOptions(drones=None, sensor_range_m=4.0))
    plan = outcome.plan
    assert plan.stats["method"] == "line sweep"
    assert plan.stats["drones"] == math.ceil(14.0 / (2 * 4.0)) == plan.stats["drones_lower_bound"]
    assert plan.stats["drones_static_cover"] > 2 * plan.stats["drones"]
    # the line splits round the racks and joins again: at some waypoint the drones are on
    # opposite sides of a rack (x < 4 and x > 10), elsewhere both in the open width
    xs = [sorted(w.x for w in ws) for ws in zip(*(d.waypoints for d in plan.drones))]
    assert any(a < 4.0 and b > 10.0 for a, b in xs)
    report = verify_plan(plan, seeds=SEEDS)
    assert report.cleared and len(report.timings) == 1 + len(SEEDS)


def test_the_line_sweep_holds_under_a_position_error():
    """The same hall for drones anywhere within 0.3 m of their points: still two drones."""
    floor = catalogue.rack_hall(14.0, 20.0, racks=2)
    swept = line_sweep(floor, sensor_range_m=4.0, position_error_m=0.3, clearance_m=0.33)
    assert swept is not None and len(swept.drones) == 2
    plan = Plan(floor, swept.drones, sensor_range_m=4.0, position_error_m=0.3)
    assert verify_plan(plan, seeds=(1,)).cleared


def test_a_wider_hall_needs_more_drones_abreast():
    """22 m across the sweep at 4 m: ceil(22 / 8) = 3 drones (and the sweep picks the short way)."""
    floor = catalogue.convex_room(30.0, 22.0)
    swept = line_sweep(floor, sensor_range_m=4.0, position_error_m=0.0, clearance_m=0.3)
    assert swept is not None and len(swept.drones) == 3


@pytest.mark.parametrize(
    ("width_m", "depth_m", "range_m", "drones"),
    [(10.0, 3.0, 1.0, 2), (20.0, 14.0, 4.0, 2), (20.0, 14.0, 2.0, 4), (6.0, 6.0, 4.0, 1), (40.0, 17.0, 2.0, 5)],
)
def test_the_range_bound_of_a_rectangle_is_its_short_side_over_2r(width_m, depth_m, range_m, drones):
    bound = range_lower_bound(catalogue.convex_room(width_m, depth_m), range_m)
    assert bound.drones == drones == math.ceil(min(width_m, depth_m) / (2 * range_m))
    assert min(width_m, depth_m) - 0.02 <= bound.side_m <= min(width_m, depth_m)


def test_the_range_bound_finds_the_square_of_a_turned_room():
    """A 12 x 6 m room turned by 30 degrees holds a 6 m square along its own sides."""
    turned = affinity.rotate(catalogue.convex_room(12.0, 6.0).polygon, 30.0, origin=(0, 0))
    floor = floor_from_rings(turned.exterior.coords[:-1])
    bound = range_lower_bound(floor, 2.0)
    assert bound.side_m == pytest.approx(6.0, abs=0.02) and bound.drones == 2


def test_the_range_bound_square_keeps_off_holes():
    """An 8 m room with a 1 m pillar in the middle: the largest square beside it is 3.5 m."""
    bound = range_lower_bound(catalogue.pillar_room(8.0, 1.0), 1.0)
    assert bound.side_m == pytest.approx(3.5, abs=0.02) and bound.drones == 2


def test_the_range_bound_is_the_plans_lower_bound_and_says_why():
    """A 12 x 6 m room at 2 m: no hole, but a square of 6 m needs 2 drones; the plan says so,
    and two abreast sweep it."""
    plan = make_plan(catalogue.convex_room(12.0, 6.0), PlanOptions(drones=None, sensor_range_m=2.0)).plan
    assert plan.stats["drones_lower_bound"] == 2 == plan.stats["drones_range_lower_bound"]
    assert plan.stats["drones"] == 2 and plan.stats["method"] == "line sweep"
    assert "6.0 m square" in plan.stats["smaller_team"]
    assert verify_plan(plan, seeds=SEEDS).cleared
