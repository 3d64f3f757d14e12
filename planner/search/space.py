"""`Space`: the free space with what shadow computations need, built once per floor: its
walls and reflex vertices, views (robust to a position error, clipped to a sensor range), the
visibility and range events along a move; and the gaps seen from a point (the reflex
vertices behind which a pocket of the free space hides, found for one point or many in one
cast) with probe points just inside each pocket, which label the shadow components
(`planner.search.shadows`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.floors.floorplan import reflex_mask
from planner.geometry import robust
from planner.geometry.visibility import (
    Walls,
    WallSegments,
    cast_rays,
    fan_hits,
    range_disk,
    ray_hits,
    visibility_polygon,
    walls_in_square,
)

MIN_COMPONENT_AREA_M2 = 1e-6
PROBE_M = 2e-3  # how far into a pocket its gap is probed
GapKey = tuple[int, int, int]  # (viewpoint index, wall vertex index, hidden side +1/-1)
TANGENT_TOLERANCE_RAD = 0.05  # near-tangent bitangents count as events too
BOUND_SLACK_M2 = 1e-6  # a nominal gain this far below a robust one cannot beat it


@dataclass(frozen=True, eq=False)
class Space:
    """The free space with what shadow computations need, built once per floor; a drone there
    sees within `sensor_range_m` of its centre (None: as far as its line of sight goes), and
    with `position_error_m` M > 0 only what it sees from everywhere within M of its nominal
    position (`planner.geometry.robust`: views, probes and steps are then robust)."""

    free: Polygon
    sensor_range_m: float | None = None
    position_error_m: float = 0.0

    def __post_init__(self):
        # a repeated vertex (a room cut out of a floor may have one) would hide a reflex vertex
        free = shapely.remove_repeated_points(self.free, 0.0)
        object.__setattr__(self, "free", shapely.geometry.polygon.orient(free, 1.0))

    @cached_property
    def walls(self) -> Walls:
        return Walls(self.free)

    def view(self, viewpoint) -> Polygon:
        """What a drone at `viewpoint` sees (in sight and in range; with a position error,
        from everywhere it may be)."""
        p = (float(viewpoint[0]), float(viewpoint[1]))
        if self.position_error_m > 0.0:
            return self._robust_view(p)
        return self.nominal_view(p)

    def nominal_view(self, viewpoint) -> Polygon:
        """What a drone exactly at `viewpoint` sees (in sight and in range). It holds the robust
        `view`: a point seen from everywhere within the error is seen from the nominal point."""
        p = (float(viewpoint[0]), float(viewpoint[1]))
        return visibility_polygon(self.sight_walls(p), p, self.sensor_range_m)

    def error_corners(self, viewpoint) -> np.ndarray:
        """The corners of the polygon round every position a drone at `viewpoint` may take
        (`planner.geometry.robust.error_polygon`)."""
        return self._error_corners((float(viewpoint[0]), float(viewpoint[1])))

    @cached_property
    def _error_corners(self):
        return lru_cache(maxsize=256)(lambda p: robust.error_polygon(self.walls, p, self.position_error_m))

    @cached_property
    def _robust_view(self):
        """The robust view of a point, remembered for the last points asked."""

        def view(p: tuple[float, float]) -> Polygon:
            walls = self.sight_walls(p)  # with a range: those within it of every corner too
            gaps, _ = self.corner_gaps(p)
            win_a, win_b, hit = self._windows_of(gaps, walls)
            keep = robust.fan_sides(gaps.vertex, gaps.u, hit)
            return robust.robust_view(
                p,
                walls,
                win_a[keep],
                win_b[keep],
                self.sensor_range_m,
                self.error_reach_m,
                self.error_corners(p),
                self.hole_points,
                self.reach_m,
            )

        return lru_cache(maxsize=512)(view)

    def corner_gaps(self, viewpoint) -> tuple[Gaps, np.ndarray]:
        """The gaps (grazing ones included) seen from the corners of the error polygon round
        `viewpoint` against its sight walls, all corners at once, and which are gaps proper
        (not grazing); remembered for the last points asked (its view and its probes ask)."""
        return self._corner_gaps((float(viewpoint[0]), float(viewpoint[1])))

    @cached_property
    def _corner_gaps(self):
        def gaps(p: tuple[float, float]) -> tuple[Gaps, np.ndarray]:
            return gaps_from(self, self.error_corners(p), self.sight_walls(p))

        return lru_cache(maxsize=512)(gaps)

    def windows(self, sights: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """The window of every gap seen from each (corner, walls, reflex vertices) of `sights`
        (grazing ones included): the segment from the gap's vertex away from the corner up to
        the wall it meets, as start and end arrays."""
        starts, ends = [], []
        for v, walls, reflex in sights:
            gaps = gaps_seen(self, np.asarray(v, float), grazing=True, reflex=reflex, walls=walls)
            start, end, _ = self._windows_of(gaps, walls)
            starts.append(start)
            ends.append(end)
        if not starts:
            return np.zeros((0, 2)), np.zeros((0, 2))
        return np.concatenate(starts), np.concatenate(ends)

    def _windows_of(self, gaps: Gaps, walls: Walls | WallSegments) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The windows of `gaps` (seen from anywhere) against `walls`: start and end arrays,
        and the index of the wall each ends on (-1: none)."""
        if len(gaps.vertex) == 0:
            return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, dtype=int)
        a = self.walls.a
        origins = a[gaps.vertex] + 1e-9 * gaps.u
        dist, hit = cast_rays(walls, origins, gaps.u)
        far = np.where(np.isfinite(dist), dist, self.reach_m)
        return a[gaps.vertex], origins + far[:, None] * gaps.u, hit

    @property
    def error_reach_m(self) -> float:
        """How far from its nominal position a corner of `error_corners` may be."""
        return robust.corner_reach_m(self.position_error_m)

    @cached_property
    def hole_points(self) -> np.ndarray:
        """One vertex of each hole (a hole's cone, `planner.geometry.robust.hole_cone`, starts there)."""
        return np.asarray([r.coords[0] for r in self.free.interiors], float).reshape(-1, 2)

    @cached_property
    def reach_m(self) -> float:
        """Farther than any two points of the floor are apart."""
        return 2.0 * float(np.hypot(*np.subtract(self.free.bounds[2:], self.free.bounds[:2]))) + 1.0

    def sight_walls(self, viewpoint) -> Walls | WallSegments:
        """The walls that can bound what a drone at `viewpoint` sees: all of them, or with a
        range R those inside the square of side 2R round it (`walls_in_square`: the range
        polygon lies inside the square, so no view within range changes)."""
        if self.sensor_range_m is None:
            return self.walls
        return self._sight_walls((float(viewpoint[0]), float(viewpoint[1])))

    @cached_property
    def _sight_walls(self):
        """`walls_in_square` for the range (and the error polygon round a point), remembered
        for the last points asked (a shadow asks thrice)."""
        rng = float(self.sensor_range_m or 0.0) + (self.error_reach_m if self.position_error_m else 0.0)
        return lru_cache(maxsize=64)(lambda p: walls_in_square(self.walls, p, rng))

    @cached_property
    def reflex(self) -> np.ndarray:
        """Indices (into `walls.a`) of the reflex vertices of the free space."""
        idx: list[int] = []
        start = 0
        for ring in [self.free.exterior, *self.free.interiors]:
            pts = np.asarray(ring.coords)[:-1]  # outer ring CCW, holes CW: the free space on the left
            idx.extend(start + int(i) for i in np.flatnonzero(reflex_mask(pts)))
            start += len(pts)
        return np.asarray(idx, dtype=int)

    @cached_property
    def neighbours(self) -> tuple[np.ndarray, np.ndarray]:
        """Previous and next vertex index of every wall vertex along its ring."""
        prev, nxt = [], []
        start = 0
        for ring in [self.free.exterior, *self.free.interiors]:
            n = len(ring.coords) - 1
            ids = np.arange(start, start + n)
            prev.append(np.roll(ids, 1))
            nxt.append(np.roll(ids, -1))
            start += n
        return np.concatenate(prev), np.concatenate(nxt)

    @cached_property
    def event_rays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rays (origin, unit direction, length) whose crossing may change the shadows' structure:
        edge extensions beyond reflex vertices (a gap appears or vanishes) and bitangent
        extensions between mutually visible reflex vertices (gaps merge or split)."""
        a = self.walls.a
        prev_i, next_i = self.neighbours
        r_idx = self.reflex
        # each reflex vertex's two edges, extended beyond it
        ends = np.stack([prev_i[r_idx], next_i[r_idx]], axis=1).ravel()
        origins = [np.repeat(r_idx, 2)]
        towards = [ends]
        i, j = np.triu_indices(len(r_idx), 1)
        i, j = r_idx[i], r_idx[j]
        if len(i):
            shapely.prepare(self.free)
            visible = shapely.covers(self.free, shapely.linestrings(np.stack([a[i], a[j]], axis=1)))
            bitangent = visible & self._tangent(i, j) & self._tangent(j, i)
            i, j = i[bitangent], j[bitangent]
            origins.append(np.stack([i, j], axis=1).ravel())  # both extensions of each bitangent
            towards.append(np.stack([j, i], axis=1).ravel())
        at, away = np.concatenate(origins), np.concatenate(towards)
        if len(at) == 0:
            empty = np.zeros((0, 2))
            return empty, empty, np.zeros(0)
        o = a[at]
        d = o - a[away]
        d /= np.hypot(d[:, 0], d[:, 1])[:, None]
        length, _ = cast_rays(self.walls, o + 1e-9 * d, d)
        return o, d, np.where(np.isfinite(length), length, 0.0)

    def _tangent(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Per pair, whether the line from vertex j through vertex i leaves both of i's edges on
        one side, or nearly so (within TANGENT_TOLERANCE_RAD: near-collinear walls must not hide
        an event)."""
        a = self.walls.a
        prev_i, next_i = self.neighbours
        u = a[i] - a[j]
        to_prev, to_next = a[prev_i[i]] - a[i], a[next_i[i]] - a[i]
        c1 = u[:, 0] * to_prev[:, 1] - u[:, 1] * to_prev[:, 0]
        c2 = u[:, 0] * to_next[:, 1] - u[:, 1] * to_next[:, 0]
        norm = np.hypot(u[:, 0], u[:, 1])
        sin1 = np.abs(c1) / (norm * np.hypot(to_prev[:, 0], to_prev[:, 1]))
        sin2 = np.abs(c2) / (norm * np.hypot(to_next[:, 0], to_next[:, 1]))
        return (c1 * c2 >= 0) | (np.minimum(sin1, sin2) < np.sin(TANGENT_TOLERANCE_RAD))

    def events_along(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """Parameters t in (0, 1), in increasing order (a repeat where two events coincide), where
        the move p0 -> p1 crosses an event ray, or (with a sensor range) a range event
        (`range_events_along`)."""
        o, d, length = self.event_rays
        ranged = self.range_events_along(p0, p1) if self.sensor_range_m is not None else np.zeros(0)
        if len(o) == 0:
            return ranged
        s = p1 - p0
        den = s[0] * d[:, 1] - s[1] * d[:, 0]
        w = o - p0
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[:, 0] * d[:, 1] - w[:, 1] * d[:, 0]) / den
            u = (w[:, 0] * s[1] - w[:, 1] * s[0]) / den
        ok = (np.abs(den) > 1e-12) & (t > 0) & (t < 1) & (u > 0) & (u < length)
        return np.sort(np.concatenate([t[ok], ranged]))

    @cached_property
    def range_corners(self) -> np.ndarray:
        """The corners of the range polygon round the origin (see `planner.geometry.visibility`)."""
        return np.asarray(range_disk((0.0, 0.0), float(self.sensor_range_m or 0.0)).exterior.coords)[:-1]

    def range_events_along(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """Sorted parameters t in (0, 1) where an edge of the range polygon of a drone flying
        p0 -> p1 passes a reflex wall vertex it sees: where the pocket behind that vertex joins
        or leaves the floor beyond the range. (The polygon touching a wall or passing a convex
        corner is left to the bisection: sampling those too was measured to cost more samples
        than it saves.)"""
        c = self.range_corners
        v = self.walls.a[self.reflex]
        if len(v) == 0:
            return np.zeros(0)
        # v on the polygon's edge c_k c_k+1 round q(t): q(t) on the segment (v - c_k+1, v - c_k).
        starts = (v[:, None, :] - np.roll(c, -1, axis=0)[None]).reshape(-1, 2)
        e = (v[:, None, :] - c[None]).reshape(-1, 2) - starts
        target = np.repeat(v, len(c), axis=0)
        s = p1 - p0
        w = starts - p0
        den = s[0] * e[:, 1] - s[1] * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
            u = (w[:, 0] * s[1] - w[:, 1] * s[0]) / den
        ok = (np.abs(den) > 1e-15) & (t > 0) & (t < 1) & (u >= 0) & (u <= 1)
        if not ok.any():
            return np.zeros(0)
        t = t[ok]
        origin = p0 + t[:, None] * s
        rel = target[ok] - origin
        dist = np.hypot(rel[:, 0], rel[:, 1])
        hit, _ = cast_rays(self.walls, origin, rel / np.maximum(dist, 1e-12)[:, None])
        return np.unique(t[hit >= dist - 1e-6])

    @cached_property
    def hole_hulls(self) -> tuple[np.ndarray, ...]:
        """Convex-hull vertices of each hole (what decides whether a hole can hide a point)."""
        return tuple(np.asarray(Polygon(r).convex_hull.exterior.coords)[:-1] for r in self.free.interiors)


@dataclass(frozen=True)
class Gaps:
    """The reflex vertices that are gaps seen from a point, as arrays: the wall vertex index,
    the hidden side (+1/-1), the unit ray direction, and the hidden neighbour index (the end of
    the wall edge that bounds the pocket next to the ray beyond the vertex)."""

    vertex: np.ndarray
    side: np.ndarray
    u: np.ndarray
    hidden: np.ndarray


def gaps_seen(
    space: Space,
    p: np.ndarray,
    hit: np.ndarray | None = None,
    *,
    grazing: bool = False,
    reflex: np.ndarray | None = None,
    walls: Walls | WallSegments | None = None,
) -> Gaps:
    """The gaps seen from p; `hit`: the sight walls' nearest hit along the ray through each
    reflex vertex, when already cast. `grazing`: also the vertices one of whose walls lies
    along the sight line (every vertex a sight line from p may graze); `reflex`: only these
    reflex vertices; `walls`: what blocks sight (default: `space.sight_walls(p)`)."""
    r_idx = space.reflex if reflex is None else reflex
    rel = space.walls.a[r_idx] - p
    dist = np.hypot(rel[:, 0], rel[:, 1])
    if hit is None:
        sight = space.sight_walls(p) if walls is None else walls
        hit = ray_hits(sight, p, np.arctan2(rel[:, 1], rel[:, 0])) if len(r_idx) else dist
    gaps, strict = _gaps_of(space, r_idx, rel, dist, hit >= dist - 1e-7)
    return gaps if grazing else subset(gaps, strict)


def gaps_from(space: Space, points: np.ndarray, walls: Walls | WallSegments) -> tuple[Gaps, np.ndarray]:
    """`gaps_seen` (grazing ones included) from each of `points` (k x 2) against `walls`, in one
    cast, point after point, and which are gaps proper."""
    r_idx = space.reflex
    rel = space.walls.a[r_idx][None] - points[:, None]  # (k, r, 2)
    dist = np.hypot(rel[..., 0], rel[..., 1])
    hit = fan_hits(walls, points, np.arctan2(rel[..., 1], rel[..., 0])) if len(r_idx) else dist
    visible = (hit >= dist - 1e-7).ravel()
    return _gaps_of(space, np.tile(r_idx, len(points)), rel.reshape(-1, 2), dist.ravel(), visible)


def subset(gaps: Gaps, keep: np.ndarray) -> Gaps:
    return Gaps(gaps.vertex[keep], gaps.side[keep], gaps.u[keep], gaps.hidden[keep])


def _gaps_of(
    space: Space, r_idx: np.ndarray, rel: np.ndarray, dist: np.ndarray, visible: np.ndarray
) -> tuple[Gaps, np.ndarray]:
    """The gaps among reflex vertices `r_idx` at offsets `rel` (and distances `dist`) from the
    point they are seen from, `visible` saying which are in sight: grazing ones included, and
    whether each is a gap proper (both walls on one side of the sight line)."""
    a = space.walls.a
    r = a[r_idx]
    prev_i, next_i = space.neighbours
    cp = rel[:, 0] * (a[prev_i[r_idx], 1] - r[:, 1]) - rel[:, 1] * (a[prev_i[r_idx], 0] - r[:, 0])
    cn = rel[:, 0] * (a[next_i[r_idx], 1] - r[:, 1]) - rel[:, 1] * (a[next_i[r_idx], 0] - r[:, 0])
    one_side = (np.sign(cp) * np.sign(cn) >= 0) & ((cp != 0) | (cn != 0))
    js = np.nonzero(visible & one_side)[0]
    strict = (np.sign(cp[js]) == np.sign(cn[js])) & (cp[js] != 0)
    u = rel[js] / dist[js, None]
    ids = r_idx[js]
    to_prev = a[prev_i[ids]] - a[ids]
    to_next = a[next_i[ids]] - a[ids]
    cos_prev = np.einsum("ij,ij->i", u, to_prev) / np.hypot(to_prev[:, 0], to_prev[:, 1])
    cos_next = np.einsum("ij,ij->i", u, to_next) / np.hypot(to_next[:, 0], to_next[:, 1])
    nearer = np.where(cos_prev > cos_next, prev_i[ids], next_i[ids])  # smaller angle to the ray
    return Gaps(ids, np.where(cn[js] > 0, 1, -1), u, nearer), strict


def gap_probes(space: Space, k: int, p: np.ndarray) -> list[tuple[GapKey, shapely.Point]]:
    """(GapKey, point just inside the pocket) for each reflex vertex that is a gap seen from p."""
    return probes(space, k, gaps_seen(space, p))


def probes(space: Space, k: int, gaps: Gaps) -> list[tuple[GapKey, shapely.Point]]:
    """(GapKey of drone k, point just inside the pocket) for each of `gaps`."""
    if len(gaps.vertex) == 0:
        return []
    a = space.walls.a
    i, u = gaps.vertex, gaps.u
    hidden = a[gaps.hidden] - a[i]
    # The pocket starts as the wedge between the ray beyond the vertex and the nearer hidden
    # edge: probe along that wedge's bisector.
    cos = np.clip(np.einsum("ij,ij->i", u, hidden) / np.hypot(hidden[:, 0], hidden[:, 1]), -1.0, 1.0)
    half = np.arccos(cos) / 2
    n = gaps.side[:, None] * np.stack([-u[:, 1], u[:, 0]], axis=1)
    probes = shapely.points(a[i] + PROBE_M * (np.cos(half)[:, None] * u + np.sin(half)[:, None] * n))
    return [((k, v, sd), q) for v, sd, q in zip(i.tolist(), gaps.side.tolist(), probes)]


def first_best(bounds: Sequence[float], gain: Callable[[int], float], floor: float) -> tuple[int | None, float]:
    """The first index of the largest `gain(i)` above `floor` and that gain (None, `floor` if
    none), `gain` asked only where `bounds[i]`, an upper bound of it (a nominal view's gain
    bounds the robust view's), could still beat the best so far."""
    best, got = None, floor
    for i in sorted(range(len(bounds)), key=lambda i: (-bounds[i], i)):
        if bounds[i] + BOUND_SLACK_M2 < got:
            break
        g = gain(i)
        if g > got or (best is not None and g == got and i < best):
            best, got = i, g
    return best, got
