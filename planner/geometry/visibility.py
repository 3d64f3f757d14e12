"""Exact visibility polygons inside a polygon with holes, by angular ray casting (numpy).

Rays are cast at every wall-vertex angle and just beside it (plus and minus a tiny angle); the nearest wall hit of
each, joined in angular order, is the visibility polygon (up to `ANGLE_EPS_RAD` times the
distance). Viewpoints must lie strictly inside the free space (drones keep a clearance).

A sensor range R (`range_m`) clips a view to the disk of radius R round the viewpoint (2D, at
flight altitude), taken as the inscribed polygon of `range_disk`: the planner's view is then a
subset of what the sensor sees (by at most R (1 - cos(pi / (4 RANGE_QUAD_SEGS))), 2 % of R),
so whatever it calls seen is seen, and shadows are never smaller than the truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import Polygon

ANGLE_EPS_RAD = 1e-7
SEEN_SNAP_M = 1e-7  # views are closed up to this (see `unseen_part`)
END_SLACK_M = 1e-9
HIDDEN_REL, HIDDEN_M = 1e-7, 1e-7  # a point this far behind the nearest wall counts as in sight
RANGE_QUAD_SEGS = 4  # the range disk as an inscribed 16-gon
RANGE_INNER = math.cos(math.pi / (4 * RANGE_QUAD_SEGS))  # its inradius over R: what it surely holds


class _Segments:
    """What a ray cast needs of segments from `a` to `b`, worked out once per set of them."""

    a: np.ndarray
    b: np.ndarray

    @cached_property
    def e(self) -> np.ndarray:
        return self.b - self.a

    @cached_property
    def end_slack(self) -> np.ndarray:
        """How far beyond its ends (in its own parameter) a ray still hits each segment: a ray
        through a wall vertex hits an edge ending there within END_SLACK_M (in metres, so
        that a tiny edge, such as a snapped view leaves, does not let it slip through)."""
        return 1e-12 + END_SLACK_M / np.hypot(self.e[:, 0], self.e[:, 1])


@dataclass(frozen=True, eq=False)
class Walls(_Segments):
    """All wall segments of a free-space polygon, as arrays (start `a`, end `b`)."""

    free: Polygon

    @cached_property
    def a(self) -> np.ndarray:  # type: ignore[override]
        return np.concatenate([np.asarray(r.coords)[:-1] for r in self._rings])

    @cached_property
    def b(self) -> np.ndarray:  # type: ignore[override]
        return np.concatenate([np.roll(np.asarray(r.coords)[:-1], -1, axis=0) for r in self._rings])

    @property
    def _rings(self):
        return [self.free.exterior, *self.free.interiors]


@dataclass(frozen=True, eq=False)
class WallSegments(_Segments):
    """Some of a floor's wall segments (start `a`, end `b`): those a viewpoint may see, say."""

    a: np.ndarray
    b: np.ndarray


def walls_in_square(walls: Walls | WallSegments, centre: tuple[float, float], half_m: float) -> WallSegments:
    """The walls clipped to the square of half-side `half_m` round `centre`, and the square's
    sides: what a viewpoint at `centre` sees against them is its view clipped to the square
    (sight lines inside the convex square meet no wall outside it, and every point where a
    wall leaves the square is a wall end, so a ray is cast at it)."""
    lo = np.asarray(centre, float) - half_m
    hi = np.asarray(centre, float) + half_m
    a, b = walls.a, walls.b
    near = (np.minimum(a, b) <= hi).all(axis=1) & (np.maximum(a, b) >= lo).all(axis=1)  # boxes meet the square
    a, d = a[near], b[near] - a[near]
    # Liang-Barsky: the parameters where each segment enters and leaves the square.
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    for k in (0, 1):
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (lo[k] - a[:, k]) / d[:, k], (hi[k] - a[:, k]) / d[:, k]
        flat = d[:, k] == 0
        inside = (a[:, k] >= lo[k]) & (a[:, k] <= hi[k])
        t0 = np.where(flat, np.where(inside, t0, np.inf), np.maximum(t0, np.minimum(ta, tb)))
        t1 = np.where(flat, np.where(inside, t1, -np.inf), np.minimum(t1, np.maximum(ta, tb)))
    keep = t0 < t1
    square = np.array([lo, (hi[0], lo[1]), hi, (lo[0], hi[1])])
    starts = a[keep] + t0[keep, None] * d[keep]
    ends = a[keep] + t1[keep, None] * d[keep]
    return WallSegments(np.vstack([starts, square]), np.vstack([ends, np.roll(square, -1, axis=0)]))


