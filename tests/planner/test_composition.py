"""Composed plans for floors of rooms behind doors: the decomposition, the views it culls, the
check that proves a route, and composed plans verified independently."""

import math
import random

import pytest
import shapely

from planner.composition import CompositionFailed, _Check
from planner.floors.buildings import corridor_office, warehouse
from planner.floors.catalogue import comb, convex_room
from planner.floors.flyable import flyable_space
from planner.planning import PlanOptions, make_plan
from planner.regions import decompose
from planner.shadows import Space
from planner.single_drone import plan_composed, plan_exact
from planner.verifier import verify_plan
from planner.views import ViewCache
from planner.visibility import visibility_polygon


def _regions(floor, clearance_m=0.3):
    space = Space(floor.polygon)
    flyable = flyable_space(floor, clearance_m).reachable
    return space, flyable, decompose(space, flyable, clearance_m)


def test_generated_offices_have_the_issue_figures():
    office = corridor_office(96)
    assert not office.holes
    assert 1_600 < office.polygon.area < 2_000
    assert 750 < len(office.outer) < 850
    loop = corridor_office(48, loop=True)
    assert len(loop.holes) == 1
    assert len(warehouse().holes) == 20
    with pytest.raises(ValueError):
        corridor_office(6, loop=True)


def test_an_office_splits_into_its_rooms_and_the_corridor():
    space, flyable, regions = _regions(corridor_office(8))
    assert len(regions.rooms) == 8
    # each room is its 3.5 x 4 m box plus the 0.9 x 0.2 m door passage
    assert all(math.isclose(r.polygon.area, 3.5 * 4 + 0.9 * 0.2) for r in regions.rooms)
    assert math.isclose(regions.core.area, 2.0 * (4 * 3.7 + 0.2))
    for room in regions.rooms:
        assert room.polygon.contains(shapely.Point(room.door_point))
        assert not room.polygon.contains(shapely.Point(room.outside_point))
        assert flyable.contains(shapely.Point(room.door_point)) and flyable.contains(shapely.Point(room.outside_point))


def test_bays_of_a_comb_are_rooms_and_a_convex_room_has_none():
    assert len(_regions(comb())[2].rooms) == 4
    assert _regions(convex_room())[2].rooms == ()


def test_culled_views_equal_full_views():
    floor = corridor_office(16)
    space, _, regions = _regions(floor)
    views = ViewCache(space, regions)
    rng = random.Random(3)
    inner = floor.polygon.buffer(-0.3)
    minx, miny, maxx, maxy = inner.bounds
    points = [r.door_point for r in regions.rooms[:4]] + [r.outside_point for r in regions.rooms[:4]]
    while len(points) < 30:
        p = (rng.uniform(minx, maxx), rng.uniform(miny, maxy))
        if inner.contains(shapely.Point(p)):
            points.append(p)
    for p in points:
        full = visibility_polygon(space.walls, p)
        assert views.view(p).symmetric_difference(full).area < 1e-9, p


def test_the_check_rejects_a_route_that_leaves_rooms_behind():
    floor = corridor_office(8)
    space, _, regions = _regions(floor)
    check = _Check(space, regions, ViewCache(space, regions), None)
    # along the corridor only: every room keeps contamination
    corridor = [(0.5, 1.0), (14.5, 1.0)]
    state = check.follow(corridor, check.start(corridor[0]))
    assert len(state.dirty) == 8
    # into one room and out, then leave it for the far end: the room stays clear while the
    # corridor is seen, and the others stay contaminated
    room = regions.rooms[0]
    state = check.follow([room.outside_point, room.door_point, room.outside_point], check.start(room.outside_point))
    assert 0 not in state.dirty and len(state.dirty) == 7


@pytest.mark.parametrize("rooms", [8, 16])
def test_composed_offices_verify_and_are_no_longer_than_the_exact_plan(rooms):
    floor = corridor_office(rooms)
    composed = plan_composed(floor, Space(floor.polygon), 0.3, None, None)
    assert composed.composed is not None and composed.composed.rooms == rooms
    outcome = make_plan(floor, PlanOptions(time_limit_s=600))
    assert verify_plan(outcome.plan).cleared
    if rooms == 8:  # the exact search takes about 8 s here (minutes from 16 rooms on)
        exact = plan_exact(floor)
        assert composed.length_m <= 1.15 * exact.length_m


def test_composition_refuses_floors_with_holes():
    floor = corridor_office(8, loop=True)
    with pytest.raises(CompositionFailed):
        plan_composed(floor, Space(floor.polygon), 0.3, None, None)


def test_a_given_start_is_where_the_composed_plan_starts():
    floor = corridor_office(16)
    outcome = make_plan(floor, PlanOptions(start=(20.0, 1.0), time_limit_s=600))
    assert outcome.plan.drones[0].waypoints[0].x == 20.0
    assert verify_plan(outcome.plan).cleared


def test_composed_plans_honour_a_sensor_range():
    """Rooms seen from their doors at 4.5 m: the composed route verifies at that range. At
    3.5 m the drone in a room no longer sees across the corridor, so every tour lets a cleared
    room be contaminated again: the composition refuses (the exact search takes over), and the
    route composed for unlimited sight does not clear at 3.5 m."""
    from planner.plan_file import DronePlan, Plan, Waypoint

    floor = corridor_office(16)

    def flown(route, range_m):
        drone = DronePlan("d1", tuple(Waypoint(x, y) for x, y in route.waypoints))
        return verify_plan(Plan(floor, (drone,), sensor_range_m=range_m)).cleared

    assert flown(plan_composed(floor, Space(floor.polygon, 4.5), 0.3, None, None), 4.5)
    with pytest.raises(CompositionFailed):
        plan_composed(floor, Space(floor.polygon, 3.5), 0.3, None, None)
    assert not flown(plan_composed(floor, Space(floor.polygon), 0.3, None, None), 3.5)
