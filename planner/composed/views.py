"""Visibility polygons of many viewpoints on one large floor, each computed once and only
against the walls it can see.

Rooms are dead ends behind doors (`planner.composed.regions`), so every sight line that leaves a room
crosses its door: from a point in room j only j's walls and the walls meeting the cone from
the point through j's door can be seen (or stop a ray); from a point in the core, the core's
walls and, in each room i, the walls meeting the cone through i's door. Casting rays against
that subset gives the same visibility polygon as against every wall: any ray's nearest wall
lies in the subset, and so does every vertex the polygon turns at.

With `window_m`, a view is the part of the visibility polygon within that distance of the
viewpoint along either axis (the square's sides are cast against as walls too): exactly the
visibility polygon clipped to the square, since a sight line inside the convex square meets
no wall outside it. A clipped view sees less than the drone does, so whatever follows
contamination with clipped views stays conservative, and a view then costs what the walls
near it cost, not the whole floor. With a sensor range R the window is at most R wide each
way, which leaves every view as it is (the range polygon lies inside that square).

With a position error (`Space.position_error_m`) a view is the robust one
(`planner.geometry.robust.robust_view`): the views of the error polygon's corners, each against the
walls that corner may see, intersected, less the holes' cones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely

from planner.composed.regions import Regions
from planner.geometry import robust
from planner.geometry.visibility import SEEN_SNAP_M, Walls, WallSegments, visibility_polygon, walls_in_square
from planner.points import Point
from planner.search.space import Space

SIMPLIFY_M = 1e-9
CHUNK = 16  # views per task when they are computed ahead
CONE_ARC_POINTS = 5  # a door cone's far side: 4 edges round its circle, each under a quarter turn


class ViewCache:
    """`view(p)`: the region of the free space seen from p (within the space's sensor range),
    cached by point."""

    def __init__(self, space: Space, regions: Regions | None = None, *, window_m: float | None = None):
        self.space = space
        rng = space.sensor_range_m
        # The range polygon lies in the square of its radius: a window that size changes no view.
        self.window_m = rng if rng is not None and (window_m is None or rng < window_m) else window_m
        self._views: dict[Point, object] = {}
        self._snapped: dict[Point, object] = {}
        walls = space.walls
        self._a, self._b = walls.a, walls.b
        rooms = regions.rooms if regions is not None else ()
        self._rooms = shapely.STRtree([r.polygon.buffer(1e-7) for r in rooms]) if rooms else None
        self._doors = np.asarray([r.door for r in rooms], dtype=float).reshape(-1, 2, 2)
        self._owner = np.full(len(self._a), -1)
        self._lines = shapely.linestrings(np.stack([self._a, self._b], axis=1))
        self._wall_tree = shapely.STRtree(self._lines)
        self._reach = float(np.hypot(*np.subtract(space.free.bounds[2:], space.free.bounds[:2]))) * 2 + 1
        if self._rooms is not None:
            mids = shapely.points((self._a + self._b) / 2)
            wall, room = self._rooms.query(mids, predicate="within")
            self._owner[wall] = room

    def view(self, p: Point):
        if p not in self._views:
            self._views[p] = _views_of([self._task(p)])[0]
        return self._views[p]

    def prefetch(self, points, mapper: Callable = map) -> None:
        """Compute the views of `points` at once, in chunks run by `mapper` (a pool's map)."""
        todo = [p for p in dict.fromkeys(points) if p not in self._views]
        jobs = [[self._task(p) for p in todo[k : k + CHUNK]] for k in range(0, len(todo), CHUNK)]
        for job, polys in zip(jobs, mapper(_views_of, jobs)):
            self._views.update(zip((t.point for t in job), polys))

    def _task(self, p: Point) -> _ViewTask:
        space = self.space
        if space.position_error_m <= 0.0:
            return _ViewTask(p, self._walls_for(p), space.sensor_range_m)
        # The windows of the gaps each corner sees, found here; the view itself on a worker.
        reflex, prev = space.reflex, space.neighbours[0]
        sights = []
        for x, y in space.error_corners(p):
            v = (float(x), float(y))
            keep = self._keep(v)
            sights.append((v, self._walls_for(v), reflex[keep[reflex] | keep[prev[reflex]]]))
        win_a, win_b = space.windows(sights)
        corners = np.asarray([v for v, _, _ in sights])
        return _ViewTask(
            p,
            self._walls_for(p),
            space.sensor_range_m,
            (win_a, win_b, space.error_reach_m, corners, space.hole_points, space.reach_m),
        )

    def snapped(self, p: Point):
        """The view grown by `SEEN_SNAP_M` (what `unseen_part` takes away)."""
        if p not in self._snapped:
            self._snapped[p] = self.view(p).buffer(SEEN_SNAP_M, quad_segs=1)
        return self._snapped[p]

    def _walls_for(self, p: Point):
        walls = self._culled(p)
        if self.window_m is None:
            return walls
        return walls_in_square(walls, p, self.window_m)

    def _culled(self, p: Point):
        """The walls p may see (`_keep`)."""
        keep = self._keep(p)
        if self.window_m is None and keep.all():
            return self.space.walls
        return WallSegments(self._a[keep], self._b[keep])

    def _keep(self, p: Point) -> np.ndarray:
        """Which walls p may see: within the window (the walls `walls_in_square` keeps), and
        behind a door only those in the cone through it."""
        q = np.asarray(p, dtype=float)
        near = self._near(q)
        if self._rooms is None:
            return near
        inside = self._rooms.query(shapely.Point(p), predicate="intersects")
        if len(inside) > 1:
            return near
        if len(inside) == 1:
            j = int(inside[0])
            cone = self._cones(q, self._doors[j : j + 1])[0]
            if cone is None:
                return near
            keep = self._owner == j
            keep[self._wall_tree.query(cone, predicate="intersects")] = True
            keep &= near
        else:
            room_walls = np.flatnonzero(near & (self._owner >= 0))
            rooms = np.unique(self._owner[room_walls])
            cones = self._cones(q, self._doors[rooms])
            if any(c is None for c in cones):
                return near
            cone_of = np.empty(len(self._doors), dtype=object)
            cone_of[rooms] = cones
            keep = near & (self._owner == -1)
            keep[room_walls[shapely.intersects(self._lines[room_walls], cone_of[self._owner[room_walls]])]] = True
        return keep

    def _near(self, q: np.ndarray) -> np.ndarray:
        """The walls whose boxes meet the window round q (without a window, every wall)."""
        if self.window_m is None:
            return np.ones(len(self._a), dtype=bool)
        lo, hi = q - self.window_m, q + self.window_m
        a, b = self._a, self._b
        return (np.minimum(a, b) <= hi).all(axis=1) & (np.maximum(a, b) >= lo).all(axis=1)

    def _cones(self, q: np.ndarray, doors: np.ndarray) -> list:
        """For each door (a, b): the region beyond it seen through it from q (None when q is on
        the door's line), out to `_reach` from q in every direction. Its far side is a polygon
        round that circle, not one chord from ray to ray: near its door the wedge is wide, and
        such a chord passes close to q and leaves out walls that stop the rays beyond it."""
        a, b = doors[:, 0], doors[:, 1]
        da, db = a - q, b - q
        cross = da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0]
        spread = np.arctan2(cross, (da * db).sum(axis=1))  # from ray a to ray b, under half a turn
        angles = np.arctan2(da[:, 1], da[:, 0])[:, None] + spread[:, None] * np.linspace(1, 0, CONE_ARC_POINTS)
        radius = self._reach / np.cos(spread / (2 * (CONE_ARC_POINTS - 1)))  # circumscribes the circle
        far = q + radius[:, None, None] * np.stack([np.cos(angles), np.sin(angles)], axis=2)
        rings = np.concatenate([a[:, None], b[:, None], far], axis=1)  # a, b, beyond b ... beyond a
        polys = shapely.polygons(rings)
        return [None if abs(c) < 1e-12 else g for c, g in zip(cross.tolist(), polys)]


@dataclass(frozen=True, eq=False)
class _ViewTask:
    """What one view needs: the point, the walls it may see and the range; for a robust view
    also (the windows' starts and ends, the corners' reach, the corners, the holes' points and
    the cones' reach) for `planner.geometry.robust.robust_view`."""

    point: Point
    walls: Walls | WallSegments
    range_m: float | None
    robust: tuple | None = None


def _views_of(job: list[_ViewTask]) -> list:
    """The views of a chunk of tasks; rays beside each vertex hit the same walls, so the
    collinear points they leave are dropped (and the repeated ones before)."""
    out = []
    for t in job:
        if t.robust is None:
            view = visibility_polygon(t.walls, t.point, t.range_m, distinct=True)
        else:
            win_a, win_b, corner_reach, corners, holes, reach = t.robust
            view = robust.robust_view(t.point, t.walls, win_a, win_b, t.range_m, corner_reach, corners, holes, reach)
        out.append(shapely.simplify(view, SIMPLIFY_M))
    return out
