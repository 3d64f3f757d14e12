"""Region decomposition: a floor cut at its doors into dead-end rooms and the core between them.

A door is a chord of the free space F between two reflex vertices of one ring, at most
`MAX_DOOR_M` long, lying inside F. Such a chord splits F in two; the side without holes (on a
hole's ring: the side that is not the hole) and at most `MAX_ROOM_SHARE` of F's area is a
dead end: an evader inside it can leave only through the door. The maximal dead ends that do
not overlap are the rooms (a room inside a room belongs to the outer one, whose own floor can
be decomposed in turn); the rest of F is the core. The region graph joins the core to each
room by its door.

For each room, `door_point` is a flyable point just inside it, on the door's axis, that sees
as much of the room as such a point can, and `outside_point` a flyable point just outside
the door: where routes enter and leave the room.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from planner.geometry.visibility import Walls, visible_area
from planner.search.critical_points import CriticalPoint, critical_points
from planner.search.space import Space

MAX_DOOR_M = 1.6
MAX_ROOM_SHARE = 0.34  # a room is at most this share of the floor (bigger sides are the core)
MIN_ROOM_M2 = 1.0
ENTRY_STEP_M = 0.05
ENTRY_DEPTH_M = 1.5  # how far past the door a room's entry point is looked for
MARGIN_M = 0.05


@dataclass(frozen=True, eq=False)
class Room:
    """A dead end of the floor behind `door` (a chord of the free space)."""

    polygon: Polygon
    door: tuple[tuple[float, float], tuple[float, float]]
    door_point: tuple[float, float]  # flyable, just inside
    outside_point: tuple[float, float]  # flyable, just outside

    @property
    def door_line(self) -> LineString:
        return LineString(self.door)


@dataclass(frozen=True, eq=False)
class Regions:
    rooms: tuple[Room, ...]
    core: Polygon  # the free space outside every room


def decompose(space: Space, flyable, clearance_m: float) -> Regions:
    """The rooms of `space` (its free space F) and its core; `flyable` is where a drone's
    centre may be (entry points must lie in it, else the room is left in the core)."""
    free = space.free
    rings = [np.asarray(r.coords)[:-1] for r in [free.exterior, *free.interiors]]
    starts = np.cumsum([0] + [len(r) for r in rings])
    a = space.walls.a
    reflex = [int(i) for i in space.reflex]
    if len(reflex) < 2:
        return Regions((), free)
    pts = shapely.points(a[reflex])
    left, right = shapely.STRtree(pts).query(pts, predicate="dwithin", distance=MAX_DOOR_M)
    pairs = [(reflex[i], reflex[j]) for i, j in zip(left.tolist(), right.tolist()) if i < j]
    ring_of = np.searchsorted(starts, np.arange(len(a)), side="right") - 1
    pairs = [(i, j) for i, j in pairs if ring_of[i] == ring_of[j]]
    if not pairs:
        return Regions((), free)
    chords = shapely.linestrings([[a[i], a[j]] for i, j in pairs])
    shapely.prepare(free)
    inside = shapely.covers(free, chords) & ~shapely.covers(free.boundary, chords)
    candidates = []
    for (i, j), ok in zip(pairs, inside):
        if ok:
            side = _dead_end(rings, starts, ring_of, i, j, free)
            if side is not None and MIN_ROOM_M2 <= side.area <= MAX_ROOM_SHARE * free.area:
                candidates.append((side, (tuple(a[i]), tuple(a[j]))))
    # Maximal dead ends first; a candidate overlapping a chosen room is inside it (or crosses it).
    candidates.sort(key=lambda c: -c[0].area)
    chosen: list[Room] = []
    tree_items: list[Polygon] = []
    inner = flyable.buffer(-1e-3)
    shapely.prepare(inner)
    for poly, door in candidates:
        probe = poly.buffer(-1e-6)
        if tree_items and shapely.intersects(np.asarray(tree_items, dtype=object), probe).any():
            continue
        room = _room(poly, door, inner, clearance_m)
        if room is not None:
            chosen.append(room)
            tree_items.append(probe)
    if not chosen:
        return Regions((), free)
    core = free.difference(shapely.union_all([r.polygon for r in chosen]))
    return Regions(tuple(chosen), core)


def _dead_end(rings, starts, ring_of, i: int, j: int, free: Polygon) -> Polygon | None:
    """The side of the chord (vertices i, j of one ring) that holds no hole, as a polygon;
    None when both sides hold one or the side is not a valid polygon."""
    k = int(ring_of[i])
    ring = rings[k]
    lo, hi = sorted((i - int(starts[k]), j - int(starts[k])))
    sides = [Polygon(ring[lo : hi + 1]), Polygon(np.vstack([ring[hi:], ring[: lo + 1]]))]
    others = [Polygon(r) for m, r in enumerate(rings[1:], start=1) if m != k]
    # The smaller side first: the other (most of the floor) is checked only where it fails.
    for side in sorted(sides, key=lambda g: g.area):
        if side.area <= 0 or not side.is_valid:
            continue
        if any(side.contains(h.representative_point()) for h in others):
            continue
        # On a hole's ring, one side is the dead end and the other wraps the hole itself.
        if k != 0 and not free.contains(side.representative_point()):
            continue
        return shapely.geometry.polygon.orient(side, 1.0)
    return None


def _room(poly: Polygon, door, inner, clearance_m: float) -> Room | None:
    """The room behind `door` with its entry points; None when no flyable point is found just
    inside and just outside the door (a door too narrow to fly through)."""
    (ax, ay), (bx, by) = door
    mx, my = (ax + bx) / 2, (ay + by) / 2
    length = math.hypot(bx - ax, by - ay)
    nx_, ny_ = -(by - ay) / length, (bx - ax) / length
    probe = Point(mx + 1e-3 * nx_, my + 1e-3 * ny_)
    if not poly.buffer(1e-9).contains(probe):
        nx_, ny_ = -nx_, -ny_
    walls = Walls(poly)
    best, best_area = None, -1.0
    d = clearance_m + MARGIN_M
    while d <= ENTRY_DEPTH_M + 1e-9:
        q = (mx + d * nx_, my + d * ny_)
        if inner.contains(Point(q)) and poly.contains(Point(q)):
            area = visible_area(walls, q)
            if area > best_area * (1 + 1e-6) + 1e-9:
                best, best_area = q, area
            if area >= poly.area * (1 - 1e-9):
                break  # sees the whole room: no deeper point sees more
        d += ENTRY_STEP_M
    out = (mx - (clearance_m + MARGIN_M) * nx_, my - (clearance_m + MARGIN_M) * ny_)
    if best is None or not inner.contains(Point(out)):
        return None
    return Room(poly, door, (float(best[0]), float(best[1])), (float(out[0]), float(out[1])))


def core_points(
    regions: Regions,
    flyable,
    clearance_m: float,
    check=None,
    sensor_range_m: float | None = None,
    position_error_m: float = 0.0,
) -> list[CriticalPoint]:
    """Viewpoints of the core: its critical points as a floor of its own (every door shut), for
    drones seeing within `sensor_range_m`, `clearance_m` from its walls and from the shut doors
    (a point nearer a door line than a position error leaves the core's free space)."""
    core = regions.core
    if core.geom_type != "Polygon" or core.is_empty:
        return []
    inside = flyable.intersection(core.buffer(-clearance_m, join_style="mitre"))
    parts = [g for g in shapely.get_parts(inside) if g.geom_type == "Polygon" and g.area > 1e-4]
    if not parts:
        return []
    fly = max(parts, key=lambda g: g.area)
    return list(critical_points(Space(core, sensor_range_m, position_error_m), fly, clearance_m, check=check))
