"""Single-drone planning: oracles, invariants on many floors, and every plan verified."""

import itertools
from pathlib import Path

import networkx as nx
import pytest
import shapely
from shapely.geometry import Point, Polygon

from planner.budget import Budget
from planner.errors import NoPlanError, PlanningTimeout
from planner.floors.catalogue import comb, convex_room, l_corridor, narrow_door, pillar_room, pinwheel, zigzag
from planner.floors.floorplan import load_floor
from planner.floors.flyable import flyable_space
from planner.planning import PlanOptions, make_plan
from planner.search import visibility_graph as visibility_graph_module
from planner.search.critical_points import CriticalKind, critical_points
from planner.search.moves import apply
from planner.search.shadows import shadow_at
from planner.search.space import Space
from planner.search.surveillance import SurveillanceGraph, search
from planner.search.visibility_graph import edges_cross_walls, visibility_graph
from planner.single_drone import plan_single_drone
from planner.verifier import verify_plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHARED = Path(__file__).resolve().parents[2] / ".." / "shared" / "floorplans" / "houseexpo"


def _verified(floor, **kw):
    outcome = make_plan(floor, PlanOptions(**kw))
    report = verify_plan(outcome.plan)
    assert report.cleared, [t.regions for t in report.timings]
    return outcome


def test_convex_room_one_position_no_motion():
    outcome = _verified(convex_room())
    assert len(outcome.plan.drones[0].waypoints) == 1
    assert outcome.plan.stats["path_length_m"] == 0


def test_star_shaped_l_needs_no_motion_and_sees_all_from_the_kernel():
    outcome = _verified(l_corridor())
    (wp,) = outcome.plan.drones[0].waypoints
    space = Space(l_corridor().polygon)
    assert shadow_at(space, [(wp.x, wp.y)]).components == ()


def test_a_repeated_vertex_leaves_the_kernel_as_it_was():
    """A room cut out of a floor may repeat a vertex: its zero-length edge once made NaN half-planes
    (a GEOSException from a 2 m range benchmark on office-1-04)."""
    floor = l_corridor()
    ring = list(floor.polygon.exterior.coords)
    twice = Polygon([*ring[:3], ring[2], *ring[3:]])
    flyable = flyable_space(floor, 0.3).reachable
    (k,) = critical_points(Space(twice), flyable, 0.3)
    assert k.kind is CriticalKind.KERNEL and Space(floor.polygon).view(k.xy).area == pytest.approx(floor.polygon.area)


@pytest.mark.parametrize("floor", [comb(), pillar_room(), zigzag()], ids=lambda f: f.name)
def test_a_repeated_vertex_hides_no_reflex_vertex(floor):
    rings = [list(floor.polygon.exterior.coords), *(list(h.coords) for h in floor.polygon.interiors)]
    twice = Polygon(
        [p for p in rings[0][:-1] for _ in (0, 1)], [[p for p in h[:-1] for _ in (0, 1)] for h in rings[1:]]
    )
    plain, doubled = Space(floor.polygon), Space(twice)
    assert len(doubled.reflex) == len(plain.reflex) > 0
    assert sorted(map(tuple, doubled.walls.a[doubled.reflex])) == sorted(map(tuple, plain.walls.a[plain.reflex]))


def test_l_corridor_from_one_end_flies_to_the_corner():
    floor = l_corridor(leg_m=8.0, width_m=1.5)
    outcome = _verified(floor, start=(7.0, 0.75))
    wps = outcome.plan.drones[0].waypoints
    assert (wps[0].x, wps[0].y) == (7.0, 0.75)
    last = (wps[-1].x, wps[-1].y)
    assert last[0] < 1.5 and last[1] < 1.5  # in the corner square, the only place seeing both legs
    assert 5.0 < outcome.plan.stats["path_length_m"] < 7.5


def test_pillar_room_has_no_single_drone_plan():
    with pytest.raises(NoPlanError, match="hole"):
        plan_single_drone(pillar_room())


def test_pillar_room_exhaustive_search_agrees():
    """The fact about holes, rederived: the full surveillance-graph search finds no clear state."""
    floor = pillar_room()
    fly = flyable_space(floor, 0.3).reachable
    space = Space(floor.polygon)
    cps, gv = visibility_graph(critical_points(space, fly, 0.3), fly)
    gs = SurveillanceGraph(space, gv)
    with pytest.raises(NoPlanError, match="states explored"):
        search(gs, list(gv.nodes))


def test_pinwheel_has_no_single_drone_plan():
    with pytest.raises(NoPlanError):
        plan_single_drone(pinwheel())


@pytest.mark.parametrize("floor", [comb(), zigzag()], ids=["comb", "zigzag"])
def test_branching_corridors_cleared_and_verified(floor):
    outcome = _verified(floor)
    assert len(outcome.plan.drones[0].waypoints) >= 2


