"""A limited sensor range: views, shadows, range events, critical points and one-drone plans,
each checked against geometric facts and the independent verifier at the same range."""

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

from planner.composed.structures import floor_structures
from planner.errors import NoPlanError
from planner.floors.catalogue import comb, convex_room, l_corridor, zigzag
from planner.floors.flyable import flyable_space
from planner.geometry.visibility import RANGE_INNER, range_disk, unseen_part, visibility_polygon
from planner.planning import PlanOptions, make_plan
from planner.search.critical_points import CriticalKind, critical_points, unseen_from, unseen_regions
from planner.search.moves import apply, move_relation
from planner.search.shadows import shadow_at
from planner.search.space import Space
from planner.search.surveillance import SurveillanceGraph
from planner.verifier import verify_plan


def _points(poly, n, seed=0):
    """`n` points of `poly` at least 0.3 m from its walls, picked at random among a 0.17 m grid's."""
    x0, y0, x1, y1 = poly.bounds
    xs, ys = np.meshgrid(np.arange(x0 + 0.01, x1, 0.17), np.arange(y0 + 0.02, y1, 0.17))
    grid = np.column_stack([xs.ravel(), ys.ravel()])
    grid = grid[shapely.contains_xy(poly.buffer(-0.3), grid[:, 0], grid[:, 1])]
    picks = np.random.default_rng(seed).choice(len(grid), n, replace=False)
    return [(float(x), float(y)) for x, y in grid[picks]]


@pytest.mark.parametrize("floor", [l_corridor(), comb(), zigzag()], ids=lambda f: f.name)
def test_a_ranged_view_is_the_sight_view_within_range(floor):
    space = Space(floor.polygon, 2.0)
    for p in _points(floor.polygon, 8):
        view = space.view(p)
        sight = visibility_polygon(space.walls, p)
        disk = Point(p).buffer(2.0, quad_segs=64)
        assert view.difference(sight).area < 1e-9  # never sees more than the line of sight
        assert view.difference(disk).area < 1e-9  # nor beyond the range
        # ... and sees all that is in sight within R * RANGE_INNER (what the range polygon surely holds)
        assert sight.intersection(Point(p).buffer(2.0 * RANGE_INNER - 1e-6, quad_segs=64)).difference(view).area < 1e-6


@pytest.mark.parametrize("floor", [l_corridor(), comb(), zigzag()], ids=lambda f: f.name)
def test_ranged_shadow_and_view_tile_the_floor(floor):
    space = Space(floor.polygon, 1.5)
    for p in _points(floor.polygon, 6, seed=1):
        view = space.view(p)
        s = shadow_at(space, [p])
        assert sum(c.area for c in s.components) + view.area == pytest.approx(floor.polygon.area, abs=1e-4)
        assert all(c.intersection(view).area < 1e-6 for c in s.components)


def test_range_events_are_where_the_range_polygon_passes_a_reflex_vertex():
    """Each event lies where the L's inner corner is on the edge of the range polygon, and
    every time the corner enters or leaves the polygon along the move there is an event."""
    floor = l_corridor(8.0, 1.5)
    space = Space(floor.polygon, 2.0)
    corner = Point(1.5, 1.5)
    # into range along the east leg, out of it up the north leg, never at the far end
    for p0, p1, n in [((6.0, 0.75), (0.75, 0.75), 1), ((0.75, 0.75), (0.75, 7.0), 1), ((6.0, 0.75), (7.5, 1.0), 0)]:
        p0, p1 = np.asarray(p0), np.asarray(p1)
        assert len(_checked_range_events(space, corner, p0, p1)) == n


def _checked_range_events(space, corner, p0, p1):
    events = space.range_events_along(p0, p1)
    for t in events:
        rim = range_disk(tuple(p0 + t * (p1 - p0)), 2.0).exterior
        assert rim.distance(corner) < 1e-9
    ts = np.linspace(0.0, 1.0, 2001)
    inside = np.array([range_disk(tuple(p0 + t * (p1 - p0)), 2.0).contains(corner) for t in ts])
    flips = ts[1:][inside[1:] != inside[:-1]]
    assert len(flips) == len(events) and np.allclose(flips, events, atol=1e-3)
    return events


def test_sweeping_a_narrow_room_clears_it_and_a_wide_one_stays_contaminated():
    # 3 m wide, R 2 m: along the middle the disk spans the room, so what it leaves behind is clear.
    narrow = Space(convex_room(10.0, 3.0).polygon, 2.0)
    start, end = shadow_at(narrow, [(0.8, 1.5)]), shadow_at(narrow, [(9.2, 1.5)])
    assert len(start.components) == 1 and len(end.components) == 1
    assert apply(move_relation(narrow, start, end), start.all_mask) == 0
    # 10 m wide: the unseen floor round the disk is one piece all along, never cleared.
    wide = Space(convex_room(10.0, 10.0).polygon, 2.0)
    start, end = shadow_at(wide, [(1.0, 5.0)]), shadow_at(wide, [(9.0, 5.0)])
    assert apply(move_relation(wide, start, end), start.all_mask) == end.all_mask


