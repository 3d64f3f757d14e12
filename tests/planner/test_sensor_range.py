"""A limited sensor range: views, shadows, range events, critical points and one-drone plans,
each checked against geometric facts and the independent verifier at the same range."""

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

from planner.critical_points import CriticalKind, critical_points, unseen_from, unseen_regions
from planner.errors import NoPlanError
from planner.floors.catalogue import comb, convex_room, l_corridor, zigzag
from planner.floors.flyable import flyable_space
from planner.planning import PlanOptions, make_plan
from planner.shadows import Space, apply, move_relation, shadow_at
from planner.structures import floor_structures
from planner.surveillance import SurveillanceGraph
from planner.verifier import verify_plan
from planner.visibility import RANGE_INNER, unseen_part, visibility_polygon


def _points(poly, n, seed=0):
    rng = np.random.default_rng(seed)
    inner = poly.buffer(-0.3)
    x0, y0, x1, y1 = inner.bounds
    out = []
    while len(out) < n:
        p = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
        if inner.contains(Point(p)):
            out.append(p)
    return out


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


def test_shadow_structure_changes_only_at_range_events_in_a_convex_room():
    """No sight events in a convex room: between two consecutive range events, the number of
    shadow components stays the same."""
    space = Space(convex_room(10.0, 3.0).polygon, 2.0)
    p0, p1 = np.array([0.5, 0.4]), np.array([9.3, 2.5])
    events = space.events_along(p0, p1)
    assert len(events) >= 4
    bounds = np.concatenate([[0.0], events, [1.0]])
    for lo, hi in zip(bounds, bounds[1:]):
        if hi - lo < 1e-3:
            continue
        counts = {len(shadow_at(space, [p0 + t * (p1 - p0)]).components) for t in np.linspace(lo, hi, 7)[1:-1]}
        assert len(counts) == 1, (lo, hi, counts)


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
