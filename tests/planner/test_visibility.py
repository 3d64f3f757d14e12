"""Visibility polygons and shadow components against geometric facts."""

from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import GeometryCollection, Point, Polygon, box

from planner.floors.catalogue import STANDARD_FLOORS, convex_room, l_corridor, pillar_room
from planner.floors.floorplan import load_floor
from planner.geometry.visibility import Walls, overlay, ray_hits, vertex_sight, visibility_polygon, walls_in_square
from planner.search.shadows import shadow_at
from planner.search.space import Space

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _viewpoints(poly, n, seed=0):
    rng = np.random.default_rng(seed)
    inner = poly.buffer(-0.2)
    x0, y0, x1, y1 = inner.bounds
    out = []
    while len(out) < n:
        p = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        if inner.contains(Point(p)):
            out.append(p)
    return out


def test_convex_room_sees_everything():
    floor = convex_room()
    v = visibility_polygon(Walls(floor.polygon), (1.0, 1.0))
    assert v.area == pytest.approx(floor.polygon.area, rel=1e-9)
    assert shadow_at(Space(floor.polygon), [(1.0, 1.0)]).components == ()


def test_l_corridor_end_misses_other_leg():
    floor = l_corridor(leg_m=8.0, width_m=1.5)
    s = shadow_at(Space(floor.polygon), [(7.0, 0.75)])
    assert len(s.components) == 1
    (pocket,) = s.components
    assert pocket.contains(Point(0.75, 7.0))  # the far end of the other leg
    assert all(len(g) == 1 for g in s.gaps)  # one gap: the inner corner


