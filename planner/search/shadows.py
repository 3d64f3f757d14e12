"""Shadow components (the unseen parts of the free space) and how they evolve along a move.

The information state of a search is a label per shadow component: contaminated (the evader
may be there) or clear. Following Guibas, LaValle et al., a move from q to q' maps labels
conservatively: over a step, an arbitrarily fast evader can reach any point of the free space
that is unseen at q or at q' and connected to where it was (the union U of both shadows), so a
component at q' is contaminated iff its U-component holds a contaminated component at q. This
is sound when every point seen from both q and q' is seen from the whole step: always in a
simply connected floor (the triangle q, q', x lies in it); with holes a step is cut until no
hole can hide such a point (`Space.step_sound`). A move is sampled either side of every visibility event it crosses
(edge extensions and bitangents at reflex vertices, `Space.event_rays`), and steps are bisected
until each U-component pairs at most one component on each side that share a gap (the same
reflex vertex, hidden edge on the same side): then the evader behind that gap can stay hidden
for the whole step, and the step's map is exact. Soundness never rests on the event list or on
gaps, only on the union rule.

With a sensor range R (`Space.sensor_range_m`) a drone sees a point when it is in sight and
within R of its centre. The union rule stays sound: the distance to a point is convex along a
straight step, so a point within R of both ends is within R of the whole step, and a point seen
from both ends can only be hidden in between by sight, which `Space.step_sound` rules out as
before. Views are clipped to a polygon inscribed in the range disk (`planner.geometry.visibility`), a
part of what the sensor sees, so shadows are never smaller than the truth. Shadows now also
end on range circles, and a move crosses range events besides visibility events: it is also
sampled either side of those where the range polygon passes a reflex vertex in sight
(`Space.range_events_along`), and the others (the polygon touching a wall, passing a convex
corner or a window's end) are found by the bisection, which goes on while a step is not
exact. With a range, a U-component pairing two components with no gap in common is exact
when they share a point that the range polygon never reaches during the step (an evader
there is never seen). Soundness, again, rests on the union rule alone.

With one viewpoint in a simply connected floor whose view the range does not cut, components
are built directly: each gap's pocket is bounded by its window and the wall chain behind it
(checked to tile the floor with the view, else polygon overlay is used).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.errors import PlannerError
from planner.geometry import robust
from planner.geometry.visibility import (
    Walls,
    WallSegments,
    cast_rays,
    fan_hits,
    range_disk,
    ray_hits,
    unseen_part,
    vertex_sight,
    visibility_polygon,
    visible_area,
    walls_in_square,
    within_range,
)

MIN_COMPONENT_AREA_M2 = 1e-6
MIN_STEP_M = 0.01
JOIN_TRIES = 8  # `Apart`: segments tried per pair of shadow components
UNSOUND_STEP_M = 1e-6  # a hole that still fits beside a step this short is degenerate
EVENT_BRACKET_M = 1e-4  # samples this far either side of a visibility event
TANGENT_TOLERANCE_RAD = 0.05  # near-tangent bitangents count as events too
PROBE_M = 2e-3  # how far into a pocket its gap is probed
POCKET_AREA_TOLERANCE = 1e-6  # relative: direct pockets and the view must tile the floor
GapKey = tuple[int, int, int]  # (viewpoint index, wall vertex index, hidden side +1/-1)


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

    def corner_gaps(self, viewpoint) -> tuple[_Gaps, np.ndarray]:
        """The gaps (grazing ones included) seen from the corners of the error polygon round
        `viewpoint` against its sight walls, all corners at once, and which are gaps proper
        (not grazing); remembered for the last points asked (its view and its probes ask)."""
        return self._corner_gaps((float(viewpoint[0]), float(viewpoint[1])))

    @cached_property
    def _corner_gaps(self):
        def gaps(p: tuple[float, float]) -> tuple[_Gaps, np.ndarray]:
            return _gaps_from(self, self.error_corners(p), self.sight_walls(p))

        return lru_cache(maxsize=512)(gaps)

    def windows(self, sights: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """The window of every gap seen from each (corner, walls, reflex vertices) of `sights`
        (grazing ones included): the segment from the gap's vertex away from the corner up to
        the wall it meets, as start and end arrays."""
        starts, ends = [], []
        for v, walls, reflex in sights:
            gaps = _gaps(self, np.asarray(v, float), grazing=True, reflex=reflex, walls=walls)
            start, end, _ = self._windows_of(gaps, walls)
            starts.append(start)
            ends.append(end)
        if not starts:
            return np.zeros((0, 2)), np.zeros((0, 2))
        return np.concatenate(starts), np.concatenate(ends)

    def _windows_of(self, gaps: _Gaps, walls: Walls | WallSegments) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
            pts = np.asarray(ring.coords)[:-1]
            n = len(pts)
            prev = np.roll(pts, 1, axis=0)
            nxt = np.roll(pts, -1, axis=0)
            cross = (pts[:, 0] - prev[:, 0]) * (nxt[:, 1] - pts[:, 1]) - (pts[:, 1] - prev[:, 1]) * (
                nxt[:, 0] - pts[:, 0]
            )
            # Outer ring CCW, holes CW: the free space is on the left; a right turn is reflex.
            idx.extend(start + int(i) for i in np.nonzero(cross < 0)[0])
            start += n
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

    def step_sound(self, before: Shadow, after: Shadow, mover: int = 0, watched: Polygon | None = None) -> bool:
        """Whether every point of `watched` (default: the free space) that lies in neither
        shadow is seen from the whole straight step of drone `mover` between the two.

        A point p seen from both ends q, q' but hidden at some instant has an obstacle inside
        the triangle p, q, q' whose sides are free: a whole hole H. Then H lies on one side of
        the line qq', within the angle alpha at q and beta at q' (largest angles between qq'
        and H's hull), alpha + beta < pi, and p lies in the wedge beyond the apex of the
        triangle on qq' with those angles. The step is sound when no hole fits such a triangle
        or its wedge holds no point of `watched` outside both shadows. With a position error
        the triangle is the hull of the tube round the step and p (`planner.geometry.robust.step_danger`)."""
        if not self.hole_hulls:
            return True
        q = np.asarray(before.viewpoints[mover])
        q2 = np.asarray(after.viewpoints[mover])
        d = q2 - q
        length = float(np.hypot(*d))
        if length == 0.0:
            return True
        if self.position_error_m > 0.0:
            zones = robust.step_danger(np.stack([q, q2]), self.position_error_m, self.hole_hulls, self.reach_m)
            return self._hidden_clear(zones, before, after, watched)
        u = d / length
        n = np.array([-u[1], u[0]])
        reach = 2.0 * float(np.hypot(*np.subtract(self.free.bounds[2:], self.free.bounds[:2]))) + length
        wedges = []
        for hull in self.hole_hulls:
            rel = hull - q
            x, y = rel @ u, rel @ n
            if y.min() > 0:
                side = 1.0
            elif y.max() < 0:
                side, y = -1.0, -y
            else:
                continue
            alpha = float(np.arctan2(y, x).max())
            beta = float(np.arctan2(y, length - x).max())
            if alpha + beta >= math.pi - 1e-9:
                continue
            to_apex = length * math.sin(beta) / math.sin(alpha + beta)
            apex = np.array([to_apex * math.cos(alpha), to_apex * math.sin(alpha)])
            corners = [
                apex,
                apex + reach * np.array([math.cos(alpha), math.sin(alpha)]),
                apex + reach * np.array([-math.cos(beta), math.sin(beta)]),
            ]
            wedges.append(Polygon([q + c[0] * u + side * c[1] * n for c in corners]))
        return self._hidden_clear(wedges, before, after, watched)

    def _hidden_clear(self, wedges: list[Polygon], before: Shadow, after: Shadow, watched: Polygon | None) -> bool:
        """Whether the `wedges` (where a hole may hide a point mid-step) hold no point of
        `watched` outside both shadows."""
        if not wedges:
            return True
        hidden = shapely.union_all(wedges).intersection(self.free if watched is None else watched)
        for shadow in (before, after):
            if hidden.is_empty:
                return True
            for i in shadow.tree.query(hidden, predicate="intersects").tolist():
                hidden = hidden.difference(shadow.components[i])
        return hidden.area <= MIN_COMPONENT_AREA_M2


@dataclass(frozen=True, eq=False)
class Shadow:
    """The shadow components of the free space not seen from any of `viewpoints`."""

    viewpoints: tuple[tuple[float, float], ...]
    components: tuple[Polygon, ...]
    gaps: tuple[frozenset, ...]  # per component, the GapKeys bounding it

    @cached_property
    def tree(self) -> shapely.STRtree:
        return shapely.STRtree(self.components)

    @property
    def all_mask(self) -> int:
        return (1 << len(self.components)) - 1

    def region(self, mask: int):
        """The union of the components in `mask` (the contaminated area, for a label mask)."""
        return shapely.union_all([c for i, c in enumerate(self.components) if mask >> i & 1])


def shadow_at(space: Space, viewpoints) -> Shadow:
    """Shadow components for drones at `viewpoints` (all strictly inside the free space)."""
    viewpoints = tuple((float(x), float(y)) for x, y in viewpoints)
    if len(viewpoints) == 1 and not space.free.interiors and space.position_error_m == 0.0:
        p = viewpoints[0]
        if within_range(space.sight_walls(p), p, space.sensor_range_m):
            pockets = _pockets(space, np.asarray(p))
            if pockets is not None:
                c = np.round(shapely.get_coordinates(shapely.centroid([poly for _, poly in pockets])), 6)
                order = np.lexsort((c[:, 1], c[:, 0])).tolist()
                pocket_polys = tuple(pockets[i][1] for i in order)
                return Shadow(viewpoints, pocket_polys, tuple(frozenset([pockets[i][0]]) for i in order))
    unseen = unseen_part(space.free, [space.view(p) for p in viewpoints])
    comps = [g for g in shapely.get_parts(unseen) if g.geom_type == "Polygon" and g.area > MIN_COMPONENT_AREA_M2]
    comps.sort(key=lambda g: (round(g.centroid.x, 6), round(g.centroid.y, 6)))
    probes = [kp for k, p in enumerate(viewpoints) for kp in _sight_probes(space, k, p)] if comps else []
    return Shadow(viewpoints, tuple(comps), gap_labels(comps, probes))


def _sight_probes(space: Space, k: int, p: tuple[float, float]) -> list[tuple[GapKey, shapely.Point]]:
    """The gap probes of drone k at `p`: of the gaps seen from p itself, or with a position
    error from the corners of its error polygon (a gap seen from a corner bounds a robust
    shadow: that shadow holds the corner's). Without a range the corners' sight walls are
    all walls, so their gaps are those the view was built from."""
    if space.position_error_m <= 0.0:
        return _gap_probes(space, k, np.asarray(p))
    if space.sensor_range_m is None:
        gaps, strict = space.corner_gaps(p)
        return _probes(space, k, _subset(gaps, strict))
    return [kp for q in space.error_corners(p) for kp in _gap_probes(space, k, q)]


def gap_labels(comps: list[Polygon], probes: list[tuple[GapKey, shapely.Point]]) -> tuple[frozenset, ...]:
    """Per component, the GapKeys whose probe point lies inside it (the components are apart,
    so each probe lies in one at most)."""
    gaps: list[set] = [set() for _ in comps]
    if comps and probes:
        inside, owner = shapely.STRtree(comps).query([q for _, q in probes], predicate="within")
        for i, c in zip(inside.tolist(), owner.tolist()):
            gaps[c].add(probes[i][0])
    return tuple(frozenset(g) for g in gaps)


@dataclass(frozen=True)
class _Gaps:
    """The reflex vertices that are gaps seen from a point, as arrays: the wall vertex index,
    the hidden side (+1/-1), the unit ray direction, and the hidden neighbour index (the end of
    the wall edge that bounds the pocket next to the ray beyond the vertex)."""

    vertex: np.ndarray
    side: np.ndarray
    u: np.ndarray
    hidden: np.ndarray


def _gaps(
    space: Space,
    p: np.ndarray,
    hit: np.ndarray | None = None,
    *,
    grazing: bool = False,
    reflex: np.ndarray | None = None,
    walls: Walls | WallSegments | None = None,
) -> _Gaps:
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
    return gaps if grazing else _subset(gaps, strict)


def _gaps_from(space: Space, points: np.ndarray, walls: Walls | WallSegments) -> tuple[_Gaps, np.ndarray]:
    """`_gaps` (grazing ones included) from each of `points` (k x 2) against `walls`, in one
    cast, point after point, and which are gaps proper."""
    r_idx = space.reflex
    rel = space.walls.a[r_idx][None] - points[:, None]  # (k, r, 2)
    dist = np.hypot(rel[..., 0], rel[..., 1])
    hit = fan_hits(walls, points, np.arctan2(rel[..., 1], rel[..., 0])) if len(r_idx) else dist
    visible = (hit >= dist - 1e-7).ravel()
    return _gaps_of(space, np.tile(r_idx, len(points)), rel.reshape(-1, 2), dist.ravel(), visible)


def _subset(gaps: _Gaps, keep: np.ndarray) -> _Gaps:
    return _Gaps(gaps.vertex[keep], gaps.side[keep], gaps.u[keep], gaps.hidden[keep])


def _gaps_of(
    space: Space, r_idx: np.ndarray, rel: np.ndarray, dist: np.ndarray, visible: np.ndarray
) -> tuple[_Gaps, np.ndarray]:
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
    return _Gaps(ids, np.where(cn[js] > 0, 1, -1), u, nearer), strict


def _pockets(space: Space, p: np.ndarray) -> list[tuple[GapKey, Polygon]] | None:
    """Shadow components seen from p in a simply connected floor, built directly: each gap's
    pocket is bounded by its window (the ray beyond the gap vertex, up to the wall it hits) and
    the wall chain from the vertex round to that wall. None when a pocket comes out invalid
    (the caller then uses polygon overlay)."""
    a = space.walls.a
    n = len(a)
    if space.sensor_range_m is None:  # the sight walls are all walls: one cast for gaps and tiling
        hits, seen_m2 = vertex_sight(space.walls, (float(p[0]), float(p[1])))
        gaps = _gaps(space, p, hits[space.reflex])
    else:
        seen_m2 = visible_area(space.walls, (float(p[0]), float(p[1])))
        gaps = _gaps(space, p)
    i = gaps.vertex
    if len(i) == 0:
        # Nothing hidden, unless a gap was missed: from a point on the line of a wall, that wall
        # is seen edge-on and its corner fails the gap test. The view must fill the floor.
        return [] if _tiles(space, seen_m2, 0.0) else None
    origins = a[i] + 1e-9 * gaps.u
    dist, k = cast_rays(space.walls, origins, gaps.u)
    if ((k < 0) | (k == i) | (k == (i - 1) % n)).any():  # no wall hit, or a window grazes its own wall
        return None
    # Each ring: the wall chain from the gap vertex round to the wall hit (forward along the
    # ring or backward, towards the hidden neighbour), then the window's far end (index n + g
    # into the window ends after `a`); all rings at once, each closed by linearrings.
    forward = gaps.hidden == (i + 1) % n
    chain = np.where(forward, (k - i) % n + 1, (i - k - 1) % n + 1)
    ring_of = np.repeat(np.arange(len(i)), chain + 1)
    pos = np.arange(len(ring_of)) - np.repeat(np.cumsum(chain + 1) - (chain + 1), chain + 1)
    idx = np.where(pos < chain[ring_of], (i[ring_of] + np.where(forward, 1, -1)[ring_of] * pos) % n, n + ring_of)
    points = np.vstack([a, origins + dist[:, None] * gaps.u])
    pockets = shapely.polygons(shapely.linearrings(points[idx], indices=ring_of))
    if not shapely.is_valid(pockets).all():
        return None
    areas = shapely.area(pockets)
    if not _tiles(space, seen_m2, float(areas.sum())):
        return None
    keys = [(0, v, sd) for v, sd in zip(i.tolist(), gaps.side.tolist())]
    return [(key, poly) for key, poly, area in zip(keys, pockets, areas) if area > MIN_COMPONENT_AREA_M2]


def _tiles(space: Space, seen_m2: float, pockets_m2: float) -> bool:
    """Whether a view of `seen_m2` (the line-of-sight view) and pockets of `pockets_m2` tile the
    floor; anything else (degenerate rays, missed gaps) goes to polygon overlay."""
    return abs(space.free.area - seen_m2 - pockets_m2) <= POCKET_AREA_TOLERANCE * space.free.area


def _gap_probes(space: Space, k: int, p: np.ndarray) -> list[tuple[GapKey, shapely.Point]]:
    """(GapKey, point just inside the pocket) for each reflex vertex that is a gap seen from p."""
    return _probes(space, k, _gaps(space, p))


def _probes(space: Space, k: int, gaps: _Gaps) -> list[tuple[GapKey, shapely.Point]]:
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


Relation = tuple[int, ...]  # per component at the start, bitmask of components reached at the end


@dataclass(frozen=True, eq=False)
class Apart:
    """How far apart a seen strip must keep two shadow components for them to count as apart:
    a segment in the free space `free` shorter than `distance_m` from one to the other joins
    them. (A check on a raster of cells linked to their 8 neighbours where the segment between
    their centres lies in the free space lets contamination cross any strip that such a
    segment, at most sqrt(2) cells long, crosses.)
    Two components that touch at a wall vertex (a drone near a corner, its error disk astride
    both wall lines, hides both sides) are joined only when such a segment crosses the seen
    wedge between them there, not when it runs through the wall."""

    free: Polygon
    distance_m: float

    @cached_property
    def _corners(self) -> shapely.STRtree:
        """The wall vertices, indexed."""
        return shapely.STRtree(shapely.points(shapely.get_coordinates(self.free)))

    @cached_property
    def _known(self) -> dict[tuple[int, int], tuple[Polygon, Polygon, bool]]:
        """`joins` answers by the pair's ids (the pair kept, so the ids stay theirs): a
        sample's shadow takes part in two steps, a node's in every move from or to it."""
        return {}

    def joins(self, x: Polygon, y: Polygon) -> bool:
        """Whether x and y count as one (`_joins`), remembered."""
        key = (id(x), id(y))
        if key not in self._known:
            self._known[key] = (x, y, self._joins(x, y))
        return self._known[key][2]

    def _joins(self, x: Polygon, y: Polygon) -> bool:
        """Whether a segment in the free space shorter than `distance_m` (d) joins x and y:
        tried as the JOIN_TRIES shortest between the boundary points, every d / 4, of each
        within d of the other and farther than d / 8 from any wall vertex.
        (Where x and y meet at a vertex, each comes to it only within rounding, so a segment
        from right beside it may pass the vertex on either side; from farther out it runs
        through the wedge between them, in the free space, only where the wedge is narrower
        than a half-turn, and so may a link of the raster.)"""
        d = self.distance_m
        xs, ys = self._points_near(x, y), self._points_near(y, x)
        if len(xs) == 0 or len(ys) == 0:
            return False
        gap = np.hypot(xs[:, None, 0] - ys[None, :, 0], xs[:, None, 1] - ys[None, :, 1])
        # the shortest segments: across a strip, or round the vertex of a wedge
        flat = gap.ravel()
        order = np.argpartition(flat, JOIN_TRIES)[:JOIN_TRIES] if flat.size > JOIN_TRIES else np.arange(flat.size)
        order = order[flat[order] < d]
        if len(order) == 0:
            return False
        i, j = np.unravel_index(order, gap.shape)
        shapely.prepare(self.free)
        return bool(shapely.covers(self.free, shapely.linestrings(np.stack([xs[i], ys[j]], axis=1))).any())

    def _points_near(self, x: Polygon, y: Polygon) -> np.ndarray:
        """The boundary points of x, every d / 4, within d of y and farther than d / 8 from
        every wall vertex."""
        d = self.distance_m
        x0, y0, x1, y1 = y.bounds
        near = shapely.clip_by_rect(x.exterior, x0 - d, y0 - d, x1 + d, y1 + d)
        shapely.prepare(y)
        pts = shapely.points(shapely.get_coordinates(shapely.segmentize(near, d / 4)))
        pts = pts[shapely.dwithin(y, pts, d)]
        beside, _ = self._corners.query(pts, predicate="dwithin", distance=d / 8)
        return shapely.get_coordinates(np.delete(pts, beside))


def step_relation(
    before: Shadow,
    after: Shadow,
    range_m: float | None = None,
    reach_m: float = 0.0,
    apart: Apart | None = None,
) -> tuple[Relation, bool]:
    """Map of one step by the shadow-union rule, and whether it is exact (see module doc);
    `range_m` the drones' sensor range (it lets out-of-range evaders prove a link exact), and
    `reach_m` how far a drone may be from its nominal position. With `apart` the map also links
    the components (of either shadow) that `apart` joins across a thin seen strip; whether the
    step is exact is judged without those links (a finer step keeps them)."""
    nb, na = len(before.components), len(after.components)
    parent = list(range(nb + na))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    # With one viewpoint, two components bounded by the same gap both hold the wedge between
    # the gap's hidden wall edge and the ray past it, so they overlap: no geometry needed.
    single = len(before.viewpoints) == 1 and len(after.viewpoints) == 1
    if nb and na:
        bi, ai = after.tree.query(np.asarray(before.components, dtype=object), predicate="intersects")
        for i, j in zip(bi.tolist(), ai.tolist()):
            if find(i) == find(nb + j):
                continue
            if (single and before.gaps[i] & after.gaps[j]) or (
                before.components[i].intersection(after.components[j]).area > MIN_COMPONENT_AREA_M2
            ):
                parent[find(i)] = find(nb + j)
    groups: dict[int, list[int]] = {}
    for i in range(nb + na):
        groups.setdefault(find(i), []).append(i)
    exact = True
    for members in groups.values():
        b = [m for m in members if m < nb]
        a = [m - nb for m in members if m >= nb]
        if len(b) > 1 or len(a) > 1:
            exact = False
            break
        if b and a and not (before.gaps[b[0]] & after.gaps[a[0]]):
            if range_m is None or not _out_of_range(before, after, b[0], a[0], range_m, reach_m):
                exact = False
                break
    if apart is not None and nb + na > 1:
        comps = before.components + after.components
        near_i, near_j = shapely.STRtree(comps).query(comps, predicate="dwithin", distance=apart.distance_m)
        for i, j in zip(near_i.tolist(), near_j.tolist()):
            if i < j and find(i) != find(j) and apart.joins(comps[i], comps[j]):
                parent[find(i)] = find(j)
        groups = {}
        for i in range(nb + na):
            groups.setdefault(find(i), []).append(i)
    rel = [0] * nb
    for members in groups.values():
        mask = 0
        for m in members:
            if m >= nb:
                mask |= 1 << (m - nb)
        for m in members:
            if m < nb:
                rel[m] = mask
    return tuple(rel), exact


def _out_of_range(before: Shadow, after: Shadow, i: int, j: int, range_m: float, reach_m: float = 0.0) -> bool:
    """Whether components i (before) and j (after) share a point that no moving drone's range
    polygon reaches during its step: an evader there is never seen (the static drones did not
    see it at the start), so no finer step drops the link i -> j."""
    moved = [(p, q) for p, q in zip(before.viewpoints, after.viewpoints) if p != q]
    both = before.components[i].intersection(after.components[j])
    if not moved:
        return both.area > MIN_COMPONENT_AREA_M2
    # The range polygon is convex: over the step it sweeps the hull of its two ends (grown by
    # how far a drone may be from its nominal position, `reach_m`).
    r = range_m + reach_m
    reach = shapely.union_all(
        [shapely.convex_hull(shapely.union(range_disk(p, r), range_disk(q, r))) for p, q in moved]
    )
    return both.difference(reach).area > MIN_COMPONENT_AREA_M2


def compose(first: Relation, second: Relation) -> Relation:
    out = []
    for mask in first:
        m = 0
        j = 0
        while mask:
            if mask & 1:
                m |= second[j]
            mask >>= 1
            j += 1
        out.append(m)
    return tuple(out)


def transpose(rel: Relation, n_after: int) -> Relation:
    """The map of the reverse move: j reaches i iff i reached j."""
    out = [0] * n_after
    for i, mask in enumerate(rel):
        for j in range(n_after):
            if mask >> j & 1:
                out[j] |= 1 << i
    return tuple(out)


def apply(relation: Relation, contaminated: int) -> int:
    """Labels after a move: the components reached from a contaminated one."""
    out = 0
    i = 0
    while contaminated:
        if contaminated & 1:
            out |= relation[i]
        contaminated >>= 1
        i += 1
    return out


def move_relation(
    space: Space,
    start: Shadow,
    end: Shadow,
    *,
    min_step_m: float = MIN_STEP_M,
    apart: Apart | None = None,
    cache=None,
    check=None,
) -> Relation:
    """Conservative (and, down to `min_step_m`, exact) label map for a straight single-drone
    move; with `apart` it also links the components of either end of any step that `apart`
    joins.

    `start` and `end` are shadows of one viewpoint each; `cache` maps points to shadows;
    `check()` is called before each new sample (it may raise to stop the work).
    """
    p0 = np.asarray(start.viewpoints[0])
    p1 = np.asarray(end.viewpoints[0])
    length = float(np.hypot(*(p1 - p0)))
    cache = {} if cache is None else cache
    reach_m = space.error_reach_m if space.position_error_m else 0.0

    def shadow(t: float) -> Shadow:
        q = tuple(np.round(p0 + t * (p1 - p0), 9))
        if q not in cache:
            if check is not None:
                check()
            cache[q] = shadow_at(space, [q])
        return cache[q]

    def refine(t0: float, s0: Shadow, t1: float, s1: Shadow) -> Relation:
        rel, exact = step_relation(s0, s1, space.sensor_range_m, reach_m, apart)
        seg = (t1 - t0) * length
        if (exact or seg <= min_step_m) and space.step_sound(s0, s1):
            return rel
        if seg <= UNSOUND_STEP_M:
            raise PlannerError(
                f"a step of {seg:.1e} m near {tuple(s0.viewpoints[0])} still passes a hole: the floor is degenerate"
            )
        tm = (t0 + t1) / 2
        sm = shadow(tm)
        return compose(refine(t0, s0, tm, sm), refine(tm, sm, t1, s1))

    # Sample closely either side of every event; bisect wherever a step is not provably exact.
    ts = [0.0]
    half = EVENT_BRACKET_M / max(length, 1e-12)
    for te in space.events_along(p0, p1):
        for t in (te - half, te + half):
            if ts[-1] + 1e-12 < t < 1.0:
                ts.append(float(t))
    ts.append(1.0)
    samples = [start] + [shadow(t) for t in ts[1:-1]] + [end]
    rel: Relation | None = None
    for t0, s0, t1, s1 in zip(ts, samples, ts[1:], samples[1:]):
        step = refine(t0, s0, t1, s1)
        rel = step if rel is None else compose(rel, step)
    assert rel is not None  # ts holds at least the two ends: one step at least
    return rel
