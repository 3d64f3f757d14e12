"""How shadow components evolve along a move: the label map of a step, and of a whole move.

The information state of a search is a label per shadow component: contaminated (the evader
may be there) or clear. Following Guibas, LaValle et al., a move from q to q' maps labels
conservatively: over a step, an arbitrarily fast evader can reach any point of the free space
that is unseen at q or at q' and connected to where it was (the union U of both shadows), so a
component at q' is contaminated iff its U-component holds a contaminated component at q. This
is sound when every point seen from both q and q' is seen from the whole step: always in a
simply connected floor (the triangle q, q', x lies in it); with holes a step is cut until no
hole can hide such a point (`step_sound`). A move is sampled either side of every visibility event it crosses
(edge extensions and bitangents at reflex vertices, `Space.event_rays`), and steps are bisected
until each U-component pairs at most one component on each side that share a gap (the same
reflex vertex, hidden edge on the same side): then the evader behind that gap can stay hidden
for the whole step, and the step's map is exact. Soundness never rests on the event list or on
gaps, only on the union rule.

With a sensor range R (`Space.sensor_range_m`) a drone sees a point when it is in sight and
within R of its centre. The union rule stays sound: the distance to a point is convex along a
straight step, so a point within R of both ends is within R of the whole step, and a point seen
from both ends can only be hidden in between by sight, which `step_sound` rules out as
before. Views are clipped to a polygon inscribed in the range disk (`planner.geometry.visibility`), a
part of what the sensor sees, so shadows are never smaller than the truth. Shadows now also
end on range circles, and a move crosses range events besides visibility events: it is also
sampled either side of those where the range polygon passes a reflex vertex in sight
(`Space.range_events_along`), and the others (the polygon touching a wall, passing a convex
corner or a window's end) are found by the bisection, which goes on while a step is not
exact. With a range, a U-component pairing two components with no gap in common is exact
when they share a point that the range polygon never reaches during the step (an evader
there is never seen). Soundness, again, rests on the union rule alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.errors import PlannerError
from planner.geometry import robust
from planner.geometry.visibility import (
    range_disk,
)
from planner.search.shadows import Shadow, shadow_at
from planner.search.space import MIN_COMPONENT_AREA_M2, Space

MIN_STEP_M = 0.01
JOIN_TRIES = 8  # `Apart`: segments tried per pair of shadow components
UNSOUND_STEP_M = 1e-6  # a hole that still fits beside a step this short is degenerate
EVENT_BRACKET_M = 1e-4  # samples this far either side of a visibility event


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
    """The map of `first` then `second`: each start component to what its reach reaches."""
    return tuple(apply(second, mask) for mask in first)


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
        if (exact or seg <= min_step_m) and step_sound(space, s0, s1):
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


def step_sound(space: Space, before: Shadow, after: Shadow, mover: int = 0, watched: Polygon | None = None) -> bool:
    """Whether every point of `watched` (default: the free space) that lies in neither
    shadow is seen from the whole straight step of drone `mover` between the two.

    A point p seen from both ends q, q' but hidden at some instant has an obstacle inside
    the triangle p, q, q' whose sides are free: a whole hole H. Then H lies on one side of
    the line qq', within the angle alpha at q and beta at q' (largest angles between qq'
    and H's hull), alpha + beta < pi, and p lies in the wedge beyond the apex of the
    triangle on qq' with those angles. The step is sound when no hole fits such a triangle
    or its wedge holds no point of `watched` outside both shadows. With a position error
    the triangle is the hull of the tube round the step and p (`planner.geometry.robust.step_danger`)."""
    if not space.hole_hulls:
        return True
    q = np.asarray(before.viewpoints[mover])
    q2 = np.asarray(after.viewpoints[mover])
    d = q2 - q
    length = float(np.hypot(*d))
    if length == 0.0:
        return True
    if space.position_error_m > 0.0:
        zones = robust.step_danger(np.stack([q, q2]), space.position_error_m, space.hole_hulls, space.reach_m)
        return _hidden_clear(space, zones, before, after, watched)
    u = d / length
    n = np.array([-u[1], u[0]])
    reach = 2.0 * float(np.hypot(*np.subtract(space.free.bounds[2:], space.free.bounds[:2]))) + length
    wedges = []
    for hull in space.hole_hulls:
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
    return _hidden_clear(space, wedges, before, after, watched)


def _hidden_clear(space: Space, wedges: list[Polygon], before: Shadow, after: Shadow, watched: Polygon | None) -> bool:
    """Whether the `wedges` (where a hole may hide a point mid-step) hold no point of
    `watched` outside both shadows."""
    if not wedges:
        return True
    hidden = shapely.union_all(wedges).intersection(space.free if watched is None else watched)
    for shadow in (before, after):
        if hidden.is_empty:
            return True
        for i in shadow.tree.query(hidden, predicate="intersects").tolist():
            hidden = hidden.difference(shadow.components[i])
    return hidden.area <= MIN_COMPONENT_AREA_M2