def ray_hits(walls: Walls | WallSegments, origin: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Distance from `origin` to the nearest wall along each ray angle."""
    return cast_rays(walls, origin, _directions(angles))[0]


def _directions(angles: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


FAN_CHUNK = 2_000_000  # ray-wall pairs per block of `fan_hits`


def fan_hits(walls: Walls | WallSegments, origins: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """`ray_hits` from each of `origins` (k x 2) along its row of `angles` (k x r), all at
    once (the same arithmetic as one `cast_rays` per origin): the distances, k x r."""
    if angles.size == 0:
        return np.zeros(angles.shape)
    per = max(1, FAN_CHUNK // (angles.shape[1] * max(1, len(walls.a))))
    return np.concatenate(
        [_fan_block(walls, origins[k : k + per], angles[k : k + per]) for k in range(0, len(origins), per)]
    )


def _fan_block(walls: Walls | WallSegments, origins: np.ndarray, angles: np.ndarray) -> np.ndarray:
    d = _directions(angles)  # (k, r, 2)
    e = walls.e  # (M, 2)
    w = walls.a[None, :, :] - origins[:, None, :]  # (k, M, 2)
    t_num = w[:, :, 0] * e[None, :, 1] - w[:, :, 1] * e[None, :, 0]  # (k, M)
    u_num = w[:, None, :, 0] * d[:, :, None, 1] - w[:, None, :, 1] * d[:, :, None, 0]  # (k, r, M)
    den = d[:, :, None, 0] * e[None, None, :, 1] - d[:, :, None, 1] * e[None, None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_num[:, None, :] / den
        u = np.divide(u_num, den, out=u_num)
    _drop_misses(t, u, den, walls.end_slack)
    return t.min(axis=2)


def _drop_misses(t: np.ndarray, u: np.ndarray, den: np.ndarray, slack: np.ndarray) -> None:
    """Set to inf, in place, the ray parameters `t` of rays that miss their segment: parallel
    (den ~ 0, where t and u may be nan), behind the origin, or beyond the segment's ends (its
    parameter `u` outside [0, 1] by more than its `slack`)."""
    miss = np.abs(den) <= 1e-15
    miss |= t <= 1e-12
    miss |= u < -slack
    miss |= u > 1 + slack
    t[miss] = np.inf


def cast_rays(walls: Walls | WallSegments, origins: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For rays from `origins` ((2,) or (R, 2)) along unit directions `d` (R, 2): the distance
    to the nearest wall and the index of the wall segment hit (-1 when nothing is hit)."""
    e = walls.e  # (M, 2)
    # origin + t d = a + u e  ->  t = cross(w, e) / cross(d, e), u = cross(w, d) / cross(d, e)
    if np.ndim(origins) == 1:  # one origin: w and cross(w, e) are the same for every ray
        w = walls.a - origins  # (M, 2)
        t_num = w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]  # (M,)
        u_num = w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]
    else:
        w = walls.a[None, :, :] - origins[:, None, :]  # (R, M, 2)
        t_num = w[:, :, 0] * e[None, :, 1] - w[:, :, 1] * e[None, :, 0]
        u_num = w[:, :, 0] * d[:, None, 1] - w[:, :, 1] * d[:, None, 0]
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (R, M)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_num / den
        u = np.divide(u_num, den, out=u_num)
    _drop_misses(t, u, den, walls.end_slack)
    edge = t.argmin(axis=1)
    dist = t[np.arange(len(t)), edge]
    return dist, np.where(np.isfinite(dist), edge, -1)


