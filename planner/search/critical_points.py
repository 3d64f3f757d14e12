"""Critical points CP: reflex vertices of the free space moved into the flyable space, plus
positions added where they are needed (a kernel point of a star-shaped floor, and points for
regions that no critical point sees).

With a sensor range R (`Space.sensor_range_m`) views end at R: a kernel point must also lie
within R of every wall vertex (then of every point of the floor), and a room wider than 2R gets
cover points inside it: flyable points of a grid R / 3 apart, and the same points moved to the
middle of the flyable space across them (`_centred`: a sweep down a room or a corridor keeps
its frontier only from there, the more so within a position error), each in turn the one that
sees the most of what is still unseen (a greedy cover), until every point of the floor is seen."""

from __future__ import annotations

import enum
import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.ops import nearest_points

from planner.geometry.visibility import RANGE_INNER, overlay, range_disk
from planner.search.space import Space, first_best

OFFSET_MARGIN_M = 0.05
MERGE_DISTANCE_M = 0.05
COVER_ROUNDS = 5
RANGE_GRID_PER_R = 3  # with a sensor range, cover points are picked on a grid of R / this
MIN_UNSEEN_M2 = 1e-4
VIEW_SEARCH_M = 2.0  # how far from an unseen region a viewpoint is searched for
VIEW_GRID_M = 0.2
MAX_VIEW_CANDIDATES = 60

Check = Callable[[], None] | None  # called now and then; raises to stop the work (a time limit)


class CriticalKind(enum.Enum):
    REFLEX = "reflex"  # a reflex vertex moved along its bisector
    KERNEL = "kernel"  # sees the whole floor (star-shaped floors)
    COVER = "cover"  # added for a region no other critical point sees
    START = "start"  # the user's start position
    VIA = "via"  # a corner of the flyable space, joining critical points no straight flight joins
    ROUTE = "route"  # a waypoint of a composed plan (`planner.composed.composition`)
    DOOR = "door"  # just inside or just outside a room's door (`planner.composed.regions`)


@dataclass(frozen=True)
class CriticalPoint:
    x: float
    y: float
    kind: CriticalKind
    vertex: tuple[float, float] | None = None  # the reflex vertex it was moved from

    @property
    def xy(self) -> tuple[float, float]:
        return (self.x, self.y)


def reflex_bisectors(space: Space):
    """For each reflex vertex: its position, the unit direction of its incoming wall, and the
    unit bisector pointing into the free space (None when the walls are collinear)."""
    a = space.walls.a
    prev_i, next_i = space.neighbours
    for i in space.reflex:
        r, prv, nxt = a[i], a[prev_i[i]], a[next_i[i]]
        d1 = (r - prv) / np.hypot(*(r - prv))
        d2 = (nxt - r) / np.hypot(*(nxt - r))
        bis = d1 - d2
        norm = np.hypot(*bis)
        yield r, d1, (bis / norm if norm >= 1e-9 else None)


def reflex_offsets(space: Space, flyable, clearance_m: float) -> list[CriticalPoint]:
    """Each reflex vertex moved along its free-side bisector to clearance + margin, then
    (when that spot is not flyable) to the nearest flyable point within a few clearances."""
    inner = flyable.buffer(-1e-3)
    out = []
    for r, d1, bis in reflex_bisectors(space):
        if bis is None:
            bis = np.array([-d1[1], d1[0]])
        p = r + (clearance_m + OFFSET_MARGIN_M) * bis
        pt = Point(p)
        if not inner.contains(pt):
            if inner.is_empty:
                continue
            q = nearest_points(inner, pt)[0]
            if q.distance(pt) > 3 * clearance_m + OFFSET_MARGIN_M:
                continue
            p = np.array(q.coords[0])
        out.append(CriticalPoint(float(p[0]), float(p[1]), CriticalKind.REFLEX, (float(r[0]), float(r[1]))))
    return out


def kernel_point(space: Space, flyable) -> CriticalPoint | None:
    """A flyable point that sees all of the free space, when the floor is star-shaped (and
    lies within the sensor range of all of it)."""
    if space.free.interiors:
        return None
    ring = np.asarray(space.free.exterior.coords)
    # A convex floor is its own kernel (an office's core, its doors shut: 197 overlays of the
    # whole core with half-planes that hold it took 0.13 s on 96 rooms).
    kernel = space.free if not len(space.reflex) else _kernel(space.free, ring)
    return None if kernel is None else _point_in(kernel, space, flyable)


