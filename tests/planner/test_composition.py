"""Composed plans for floors of rooms behind doors: the decomposition, the views it culls, the
check that proves a route, and composed plans verified independently."""

import math
import random

import pytest
import shapely

from planner.composed.composition import CompositionFailed
from planner.composed.regions import Regions, decompose
from planner.composed.route_check import MAX_BISECTIONS, MIN_AREA_M2, RouteCheck
from planner.composed.views import ViewCache
from planner.floors.catalogue import comb, convex_room
from planner.floors.floorplan import load_floor
from planner.floors.flyable import flyable_space
from planner.floors.generated import corridor_office, warehouse
from planner.geometry.visibility import SEEN_SNAP_M, visibility_polygon, walls_in_square
from planner.planning import PlanOptions, make_plan
from planner.search.space import Space
from planner.single_drone import VIEW_WINDOW_M, ComposedPlan, plan_composed, plan_exact
from planner.verifier import verify_plan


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
    """Culled at the doors, with or without a window, a view is the one cast against every wall."""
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
    windowed = ViewCache(space, regions, window_m=5.0)
    for p in points:
        full = visibility_polygon(space.walls, p)
        assert views.view(p).symmetric_difference(full).area < 1e-9, p
        clipped = visibility_polygon(walls_in_square(space.walls, p, 5.0), p)  # every wall, in the window
        assert windowed.view(p).symmetric_difference(clipped).area < 1e-9, p


@pytest.mark.parametrize("window_m", [15.0, None])
def test_views_just_beside_a_door_are_the_views_against_every_wall(window_m):
    """2 cm either side of a door's line the cone through the door is almost a half-plane; the
    walls it meets are still all kept. (Its far side was one chord from ray to ray, which passed
    a few metres away and left out the walls beyond: windowed views saw through them, up to
    370 m2 too much on this 180 m2 floor, and rays without a window escaped the floor.)"""
    floor = corridor_office(10, door_m=1.5)
    space, _, regions = _regions(floor)
    views = ViewCache(space, regions, window_m=window_m)
    for room in regions.rooms:
        (ax, ay), (bx, by) = room.door
        normal = (ay - by, bx - ax)
        scale = 0.02 / math.hypot(*normal)
        for side in (-1, 1):
            p = ((ax + bx) / 2 + side * scale * normal[0], (ay + by) / 2 + side * scale * normal[1])
            walls = space.walls if window_m is None else walls_in_square(space.walls, p, window_m)
            assert views.view(p).symmetric_difference(visibility_polygon(walls, p)).area < 1e-9, p


def test_the_check_rejects_a_tour_that_skips_a_room(office_10_path):
    """The composed tour of ten rooms behind 1.5 m doors, less its visit to any one room, leaves
    that room contaminated (the check with the 15 m window once cleared room 7 unvisited, from the
    views of bisection points beside a door)."""
    floor = load_floor(office_10_path)
    space, _, regions = _regions(floor)
    route = plan_composed(floor, space, 0.3, None, None).waypoints
    check = RouteCheck(space, regions, ViewCache(space, regions, window_m=VIEW_WINDOW_M), None)
    assert len(regions.rooms) == 10
    for k, room in enumerate(regions.rooms):
        inside = room.polygon.buffer(0.05)
        skipped = [p for p in route if not inside.contains(shapely.Point(p))]
        assert k in check.follow(skipped, check.start(skipped[0])).dirty, k


def test_the_check_rejects_a_route_that_leaves_rooms_behind():
    floor = corridor_office(8)
    space, _, regions = _regions(floor)
    check = RouteCheck(space, regions, ViewCache(space, regions), None)
    # along the corridor only: every room keeps contamination
    corridor = [(0.5, 1.0), (14.5, 1.0)]
    state = check.follow(corridor, check.start(corridor[0]))
    assert len(state.dirty) == 8
    # into one room and out, then leave it for the far end: the room stays clear while the
    # corridor is seen, and the others stay contaminated
    room = regions.rooms[0]
    state = check.follow([room.outside_point, room.door_point, room.outside_point], check.start(room.outside_point))
    assert 0 not in state.dirty and len(state.dirty) == 7


def _whole_floor_step(space, views, contaminated, q, q2):
    """The rule over the whole floor at once: the components of F minus (V(q) and V(q')) that
    meet C, minus V(q')."""
    seen = views.view(q).intersection(views.view(q2)).buffer(SEEN_SNAP_M, quad_segs=1)
    passable = [g for g in shapely.get_parts(space.free.difference(seen)) if g.area > MIN_AREA_M2]
    reached = [g for g in passable if g.intersection(contaminated).area > MIN_AREA_M2]
    return shapely.union_all(reached).difference(views.snapped(q2))