def test_recontamination_needed(recontamination_floor_path):
    floor = load_floor(recontamination_floor_path)
    route = plan_single_drone(floor)
    gs = SurveillanceGraph(Space(floor.polygon), route.gv)
    with pytest.raises(NoPlanError):
        search(gs, list(route.gv.nodes), prune_recontamination=True)
    outcome = _verified(floor)
    # the plan found really lets a cleared area be contaminated again on the way
    gs = SurveillanceGraph(Space(floor.polygon), route.gv)
    path = route.result.path
    mask = gs.shadow(path[0]).all_mask
    regrown = False
    for u, v in zip(path, path[1:]):
        new = apply(gs.relation(u, v), mask)
        regrown |= gs.recontaminates(u, mask, v, new)
        mask = new
    assert mask == 0 and regrown
    assert outcome.plan.stats["path_length_m"] == pytest.approx(route.length_m, abs=1e-3)


def test_time_limit_raises():
    ticks = itertools.count()
    clock = lambda: next(ticks) * 1.0  # noqa: E731  every reading one second later
    floor = load_floor(EXAMPLES / "houseexpo" / "0a1b29dba355df2ab02630133187bfab.json")
    with pytest.raises(PlanningTimeout):
        plan_single_drone(floor, budget=Budget(clock, 5.0))


def _floors():
    floors = [comb(), zigzag(), l_corridor(), pinwheel()]
    floors += [load_floor(p) for p in sorted(EXAMPLES.glob("*/*.json"))]
    if SHARED.is_dir():
        floors += [load_floor(p) for p in sorted(SHARED.glob("*.json"))[:40:4]]
    return floors


@pytest.mark.parametrize("floor", _floors(), ids=lambda f: f.name[:14])
def test_invariants_cp_and_visibility_graph(floor):
    fly = flyable_space(floor, 0.3).reachable
    space = Space(floor.polygon)
    cps, gv = visibility_graph(critical_points(space, fly, 0.3), fly)
    shapely.prepare(fly)
    for p in cps:
        assert fly.covers(Point(p.xy)), p  # offsets (and added points) are flyable
        if p.kind is CriticalKind.REFLEX:
            assert floor.polygon.contains(Point(p.xy))
    assert edges_cross_walls(gv, floor.polygon) == []
    for i, j in gv.edges:
        assert fly.covers(shapely.LineString([cps[i].xy, cps[j].xy]))
    if len(cps) > 1 and not floor.holes:
        assert nx.is_connected(gv)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("houseexpo/*.json")), ids=lambda p: p.stem[:12])
def test_example_houses_planned_in_flyable_space_and_verified(path):
    floor = load_floor(path)
    try:
        outcome = make_plan(floor, PlanOptions())
    except NoPlanError:
        pytest.skip("needs more than one drone")
    fly = flyable_space(floor, 0.3).reachable
    wps = [(w.x, w.y) for w in outcome.plan.drones[0].waypoints]
    for a, b in zip(wps, wps[1:]):
        assert fly.covers(shapely.LineString([a, b]))
    assert fly.covers(Point(wps[0]))
    assert verify_plan(outcome.plan).cleared


@pytest.mark.parametrize(
    "make", [comb, lambda: narrow_door(0.65), lambda: load_floor(sorted(EXAMPLES.glob("houseexpo/0a1b*.json"))[0])]
)
def test_parts_of_g_v_joined_by_transit_routes_where_corners_are_too_many(make, monkeypatch):
    """On a floor with more points x flyable corners than are tried directly (a large building's
    level), G_v's parts are joined through the bends of transit routes: connected, every edge a
    flyable segment, the critical points first and unchanged."""
    floor = make()
    fly = flyable_space(floor, 0.3).reachable
    cps = critical_points(Space(floor.polygon), fly, 0.3)
    assert not nx.is_connected(visibility_graph_module._straight_graph(cps, fly))
    monkeypatch.setattr(visibility_graph_module, "MAX_CORNER_PAIRS", 0)
    monkeypatch.setattr(visibility_graph_module, "_near_graph", None)  # the corner pairs are not tried
    points, gv = visibility_graph(cps, fly)
    assert points[: len(cps)] == cps and len(points) > len(cps)
    assert all(p.kind is CriticalKind.VIA for p in points[len(cps) :])
    assert nx.is_connected(gv)
    for i, j in gv.edges:
        assert fly.covers(shapely.LineString([points[i].xy, points[j].xy]))


def test_best_views_bounded_by_nominal_views_are_the_exhaustive_search(monkeypatch):
    """Within a position error, cover points for what no critical point sees are searched among
    grid points in order of their nominal views' gain (which bounds the robust gain): the same
    points as trying every candidate, fewer robust views."""
    floor = narrow_door()
    fly = flyable_space(floor, 0.3).reachable
    robust = []
    monkeypatch.setattr(Space, "view", lambda self, p, _view=Space.view: robust.append(p) or _view(self, p))
    bounded = critical_points(Space(floor.polygon, None, 0.3), fly, 0.3)
    n_bounded, robust[:] = len(robust), []
    monkeypatch.setattr(Space, "nominal_view", lambda self, p: self.free)  # no bound: every candidate
    assert critical_points(Space(floor.polygon, None, 0.3), fly, 0.3) == bounded
    assert any(p.kind is CriticalKind.COVER for p in bounded)
    assert n_bounded < len(robust)