def _point_in(kernel, space: Space, flyable) -> CriticalPoint | None:
    """A flyable point of `kernel` (within the sensor range of every wall vertex), or None.
    With a position error M the point keeps M inside the (convex) kernel and M within the
    range, so every position the drone may take sees the whole floor."""
    ring = np.asarray(space.free.exterior.coords)
    error_m = space.position_error_m
    if error_m > 0.0:
        kernel = kernel.buffer(-error_m)
    if space.sensor_range_m is not None:
        # The farthest point of a polygon from any point is one of its vertices; within
        # R * RANGE_INNER of them all, the clipped view (see `planner.geometry.visibility`) holds the floor.
        reach = space.sensor_range_m * RANGE_INNER - error_m
        if reach <= 0.0:
            return None
        for v in ring[:-1]:
            kernel = kernel.intersection(range_disk((float(v[0]), float(v[1])), reach))
            if kernel.is_empty:
                return None
    region = kernel.intersection(flyable.buffer(-1e-3))
    if region.is_empty or region.area <= 0:
        return None
    c = region.representative_point()
    return CriticalPoint(c.x, c.y, CriticalKind.KERNEL)


def _kernel(free: Polygon, ring: np.ndarray):
    """`free` within the free side of each edge of its CCW `ring`, or None once that is empty."""
    minx, miny, maxx, maxy = free.bounds
    big = 2 * max(maxx - minx, maxy - miny) + 1
    kernel = free
    for p, q in zip(ring[:-1], ring[1:]):
        d = (q - p) / np.hypot(*(q - p))
        n = np.array([-d[1], d[0]])  # left: the free side of a CCW ring
        kernel = kernel.intersection(Polygon([p - big * d, q + big * d, q + big * d + big * n, p - big * d + big * n]))
        if kernel.is_empty:
            return None
    return kernel


def critical_points(space: Space, flyable, clearance_m: float, *, check: Check = None) -> tuple[CriticalPoint, ...]:
    """CP for the free space `space` and the flyable region `flyable` (one component);
    `check()` is called between views computed (it may raise to stop the work)."""
    k = kernel_point(space, flyable)
    if k is not None:
        return (k,)
    points = _dedupe(reflex_offsets(space, flyable, clearance_m))
    inner = flyable.buffer(-1e-3)
    rest = unseen_from(space, points, check=check)
    hopeless: set = set()  # regions the grid search found no view into (not searched again)
    if space.sensor_range_m is not None and unseen_regions(rest):
        for cp in range_cover(space, inner, rest, check):
            points.append(cp)
            rest = rest.difference(space.view(cp.xy))
    for _ in range(COVER_ROUNDS):
        added: list[CriticalPoint] = []
        for region in unseen_regions(rest):
            if check is not None:
                check()
            spot = region.intersection(inner)
            pt = spot.representative_point() if not spot.is_empty else nearest_points(inner, region)[0]
            key = (round(region.centroid.x, 3), round(region.centroid.y, 3))
            if key not in hopeless and (space.view((pt.x, pt.y)).intersection(region).area <= MIN_UNSEEN_M2):
                best = _best_view(space, inner, region, check)
                if best is None:
                    hopeless.add(key)
                pt = best or pt
            cp = CriticalPoint(pt.x, pt.y, CriticalKind.COVER)
            if any(np.hypot(cp.x - q.x, cp.y - q.y) <= MERGE_DISTANCE_M for q in points + added):
                continue
            added.append(cp)
            rest = rest.difference(space.view(cp.xy))
        if not added:
            break
        points.extend(added)
    return tuple(points)


def range_cover(space: Space, inner, rest, check: Check = None) -> list[CriticalPoint]:
    """Grid points (`RANGE_GRID_PER_R` per range) in `inner` within range of `rest`, chosen
    greedily, most newly seen first, until they see all of `rest` that they can; and a second
    such cover of the grid's points moved to the middle of `inner` across them (`_centred`: the
    centre lines from which a sweep down a room or corridor keeps its frontier, the more so
    within a position error). More points only add routes to the search."""
    rng = float(space.sensor_range_m or 0.0)
    step = max(VIEW_GRID_M, rng / RANGE_GRID_PER_R)
    minx, miny, maxx, maxy = rest.buffer(rng).intersection(inner).bounds
    xs, ys = np.meshgrid(np.arange(minx + step / 2, maxx, step), np.arange(miny + step / 2, maxy, step))
    x, y = xs.ravel(), ys.ravel()
    ok = shapely.contains_xy(inner, x, y)
    grid = np.column_stack([x[ok], y[ok]])
    chosen = _greedy_cover(space, grid, rest, check)
    centred = _greedy_cover(space, _centred(inner, grid), rest, check)
    return chosen + [c for c in centred if all(math.dist(c.xy, q.xy) > MERGE_DISTANCE_M for q in chosen)]