def _dirty(rooms, contaminated):
    return {k for k, r in enumerate(rooms) if r.polygon.intersection(contaminated).area > 2 * MIN_AREA_M2}


@pytest.mark.parametrize(("rooms", "cell_m", "seed"), [(16, 4.0, 1), (16, 2.5, 2), (24, 6.0, 3)])
def test_the_tiled_check_finds_what_the_whole_floor_rule_finds(rooms, cell_m, seed):
    """Step by step along a composed route and along random flights (which let rooms be
    contaminated again), the tiled check's contamination is the whole-floor rule's: the same
    rooms contaminated, the same area, and wherever one says clear, so does the other."""
    floor = corridor_office(rooms)
    space, flyable, regions = _regions(floor)
    views = ViewCache(space, regions, window_m=15.0)
    check = RouteCheck(space, regions, views, None, cell_m)
    rng = random.Random(seed)
    minx, miny, maxx, maxy = flyable.bounds
    wander = [regions.rooms[0].door_point]
    while len(wander) < 14:
        p = (rng.uniform(minx, maxx), rng.uniform(miny, maxy))
        if flyable.covers(shapely.LineString([wander[-1], p])):
            wander.append(p)
    composed = list(plan_composed(floor, space, 0.3, None, None).waypoints)
    for route in (wander, composed):
        state = check.start(route[0])
        whole = space.free.difference(views.snapped(route[0]))
        for q, q2 in zip(route, route[1:]):
            state = check._step(q, q2, state, MAX_BISECTIONS)  # one step, not bisected
            whole = _whole_floor_step(space, views, whole, q, q2)
            assert state.area == pytest.approx(whole.area, abs=1e-3)
            assert state.dirty == _dirty(regions.rooms, whole)
        assert (state.area <= MIN_AREA_M2) == (whole.area <= MIN_AREA_M2)
    assert state.area <= MIN_AREA_M2  # the composed route clears
    assert check.follow(wander, check.start(wander[0])).dirty  # the random one does not


@pytest.mark.parametrize("held", ["tile", "piece"])
def test_a_contaminated_area_cut_in_two_by_a_view_stays_contaminated_on_both_sides(held):
    """A drone in a niche off a 20 m corridor sees a band across it: a contaminated tile or
    piece spanning the corridor is cut in two, and its representative point (x = 10) tells only
    the far side; the near side (x < 4) must stay contaminated too, as the whole-floor rule says."""
    corridor = shapely.box(0, 0, 20, 2)
    space = Space(corridor.union(shapely.box(3, -1.5, 5, 0)))
    regions = Regions((), space.free)
    views = ViewCache(space, regions)
    check = RouteCheck(space, regions, views, None, cell_m=50.0)  # one tile: the whole floor
    q = (4.0, -1.2)
    state = check._state(frozenset([0]), []) if held == "tile" else check._state(frozenset(), [corridor])
    after = check._step(q, q, state, MAX_BISECTIONS)
    whole = _whole_floor_step(space, views, space.free if held == "tile" else corridor, q, q)
    sides = sorted(shapely.get_parts(whole), key=lambda g: g.centroid.x)
    assert len(sides) == 2 and sides[0].bounds[2] < 4.0 < sides[1].bounds[0]  # the scene is as described
    assert views.view(q).disjoint(shapely.Point(10, 1))
    assert after.area == pytest.approx(whole.area, abs=1e-3)


@pytest.mark.parametrize("rooms", [8, 16])
def test_composed_offices_verify_and_are_no_longer_than_the_exact_plan(rooms):
    floor = corridor_office(rooms)
    composed = plan_composed(floor, Space(floor.polygon), 0.3, None, None)
    assert isinstance(composed, ComposedPlan) and composed.route.rooms == rooms
    outcome = make_plan(floor, PlanOptions(time_limit_s=600))
    assert verify_plan(outcome.plan).cleared
    # its own result: the route composed and checked, no stand-in G_v or G_s search
    assert isinstance(outcome.route, ComposedPlan) and outcome.route.waypoints == composed.waypoints
    assert outcome.debug["composed_route"]["rooms"] == rooms and "visibility_graph" not in outcome.debug
    assert [(p["x"], p["y"]) for p in outcome.debug["critical_points"]] == [
        (round(x, 4), round(y, 4)) for x, y in composed.waypoints
    ]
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
