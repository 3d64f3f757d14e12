"""Validation and cleaning of raw floor rings: every problem is one line naming file, ring, vertex.

A `RawFloor` holds rings as read from a file (local metres, vertex order and indices as in the
file). `validate` cleans them (closing duplicate, consecutive duplicates and collinear vertices
dropped) and checks that they bound one valid polygon with holes, raising `FloorPlanError`
otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon

from planner.errors import FloorPlanError
from planner.floors.geodesy import LocalFrame
from planner.points import Point

EPS_M = 1e-6
"""Two vertices closer than this are duplicates; a vertex this close to its neighbours' line is collinear."""

MIN_AREA_M2 = 1e-6
"""A ring enclosing less than this is treated as having zero area."""


@dataclass(frozen=True)
class RawRing:
    """One ring as read: `label` says where it is in the file (e.g. "outer", "holes[2]")."""

    label: str
    points: tuple[Point, ...]


@dataclass(frozen=True)
class RawFloor:
    """Rings as read, in local metres; `frame`/`scale` turn points back into file coordinates."""

    source: str
    outer: RawRing
    holes: tuple[RawRing, ...] = ()
    scale: float = 1.0
    """File units per metre (100 for cm); unused when `frame` is set."""
    frame: LocalFrame | None = None
    """Set when the file holds lon/lat: messages then quote lon/lat."""

    def where(self, p: Point) -> str:
        """A point in the file's own coordinates, for messages."""
        if self.frame is not None:
            lon, lat = self.frame.to_geo(p[0], p[1])
            return f"(lon {float(lon):.7f}, lat {float(lat):.7f})"
        return f"({p[0] * self.scale:.6g}, {p[1] * self.scale:.6g})"

    def fail(self, ring: RawRing | None, problem: str, vertex: int | None = None) -> FloorPlanError:
        """The error for `problem`, located at `ring` and its file vertex index `vertex`."""
        place = self.source
        if ring is not None:
            place += f": {ring.label}"
            if vertex is not None:
                place += f", vertex {vertex} at {self.where(ring.points[vertex])}"
        return FloorPlanError(f"{place}: {problem}")


@dataclass(frozen=True)
class CleanRing:
    """A ring after cleaning: its points and, for each, its vertex index in the file."""

    raw: RawRing
    points: tuple[Point, ...]
    index: tuple[int, ...]


def check_values(floor: RawFloor) -> None:
    """Every coordinate finite, every ring with at least 3 distinct vertices."""
    for ring in (floor.outer, *floor.holes):
        for i, (x, y) in enumerate(ring.points):
            if not (math.isfinite(x) and math.isfinite(y)):
                bad = x if not math.isfinite(x) else y
                raise FloorPlanError(
                    f"{floor.source}: {ring.label}, vertex {i}: coordinate is {bad!r} (not a finite number)"
                )
        distinct = {(round(x, 6), round(y, 6)) for x, y in ring.points}  # to EPS_M
        if len(distinct) < 3:
            raise floor.fail(ring, f"only {len(distinct)} distinct vertices; a ring needs at least 3")


def check_span(floor: RawFloor, *, max_span_m: float, min_span_m: float, hint_large: str, hint_small: str) -> None:
    """The floor's bounding box must be between `min_span_m` (either side) and `max_span_m` (both)."""
    pts = np.array(floor.outer.points + tuple(p for h in floor.holes for p in h.points), float)
    with np.errstate(over="ignore"):
        w, h = np.ptp(pts[:, 0]), np.ptp(pts[:, 1])
    if max(w, h) > max_span_m:
        raise FloorPlanError(f"{floor.source}: floor spans {w / 1000:.3g} km x {h / 1000:.3g} km: {hint_large}")
    if max(w, h) < min_span_m:
        raise FloorPlanError(f"{floor.source}: floor spans only {w:.3g} m x {h:.3g} m: {hint_small}")


def clean_ring(ring: RawRing) -> CleanRing:
    """Drop the closing duplicate, consecutive duplicates and collinear vertices (not spikes)."""
    idx = list(range(len(ring.points)))
    pts = np.array(ring.points, float).reshape(-1, 2)
    changed = True
    while changed and len(idx) >= 3:
        changed = False
        # duplicates of the next vertex (cyclically: this also drops the closing duplicate)
        dup = np.hypot(*(pts - np.roll(pts, -1, axis=0)).T) <= EPS_M
        if dup.all():
            dup[-1] = False
        if dup.any():
            keep = ~dup
            pts, idx, changed = pts[keep], [i for i, k in zip(idx, keep) if k], True
            continue
        prev, nxt = np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0)
        a, b = pts - prev, nxt - pts
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        chord = np.hypot(*(nxt - prev).T)
        forward = (a * b).sum(axis=1) > 0
        collinear = forward & (np.abs(cross) <= EPS_M * np.maximum(chord, EPS_M))
        if collinear.any() and len(idx) - collinear.sum() >= 2:
            keep = ~collinear
            pts, idx, changed = pts[keep], [i for i, k in zip(idx, keep) if k], True
    return CleanRing(ring, tuple((float(x), float(y)) for x, y in pts), tuple(idx))