def _vertex_rays(walls: Walls | WallSegments, viewpoint, distinct: bool = False, through: np.ndarray | None = None):
    """The rays through each wall vertex (and each point of `through`) and, where that point is
    in sight, either side of it: the viewpoint, the angles (in three blocks: the angles less
    ANGLE_EPS_RAD of the points in sight, every point's angle, those plus it), their unit
    directions and the distance to the nearest wall along each."""
    p = np.asarray(viewpoint, float)
    # A ring's wall ends are the next walls' starts; loose segments need rays at both ends.
    ends = [walls.a] if isinstance(walls, Walls) else [walls.a, walls.b]
    rel = np.concatenate(ends if through is None else [*ends, through]) - p
    base = np.arctan2(rel[:, 1], rel[:, 0])
    reach = np.hypot(rel[:, 0], rel[:, 1])
    if distinct:  # a ray per angle: the same points less their repeats (a joint ends two segments)
        base, at = np.unique(base, return_inverse=True)
        nearest = np.full(len(base), np.inf)
        np.minimum.at(nearest, at.ravel(), reach)
        reach = nearest  # one point at an angle in sight: the nearest is
    d_mid = _directions(base)
    mid = cast_rays(walls, p, d_mid)[0]
    if not np.all(np.isfinite(mid)):
        raise ValueError(f"viewpoint {tuple(p)} is not inside the free space")
    # The nearest wall changes only at a point in sight; beside a hidden one it is the same
    # wall on both sides, so rays beside it add no corner: they are cast beside points in sight.
    seen = mid >= reach * (1.0 - HIDDEN_REL) - HIDDEN_M
    side = np.concatenate([base[seen] - ANGLE_EPS_RAD, base[seen] + ANGLE_EPS_RAD])
    d_side = _directions(side)
    dist_side = cast_rays(walls, p, d_side)[0]
    if not np.all(np.isfinite(dist_side)):
        raise ValueError(f"viewpoint {tuple(p)} is not inside the free space")
    k = int(seen.sum())
    angles = np.concatenate([side[:k], base, side[k:]])
    d = np.concatenate([d_side[:k], d_mid, d_side[k:]])
    return p, angles, d, np.concatenate([dist_side[:k], mid, dist_side[k:]])