def test_pillar_hides_one_region():
    floor = pillar_room()
    s = shadow_at(Space(floor.polygon), [(1.0, 1.0)])
    assert len(s.components) == 1
    assert s.components[0].contains(Point(7.5, 7.5))  # straight behind the pillar
    assert len(s.gaps[0]) == 2  # bounded by the rays past two pillar corners


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_visibility_inside_free_space_and_contains_viewpoint(name):
    floor = STANDARD_FLOORS[name]()
    walls = Walls(floor.polygon)
    for p in _viewpoints(floor.polygon, 15):
        v = visibility_polygon(walls, p)
        assert v.difference(floor.polygon).area < 1e-6
        assert v.buffer(1e-9).contains(Point(p))


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*/*.json")), ids=lambda p: p.stem[:12])
def test_shadow_plus_view_is_the_floor(path):
    floor = load_floor(path)
    space = Space(floor.polygon)
    for p in _viewpoints(floor.polygon, 5, seed=1):
        v = visibility_polygon(space.walls, p)
        s = shadow_at(space, [p])
        covered = sum(c.area for c in s.components) + v.area
        assert covered == pytest.approx(floor.polygon.area, abs=1e-4)
        for c in s.components:
            assert c.intersection(v).area < 1e-6


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("houseexpo/*.json")), ids=lambda p: p.stem[:12])
def test_direct_pockets_match_polygon_overlay(path, monkeypatch):
    """Pockets built from windows and wall chains equal F minus V computed by overlay."""
    import planner.search.shadows as shadows

    floor = load_floor(path)
    space = Space(floor.polygon)
    points = _viewpoints(floor.polygon.buffer(-0.3), 12, seed=2)
    direct = [shadow_at(space, [p]) for p in points]
    monkeypatch.setattr(shadows, "_pockets", lambda *a: None)
    overlay = [shadow_at(space, [p]) for p in points]
    for d, o in zip(direct, overlay):
        assert sum(c.area for c in d.components) == pytest.approx(sum(c.area for c in o.components), abs=1e-5)
        for c in d.components:  # each direct pocket lies in one overlay component
            assert max(c.intersection(g).area for g in o.components) == pytest.approx(c.area, rel=1e-6, abs=1e-7)
        assert all(len(g) == 1 for g in d.gaps)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("houseexpo/*.json")), ids=lambda p: p.stem[:12])
def test_pockets_next_to_visibility_events(path, monkeypatch):
    """Viewpoints a hair from event rays (near-collinear walls and vertices): the direct
    pockets still cover exactly the unseen area (a pocket lost there would be unsound)."""
    import planner.search.shadows as shadows

    floor = load_floor(path)
    space = Space(floor.polygon)
    inner = floor.polygon.buffer(-0.05)
    o, d, length = space.event_rays
    rng = np.random.default_rng(3)
    points = []
    for k in rng.permutation(len(o))[:60]:
        q = o[k] + d[k] * rng.uniform(0.05, 1.0) * length[k] + rng.choice([-1e-4, 1e-4]) * np.array([-d[k][1], d[k][0]])
        if inner.contains(Point(q)):
            points.append(tuple(q))
    direct = [sum(c.area for c in shadow_at(space, [p]).components) for p in points]
    monkeypatch.setattr(shadows, "_pockets", lambda *a: None)
    overlay = [sum(c.area for c in shadow_at(space, [p]).components) for p in points]
    assert len(points) > 10
    assert direct == pytest.approx(overlay, abs=1e-4)


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_walls_clipped_to_a_square_give_the_view_clipped_to_it(name):
    """What a sensor range (and a window) casts against: the walls inside a square round the
    viewpoint and its sides give exactly the view clipped to the square."""
    floor = STANDARD_FLOORS[name]()
    walls = Walls(floor.polygon)
    for half in (0.7, 2.0, 3.5):
        for p in _viewpoints(floor.polygon, 8, seed=2):
            square = shapely.box(p[0] - half, p[1] - half, p[0] + half, p[1] + half)
            want = visibility_polygon(walls, p).intersection(square)
            got = visibility_polygon(walls_in_square(walls, p, half), p)
            assert got.symmetric_difference(want).area < 1e-6, (p, half)  # up to the rays beside vertices


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_a_ray_per_distinct_angle_leaves_the_simplified_view_as_it_is(name):
    """Loose segments repeat every joint (the end of one, the start of the next): casting one
    ray per angle drops only repeated points, so the simplified view is the same, exactly."""
    floor = STANDARD_FLOORS[name]()
    walls = Walls(floor.polygon)
    for half in (0.7, 2.0, 50.0):
        for p in _viewpoints(floor.polygon, 8, seed=4):
            segments = walls_in_square(walls, p, half)
            raw = visibility_polygon(segments, p)
            once = visibility_polygon(segments, p, distinct=True)
            assert len(once.exterior.coords) < len(raw.exterior.coords)  # there were repeats
            assert shapely.simplify(once, 1e-9).equals_exact(shapely.simplify(raw, 1e-9), 0), (p, half)


def test_overlay_survives_what_geos_gives_up_on():
    """GEOS cannot intersect an empty polygon with a collection (what the range cover met on
    warehouse-1-13 at 2 m: an empty view against what was left to see); snap-rounded, it can."""
    rest = GeometryCollection([box(0, 0, 1, 1), box(2, 2, 3, 3)])
    with pytest.raises(shapely.errors.GEOSException):
        shapely.intersection(Polygon(), rest)
    assert overlay(shapely.intersection, Polygon(), rest).is_empty
    assert overlay(shapely.difference, rest, box(0, 0, 1, 1)).equals(box(2, 2, 3, 3))
    a, b = box(0, 0, 2, 2), Point(2, 2).buffer(1.0)
    assert overlay(shapely.intersection, a, b).equals(a.intersection(b))  # no failure: the plain overlay


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_one_cast_gives_the_vertex_hits_and_the_view_area(name):
    """`vertex_sight`: the hit along the ray through each wall vertex (what the gap test casts)
    and the area of the visibility polygon, from one cast."""
    space = Space(STANDARD_FLOORS[name]().polygon)
    for p in _viewpoints(space.free, 8, seed=3):
        hits, area = vertex_sight(space.walls, p)
        rel = space.walls.a - np.asarray(p)
        assert np.allclose(hits, ray_hits(space.walls, np.asarray(p), np.arctan2(rel[:, 1], rel[:, 0])), atol=1e-12)
        assert (hits <= np.hypot(rel[:, 0], rel[:, 1]) + 1e-9).all()  # no ray passes its vertex
        assert area == pytest.approx(visibility_polygon(space.walls, p).area, rel=1e-9)


@pytest.mark.parametrize("path", sorted((EXAMPLES / "houseexpo").glob("*.json"))[:2])
def test_the_corners_gaps_in_one_cast_are_each_corners_own(path):
    """The error polygon's corners are cast at together (`Space.corner_gaps`): the same gaps,
    grazing or not, as one cast per corner."""
    from planner.search.space import gaps_seen

    free = load_floor(path).polygon
    space = Space(free, position_error_m=0.3)
    for p in _viewpoints(free.buffer(-0.35), 5):
        gaps, strict = space.corner_gaps(p)
        per = [gaps_seen(space, v, grazing=True) for v in space.error_corners(p)]
        assert np.array_equal(gaps.vertex, np.concatenate([g.vertex for g in per]))
        assert np.array_equal(gaps.u, np.concatenate([g.u for g in per]))
        proper = np.concatenate([gaps_seen(space, v).vertex for v in space.error_corners(p)])
        assert np.array_equal(gaps.vertex[strict], proper)


def test_a_view_past_two_crossing_segments_reaches_their_crossing():
    # Two windows crossing in an X above the viewpoint: the view's edge rises to the crossing
    # (5, 5.5), above the chord between the windows' near ends.
    from planner.geometry.robust import crossings
    from planner.geometry.visibility import WallSegments

    box_a = np.array([(0, 0), (10, 0), (10, 10), (0, 10)], float)
    win_a = np.array([(3, 5), (3, 6)], float)
    win_b = np.array([(7, 6), (7, 5)], float)
    assert crossings(win_a, win_b).tolist() == [[5.0, 5.5]]
    sight = WallSegments(np.vstack([box_a, win_a]), np.vstack([np.roll(box_a, -1, axis=0), win_b]))
    view = visibility_polygon(sight, (5.0, 1.0), distinct=True, through=crossings(win_a, win_b))
    assert view.contains(Point(5.0, 5.4)) and not view.contains(Point(5.0, 5.6))


def _every_ray_view(walls, p):
    """The view by rays at every wall vertex and either side of it, hidden or not."""
    from planner.geometry.visibility import ANGLE_EPS_RAD, cast_rays

    rel = walls.a - np.asarray(p)
    base = np.arctan2(rel[:, 1], rel[:, 0])
    angles = np.concatenate([base - ANGLE_EPS_RAD, base, base + ANGLE_EPS_RAD])
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    dist = cast_rays(walls, np.asarray(p), d)[0]
    order = np.argsort(angles, kind="stable")
    return Polygon(np.asarray(p) + dist[order, None] * d[order])


@pytest.mark.parametrize(
    "path", sorted(EXAMPLES.glob("houseexpo/*.json")) + [None], ids=lambda p: "comb" if p is None else p.stem[:12]
)
def test_rays_beside_hidden_vertices_add_nothing(path):
    """Rays are cast beside a wall vertex only when it is in sight: the views are those of rays
    beside every vertex, while far fewer rays are cast on a floor of many rooms."""
    floor = STANDARD_FLOORS["comb"]() if path is None else load_floor(path)
    walls = Walls(floor.polygon)
    fewer = []
    for p in _viewpoints(floor.polygon, 12, seed=7):
        view, every = visibility_polygon(walls, p), _every_ray_view(walls, p)
        assert view.symmetric_difference(every).area <= 1e-9 * floor.polygon.area, p
        fewer.append(len(view.exterior.coords) < len(every.exterior.coords))
    assert any(fewer)  # some vertex was hidden from some viewpoint, and no ray cast beside it