def test_one_drone_cannot_clear_a_room_wider_than_twice_its_range():
    with pytest.raises(NoPlanError):
        make_plan(convex_room(5.0, 5.0), PlanOptions(drones=1, sensor_range_m=1.5))


@pytest.mark.parametrize(("floor", "range_m"), [(convex_room(10.0, 3.0), 2.0), (l_corridor(12.0), 3.0)])
def test_cover_points_see_every_point_within_range(floor, range_m):
    space = Space(floor.polygon, range_m)
    flyable = flyable_space(floor, 0.3).reachable
    cps = critical_points(space, flyable, 0.3)
    assert len(cps) > 1 and not any(c.kind is CriticalKind.KERNEL for c in cps)
    assert unseen_regions(unseen_from(space, cps)) == []


def test_kernel_point_only_when_everything_is_in_range():
    floor = convex_room(6.0, 4.0)
    flyable = flyable_space(floor, 0.3).reachable
    (k,) = critical_points(Space(floor.polygon, 4.0), flyable, 0.3)  # the diagonal is 7.2 m
    assert k.kind is CriticalKind.KERNEL
    assert Space(floor.polygon, 4.0).view(k.xy).area == pytest.approx(floor.polygon.area, abs=1e-6)
    assert len(critical_points(Space(floor.polygon, 3.0), flyable, 0.3)) > 1


@pytest.mark.parametrize(
    ("floor", "range_m"),
    [(convex_room(10.0, 3.0), 2.0), (l_corridor(), 2.0), (comb(), 2.5), (zigzag(), 1.5)],
    ids=lambda v: getattr(v, "name", v),
)
def test_one_drone_plans_verify_at_their_range(floor, range_m):
    outcome = make_plan(floor, PlanOptions(drones=1, sensor_range_m=range_m))
    plan = outcome.plan
    assert plan.sensor_range_m == range_m
    report = verify_plan(plan)
    assert report.cleared and report.sensor_range_m == range_m, [t.regions for t in report.timings]


def test_a_plan_for_unlimited_sight_does_not_clear_at_a_short_range():
    plan = make_plan(convex_room(10.0, 3.0), PlanOptions(drones=1)).plan
    assert len(plan.drones[0].waypoints) == 1  # one stop sees the whole room...
    from dataclasses import replace

    assert not verify_plan(replace(plan, sensor_range_m=2.0)).cleared  # ... but not within 2 m


@pytest.mark.parametrize(("floor", "range_m"), [(l_corridor(8.0, 1.5), 2.0), (comb(), 2.5)], ids=["l", "comb"])
def test_every_move_map_is_conservative_against_a_fine_sampling(floor, range_m):
    """G_v moves' label maps (range events and bisection) never call clear what the union
    rule over 1 cm steps calls contaminated."""
    fs = floor_structures(floor, 0.3, sensor_range_m=range_m)
    space = fs.space
    gs = SurveillanceGraph(space, fs.gv)
    for u, v in sorted(fs.gv.edges, key=lambda e: fs.gv.edges[e]["weight"])[:10]:
        p0, p1 = np.asarray(fs.xy(u)), np.asarray(fs.xy(v))
        mapped = apply(gs.relation(u, v), gs.shadow(u).all_mask)
        fine = _fine_contamination(space, p0, p1, step_m=0.01)
        end = gs.shadow(v)
        for j, comp in enumerate(end.components):
            if fine.intersection(comp).area > 1e-4:
                assert mapped >> j & 1, (u, v, j)


def _fine_contamination(space, p0, p1, *, step_m):
    """Contaminated region after the move, by the union rule over steps of `step_m`."""
    n = max(1, int(np.ceil(np.hypot(*(p1 - p0)) / step_m)))
    qs = [tuple(p0 + (p1 - p0) * k / n) for k in range(n + 1)]
    views = [space.view(q) for q in qs]
    cont = unseen_part(space.free, views[:1])
    for a, b in zip(views, views[1:]):
        passable = unseen_part(space.free, [a.intersection(b)])  # snapped, as the planner's views are
        parts = [g for g in shapely.get_parts(passable) if g.intersection(cont).area > 1e-9]
        cont = unseen_part(shapely.union_all(parts), [b]) if parts else shapely.Polygon()
    return cont