def _check_ring(floor: RawFloor, ring: CleanRing) -> None:
    raw = ring.raw
    if len(ring.points) < 3:
        raise floor.fail(raw, "zero area: all vertices lie on one line")
    _check_simple(floor, ring)
    area = Polygon(ring.points).area
    if area < MIN_AREA_M2:
        raise floor.fail(raw, f"zero area ({area:.3g} m2)")


def _check_simple(floor: RawFloor, ring: CleanRing) -> None:
    """No edge may cross or touch a non-adjacent edge; adjacent edges may not fold back."""
    pts = np.array(ring.points)
    n = len(pts)
    segs = shapely.linestrings(np.stack([pts, np.roll(pts, -1, axis=0)], axis=1))
    i, j = shapely.STRtree(segs).query(segs, predicate="intersects")
    sel = i < j
    i, j = i[sel], j[sel]
    adjacent = (j == i + 1) | ((i == 0) & (j == n - 1))
    for a, b in sorted(zip(i[adjacent], j[adjacent])):
        meet = segs[a].intersection(segs[b])
        if meet.length > 0:
            shared = b if b == a + 1 else a  # the vertex the two edges share
            raise floor.fail(ring.raw, "the ring doubles back on itself here (zero-width spike)", ring.index[shared])
    crossings = sorted(zip(i[~adjacent], j[~adjacent]))
    if crossings:
        a, b = crossings[0]
        meet = segs[a].intersection(segs[b])
        at = meet.representative_point() if not meet.is_empty else ShapelyPoint(pts[a])
        ia, ib = ring.index[a], ring.index[(a + 1) % n]
        ja, jb = ring.index[b], ring.index[(b + 1) % n]
        raise floor.fail(
            ring.raw,
            f"self-intersection at {floor.where((at.x, at.y))}: edge {ia}-{ib} meets edge {ja}-{jb}",
        )


def _nearest_vertex(ring: CleanRing, p: ShapelyPoint) -> int:
    """Position in `ring.points` of the vertex nearest to `p`."""
    d = np.hypot(*(np.array(ring.points) - (p.x, p.y)).T)
    return int(np.argmin(d))


def _located(floor: RawFloor, ring: CleanRing, at, problem: str) -> FloorPlanError:
    """`problem` located at the vertex of `ring` nearest to geometry `at`."""
    p = at.representative_point() if not isinstance(at, ShapelyPoint) else at
    k = _nearest_vertex(ring, p)
    return floor.fail(ring.raw, problem.format(at=floor.where((p.x, p.y))), ring.index[k])


def _check_holes(floor: RawFloor, outer: CleanRing, holes: list[CleanRing]) -> None:
    shell = Polygon(outer.points)
    hole_polys = [Polygon(h.points) for h in holes]
    for h, hp in zip(holes, hole_polys):
        if not shell.intersects(hp):
            raise floor.fail(h.raw, "hole lies outside the outer ring")
        if not shell.contains(hp):
            raise _located(floor, h, hp.difference(shell), "hole overlaps the outer ring near {at}")
        touch = hp.boundary.intersection(shell.boundary)
        if not touch.is_empty:
            raise _located(floor, h, touch, "hole touches the outer ring at {at}; rings must not touch")
    if len(holes) < 2:
        return
    tree = shapely.STRtree(hole_polys)
    i, j = tree.query(hole_polys, predicate="intersects")
    for a, b in sorted((a, b) for a, b in zip(i, j) if a < b):
        ha, hb = hole_polys[a], hole_polys[b]
        common = ha.intersection(hb)
        if common.area > 0 or ha.contains(hb) or hb.contains(ha):
            where = common if not common.is_empty else hb
            raise _located(floor, holes[b], where, f"hole overlaps {holes[a].raw.label} near {{at}}")
        raise _located(floor, holes[b], common, f"hole touches {holes[a].raw.label} at {{at}}; rings must not touch")


def validate(floor: RawFloor) -> tuple[tuple[Point, ...], tuple[tuple[Point, ...], ...]]:
    """Cleaned outer ring and holes of a valid floor (orientation not yet fixed)."""
    check_values(floor)
    outer = clean_ring(floor.outer)
    holes = [clean_ring(h) for h in floor.holes]
    for ring in (outer, *holes):
        _check_ring(floor, ring)
    _check_holes(floor, outer, holes)
    poly = Polygon(outer.points, [h.points for h in holes])
    if not poly.is_valid:  # every known cause is reported above; this names anything left
        raise floor.fail(None, f"invalid polygon: {shapely.is_valid_reason(poly)}")
    return outer.points, tuple(h.points for h in holes)