def _ring_points(p: np.ndarray, angles: np.ndarray, d: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """The ray hits in angle order: the visibility polygon's vertices."""
    order = np.argsort(angles, kind="stable")
    return p + dist[order, None] * d[order]


def _visibility_points(
    walls: Walls | WallSegments, viewpoint, distinct: bool = False, through: np.ndarray | None = None
) -> np.ndarray:
    return _ring_points(*_vertex_rays(walls, viewpoint, distinct, through))


def visibility_polygon(
    walls: Walls | WallSegments,
    viewpoint: tuple[float, float],
    range_m: float | None = None,
    *,
    distinct=False,
    through: np.ndarray | None = None,
) -> Polygon:
    """The region of `walls.free` seen from `viewpoint` (which must be inside it), within
    `range_m` of it if given (see the module doc); with `WallSegments`, the region those walls
    leave in sight. `distinct`: without the points that repeat their predecessor. `through`:
    more points to cast rays at, where the nearest wall may change at no wall's end (where
    segments cross: without them the view is cut short there, by a chord inside it)."""
    pts = _visibility_points(walls, viewpoint, distinct, through)
    poly = _largest(Polygon(pts))
    if range_m is None or _reach(pts, viewpoint) <= range_m * RANGE_INNER:
        return poly
    return in_range(poly, viewpoint, range_m)


def within_range(walls: Walls | WallSegments, viewpoint: tuple[float, float], range_m: float | None) -> bool:
    """Whether all that `viewpoint` has in sight lies in its range polygon (then its view is
    the line-of-sight view: a view is star-shaped, so its farthest point is a vertex)."""
    return range_m is None or _reach(_visibility_points(walls, viewpoint), viewpoint) <= range_m * RANGE_INNER


def _reach(pts: np.ndarray, viewpoint) -> float:
    return float(np.hypot(*(pts - np.asarray(viewpoint, float)).T).max())


def range_disk(viewpoint: tuple[float, float], range_m: float) -> Polygon:
    """The disk of radius `range_m` round `viewpoint` as its inscribed polygon (inside the disk)."""
    return Polygon(np.asarray(viewpoint, float) + range_m * _UNIT_DISK)


_UNIT_DISK = np.asarray(shapely.Point(0.0, 0.0).buffer(1.0, quad_segs=RANGE_QUAD_SEGS).exterior.coords)


def in_range(view: Polygon, viewpoint: tuple[float, float], range_m: float) -> Polygon:
    """`view` (star-shaped from `viewpoint`) clipped to the range disk: star-shaped again, one polygon."""
    return _largest(view.intersection(range_disk(viewpoint, range_m)))


def _largest(poly) -> Polygon:
    if poly.geom_type == "Polygon" and poly.is_valid:
        return poly
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
    polys = [g for g in getattr(poly, "geoms", [poly]) if g.geom_type == "Polygon"]
    return max(polys, key=lambda g: g.area) if polys else Polygon()


OVERLAY_GRID_M = 1e-7  # the snap-rounding grid when GEOS's floating overlay gives up


def overlay(op, a, b):
    """`op(a, b)` for a shapely overlay (`shapely.intersection`, `shapely.difference`): many
    views of nearly coincident edges can make GEOS's floating-point overlay fail ("Unable to
    determine overlay result geometry dimension"); then it is done again with snap-rounding on a
    0.1 micrometre grid, which always succeeds and moves no edge further than that."""
    try:
        return op(a, b)
    except shapely.errors.GEOSException:
        return op(a, b, grid_size=OVERLAY_GRID_M)


def unseen_part(region: Polygon, views) -> Polygon:
    """`region` minus the `views`, each grown by `SEEN_SNAP_M`: ray hits along a wall carry
    float error, and without the snap what is left holds zero-width slivers along walls that
    join shadows which are apart."""
    views = list(views)
    if not views:
        return region
    return region.difference(shapely.union_all(views).buffer(SEEN_SNAP_M, quad_segs=1))


def visible_area(walls: Walls, viewpoint: tuple[float, float]) -> float:
    """Area of the visibility polygon (shoelace over the ray hits, no polygon built)."""
    return vertex_sight(walls, viewpoint)[1]


def vertex_sight(walls: Walls, viewpoint: tuple[float, float]) -> tuple[np.ndarray, float]:
    """One cast for two uses: the distance to the nearest wall along the ray through each wall
    vertex `walls.a[i]`, and the area of the visibility polygon (whose rays those are)."""
    p, angles, d, dist = _vertex_rays(walls, viewpoint)
    pts = _ring_points(p, angles, d, dist)
    x, y = pts[:, 0], pts[:, 1]
    area = float(abs(x[:-1] @ y[1:] + x[-1] * y[0] - (y[:-1] @ x[1:] + y[-1] * x[0])) / 2)
    n = len(walls.a)
    k = (len(dist) - n) // 2  # rays beside the points in sight come first
    return dist[k : k + n], area


def sees(free: Polygon, a, b) -> bool:
    """True when the straight segment from `a` to `b` lies in `free` (walls block sight)."""
    return bool(free.covers(shapely.LineString([a, b])))