def _greedy_cover(space: Space, pts: np.ndarray, rest, check: Check = None) -> list[CriticalPoint]:
    """Points of `pts` within range of `rest`, chosen greedily, most newly seen first, until
    they see all of `rest` that they can (lazily: a point's gain only shrinks as others are
    chosen, so a stale gain bounds it)."""
    rng = float(space.sensor_range_m or 0.0)
    cands = shapely.points(pts)
    cands = cands[shapely.dwithin(cands, rest, rng)]
    heap = [(-math.pi * rng**2, i) for i in range(len(cands))]
    views: dict[int, Polygon] = {}
    chosen: list[CriticalPoint] = []
    while heap and rest.area > MIN_UNSEEN_M2:
        _, i = heapq.heappop(heap)
        if i not in views:
            if check is not None:
                check()
            views[i] = space.view((cands[i].x, cands[i].y))
        gain = overlay(shapely.intersection, views[i], rest).area
        if heap and gain < -heap[0][0]:
            heapq.heappush(heap, (-gain, i))
            continue
        if gain <= MIN_UNSEEN_M2:
            break
        chosen.append(CriticalPoint(cands[i].x, cands[i].y, CriticalKind.COVER))
        rest = overlay(shapely.difference, rest, views[i])
    return chosen


def _centred(inner, pts: np.ndarray) -> np.ndarray:
    """For each point of `pts` in `inner`, the middle of the chord of `inner` through it away
    from its nearest boundary point (the centre line of a corridor or a room across it); the
    points whose middle is not inside `inner` are left out."""
    if len(pts) == 0:
        return pts.reshape(0, 2)
    edge = inner.boundary
    near = shapely.get_coordinates(shapely.get_point(shapely.shortest_line(shapely.points(pts), edge), 1))
    away = pts - near
    length = np.hypot(away[:, 0], away[:, 1])
    keep = length > 1e-9
    near, away = near[keep], away[keep] / length[keep, None]
    reach = float(np.hypot(*np.subtract(inner.bounds[2:], inner.bounds[:2]))) + 1.0
    rays = shapely.linestrings(np.stack([near + 1e-6 * away, near + reach * away], axis=1))
    out = []
    for q, hits in zip(near, shapely.intersection(rays, edge)):
        coords = shapely.get_coordinates(hits)
        if len(coords) == 0:
            continue
        far = coords[np.argmin(np.hypot(*(coords - q).T))]
        out.append((q + far) / 2)
    mids = np.array(out).reshape(-1, 2)
    return mids[shapely.contains_xy(inner, mids[:, 0], mids[:, 1])] if len(mids) else mids


def _best_view(space: Space, inner, region: Polygon, check: Check = None) -> Point | None:
    """Where no nearby point sees into `region` (a slot along a wall, a room behind a narrow
    door), the flyable grid point within `VIEW_SEARCH_M` that sees the most of it; None if
    none sees any."""
    minx, miny, maxx, maxy = region.buffer(VIEW_SEARCH_M).bounds
    xs, ys = np.meshgrid(np.arange(minx, maxx, VIEW_GRID_M), np.arange(miny, maxy, VIEW_GRID_M))
    x, y = xs.ravel(), ys.ravel()
    ok = shapely.contains_xy(inner, x, y)
    cands = sorted(zip(x[ok], y[ok]), key=lambda p: region.distance(Point(p)))[:MAX_VIEW_CANDIDATES]
    bounds = [  # at a position error: robust views only where the nominal gain could beat the best
        space.nominal_view((float(p[0]), float(p[1]))).intersection(region).area
        if space.position_error_m > 0.0
        else math.inf
        for p in cands
    ]

    def gain(i: int) -> float:
        if check is not None:
            check()
        return space.view((float(cands[i][0]), float(cands[i][1]))).intersection(region).area

    best, _ = first_best(bounds, gain, MIN_UNSEEN_M2)
    return None if best is None else Point(cands[best])


def unseen_regions(rest) -> list[Polygon]:
    """The parts of `rest` (largest first), ignoring numerical slivers."""
    parts = [g for g in shapely.get_parts(rest) if g.area > MIN_UNSEEN_M2]
    return sorted(parts, key=lambda g: -g.area)


def unseen_from(space: Space, points, *, check: Check = None):
    """The free space none of `points` sees (views taken away one by one, largest first:
    faster than their union)."""
    views = []
    for p in points:
        if check is not None:
            check()
        views.append(space.view(p.xy))
    rest = space.free
    for view in sorted(views, key=lambda v: -v.area):
        if rest.is_empty:
            break
        if check is not None:
            check()
        rest = overlay(shapely.difference, rest, view)
        if rest.geom_type == "GeometryCollection":  # with slivers of no area, which GEOS can fail on next
            rest = shapely.union_all([g for g in shapely.get_parts(rest) if g.geom_type == "Polygon"])
    return rest


def _dedupe(points: list[CriticalPoint]) -> list[CriticalPoint]:
    kept: list[CriticalPoint] = []
    for p in points:
        if all(np.hypot(p.x - q.x, p.y - q.y) > MERGE_DISTANCE_M for q in kept):
            kept.append(p)
    return kept
