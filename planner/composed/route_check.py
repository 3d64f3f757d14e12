"""The conservative route check of a composed plan (`planner.composed.composition`): the worst-case
contamination C followed along a route with the shadow-union rule, on polygons, at a cost set by
what a step sees rather than by the whole floor.

The rule (the composition's module docstring gives why it is sound): at the start C = F minus
the view from the start; over a straight step q -> q' the evader can be anywhere in
Z = F minus (V(q) and V(q')) connected there to C, so C' = (the components of Z that meet C)
minus V(q').

Tiles. F is cut once by a square grid into tiles (the parts of F in each cell) with their
adjacency (tiles of neighbouring cells sharing a stretch of boundary). Every view is clipped to
a window (`planner.composed.views`), so a step's seen set S and V(q') lie in a box; `inner` is the box of
whole cells round both, `local` the inner box grown by one cell. Outside `inner` nothing is seen,
so every tile there lies in Z whole: one tile is all contaminated or all clear after the step.
The components of Z are then found from

* the components of (F in `local`) minus S, computed on polygons, and
* the tiles outside `inner`, joined by their fixed adjacency;

a tile of the ring between `inner` and `local` lies in Z whole and so in exactly one local
component, which joins the two. Two points are connected in Z iff they are connected in that
graph (a path in Z passes from inside `local` to outside `inner` only through the ring), so C'
is exactly the rule's: the tiles outside `inner` that are reached, whole, and the reached local
components within `inner`, minus V(q'). A state is held that way: contaminated tiles, and polygon
pieces within the last step's `inner` box.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.budget import Budget
from planner.composed.regions import Regions
from planner.composed.views import ViewCache
from planner.geometry.visibility import SEEN_SNAP_M
from planner.points import Point
from planner.search.space import Space

MIN_AREA_M2 = 1e-4  # contamination smaller than this is a numerical sliver
MIN_STEP_M = 0.05
MAX_BISECTIONS = 6
CELL_M = 4.0  # the tiles' grid
BOX_MARGIN_M = 1e-3  # a step's boxes hold what it sees with this much to spare
SHARED_EDGE_M = 1e-9  # tiles sharing less boundary than this are not adjacent
CUT = "T********"  # interiors meet: the unseen part of a contaminated area may be split


@dataclass(frozen=True, eq=False)
class State:
    """Contamination C: whole tiles, polygon pieces (inside the last step's inner box), and the
    rooms it holds."""

    tiles: frozenset[int]
    pieces: tuple[Polygon, ...]
    dirty: frozenset[int]
    area: float


class RouteCheck:
    """The shadow-union rule along routes, over the tiles of one floor (see the module docstring).

    What a result rests on besides the tiling argument:

    * Views never see too much: `views.view(p)` lies inside what p truly sees. `ViewCache`
      culls walls by the window and by the cones through doors, which needs rooms that are
      dead ends open only at their door segment (`planner.composed.regions`), and cones that reach past
      every wall (a cone from a point beside its door is almost a half-plane; issue 23).
    * The floor is simply connected: a point seen from both ends of a step is then seen from
      all of it. With holes the rule needs samples along the step (the composition refuses
      holes). A sensor range or the square window keeps this (both distances are convex).
    * Steps are straight flights inside F between the given waypoints, flown by a point: no
      position error (`position_error_m` 0) and no corner cut short by an autopilot.
    * The evader is anywhere and arbitrarily fast, so timing and dwell do not matter; one
      drone flies the route (teams are checked elsewhere).
    * Contamination under `MIN_AREA_M2` is a numerical sliver and is dropped, and the views
      are closed up by `SEEN_SNAP_M` (as the verifier does); tiles meeting at a point only
      are not adjacent.
    * A bisection point with no view (on a wall) keeps the coarse step: coarse steps are sound
      too, finer ones only make C smaller.
    * The floor given is the one the plan is verified on (the same simplified walls).
    """

    def __init__(self, space: Space, regions: Regions, views: ViewCache, budget: Budget | None, cell_m: float = CELL_M):
        self.free = space.free
        self.views = views
        self.budget = budget
        self.steps = 0
        self._clips: dict[tuple[int, int, int, int], Polygon] = {}
        self.rooms = np.asarray([r.polygon.buffer(-1e-6) for r in regions.rooms], dtype=object)
        self.room_area = shapely.area(self.rooms) if len(self.rooms) else np.zeros(0)
        self.room_tree = shapely.STRtree(self.rooms) if len(self.rooms) else None
        self._grid(cell_m)

    def _grid(self, cell_m: float) -> None:
        x0, y0, x1, y1 = self.free.bounds
        self.cols = max(1, math.ceil((x1 - x0) / cell_m))
        self.rows = max(1, math.ceil((y1 - y0) / cell_m))
        self.xs = x0 + cell_m * np.arange(self.cols + 1)
        self.ys = y0 + cell_m * np.arange(self.rows + 1)
        self.xs[-1], self.ys[-1] = max(self.xs[-1], x1), max(self.ys[-1], y1)
        self.cell_m = cell_m
        cells = [(i, j) for i in range(self.cols) for j in range(self.rows)]
        boxes = shapely.box(*np.asarray([(self.xs[i], self.ys[j], self.xs[i + 1], self.ys[j + 1]) for i, j in cells]).T)
        tiles, where = [], []
        for (i, j), part in zip(cells, shapely.intersection(self.free, boxes)):
            for g in shapely.get_parts(part):
                if g.geom_type == "Polygon" and g.area > 0:
                    tiles.append(g)
                    where.append((i, j))
        self.tiles = np.asarray(tiles, dtype=object)
        self.cell = np.asarray(where, dtype=int).reshape(-1, 2)
        self.tile_area = shapely.area(self.tiles)
        self.tile_rep = shapely.point_on_surface(self.tiles)
        self.tile_tree = shapely.STRtree(self.tiles)
        a, b = self.tile_tree.query(self.tiles, predicate="touches")
        near = (a < b) & (np.abs(self.cell[a] - self.cell[b]).sum(axis=1) == 1)
        a, b = a[near], b[near]
        shared = shapely.length(shapely.intersection(shapely.boundary(self.tiles[a]), shapely.boundary(self.tiles[b])))
        self.adjacent: list[list[int]] = [[] for _ in tiles]
        for u, v in zip(a[shared > SHARED_EDGE_M].tolist(), b[shared > SHARED_EDGE_M].tolist()):
            self.adjacent[u].append(v)
            self.adjacent[v].append(u)
        # tile -> (room, overlap area) for the rooms a whole tile contaminates
        self.tile_rooms: list[list[tuple[int, float]]] = [[] for _ in tiles]
        if self.room_tree is not None:
            ti, ri = self.room_tree.query(self.tiles, predicate="intersects")
            overlap = shapely.area(shapely.intersection(self.tiles[ti], self.rooms[ri]))
            for t, r, area in zip(ti.tolist(), ri.tolist(), overlap.tolist()):
                if area > 0:
                    self.tile_rooms[t].append((r, area))

    # -- boxes of whole cells ------------------------------------------------------------------

    def _inner(self, *geoms) -> tuple[int, int, int, int]:
        """The cells (i0, j0, i1, j1, inclusive) of the box round `geoms`, with a margin."""
        bounds = [g.bounds for g in geoms if not g.is_empty]
        x0 = min(b[0] for b in bounds) - BOX_MARGIN_M
        y0 = min(b[1] for b in bounds) - BOX_MARGIN_M
        x1 = max(b[2] for b in bounds) + BOX_MARGIN_M
        y1 = max(b[3] for b in bounds) + BOX_MARGIN_M
        i0 = min(max(int(np.searchsorted(self.xs, x0, side="right")) - 1, 0), self.cols - 1)
        j0 = min(max(int(np.searchsorted(self.ys, y0, side="right")) - 1, 0), self.rows - 1)
        i1 = min(max(int(np.searchsorted(self.xs, x1, side="left")) - 1, i0), self.cols - 1)
        j1 = min(max(int(np.searchsorted(self.ys, y1, side="left")) - 1, j0), self.rows - 1)
        return i0, j0, i1, j1

    def _grown(self, cells: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
        i0, j0, i1, j1 = cells
        return max(0, i0 - 1), max(0, j0 - 1), min(self.cols - 1, i1 + 1), min(self.rows - 1, j1 + 1)

    def _in(self, cells: tuple[int, int, int, int]) -> np.ndarray:
        i0, j0, i1, j1 = cells
        i, j = self.cell[:, 0], self.cell[:, 1]
        return (i >= i0) & (i <= i1) & (j >= j0) & (j <= j1)

    def _clip(self, cells: tuple[int, int, int, int]):
        """F within the box of `cells` (F itself where they are every cell), kept: a tour
        returns to the same boxes (office-96: 96 boxes in 190 steps)."""
        if cells == (0, 0, self.cols - 1, self.rows - 1):
            return self.free
        if cells not in self._clips:
            self._clips[cells] = self.free.intersection(self._box(cells))
        return self._clips[cells]

    def _box(self, cells: tuple[int, int, int, int]) -> Polygon:
        i0, j0, i1, j1 = cells
        return shapely.box(self.xs[i0], self.ys[j0], self.xs[i1 + 1], self.ys[j1 + 1])

    # -- the rule --------------------------------------------------------------------------------

    def start(self, p: Point) -> State:
        snapped = self.views.snapped(p)
        inner = self._inner(snapped)
        local = self._clip(inner)
        outside = np.flatnonzero(~self._in(inner)).tolist()
        return self._state(frozenset(outside), _parts(local.difference(snapped)))

    def contaminated_area(self, geom, state: State) -> float:
        """The area of C within `geom`."""
        tiles = [t for t in self.tile_tree.query(geom, predicate="intersects").tolist() if t in state.tiles]
        total = float(shapely.area(shapely.intersection(geom, self.tiles[tiles])).sum())
        return total + sum(geom.intersection(p).area for p in state.pieces if p.intersects(geom))

    def follow(self, route, state: State) -> State:
        """C after flying `route`; a step that lets contamination into a room clear before it
        is bisected first (finer steps only make C smaller, both stay conservative)."""
        for a, b in zip(route, route[1:]):
            state = self._step(a, b, state, 0)
        return state

    def _state(self, tiles: frozenset[int], pieces: list[Polygon]) -> State:
        overlap: dict[int, float] = {}
        for t in tiles:
            for r, area in self.tile_rooms[t]:
                overlap[r] = overlap.get(r, 0.0) + area
        if pieces and self.room_tree is not None:
            arr = np.asarray(pieces, dtype=object)
            pi, ri = self.room_tree.query(arr, predicate="intersects")
            area = shapely.area(shapely.intersection(arr[pi], self.rooms[ri]))
            for r, a in zip(ri.tolist(), area.tolist()):
                overlap[r] = overlap.get(r, 0.0) + a
        dirty = frozenset(r for r, a in overlap.items() if a > MIN_AREA_M2)
        area = float(self.tile_area[list(tiles)].sum()) + float(sum(p.area for p in pieces))
        return State(tiles, tuple(pieces), dirty, area)

    def _step(self, q: Point, q2: Point, state: State, depth: int) -> State:
        if self.budget is not None:
            self.budget.check()
        self.steps += 1
        if not state.tiles and not state.pieces:
            return state
        vq2 = self.views.view(q2)
        seen = self.views.view(q).intersection(vq2).buffer(SEEN_SNAP_M, quad_segs=1)
        snapped = self.views.snapped(q2)
        inner = self._inner(seen, snapped)
        grown = self._grown(inner)
        in_inner, in_local = self._in(inner), self._in(grown)
        comps = _parts(self._clip(grown).difference(seen))
        after = self._state(*self._reach(comps, in_inner, in_local, grown, seen, state, inner, vq2, snapped))
        if after.dirty - state.dirty and depth < MAX_BISECTIONS and math.dist(q, q2) > 2 * MIN_STEP_M:
            m = ((q[0] + q2[0]) / 2, (q[1] + q2[1]) / 2)
            try:
                finer = self._step(m, q2, self._step(q, m, state, depth + 1), depth + 1)
            except ValueError:  # a midpoint on the boundary has no view: the coarse step stands
                return after
            if len(finer.dirty) <= len(after.dirty) and finer.area <= after.area:
                return finer
        return after

    def _reach(self, comps, in_inner, in_local, grown, seen, state: State, inner, vq2, snapped):
        """The tiles and pieces of C': the nodes reached from C in the graph of the local
        components (nodes 0..n-1) and the tiles outside the inner box (tile t is node n + t)."""
        n = len(comps)
        comps = np.asarray(comps, dtype=object)
        tree = shapely.STRtree(comps)
        box = self._box(grown).bounds

        def nodes(geoms: np.ndarray, reps: np.ndarray, cut: np.ndarray) -> list[tuple[int, int]]:
            """(i, node) for each connected contaminated geoms[i]: the node holding its
            representative point or, where it may be cut by what is seen, every node it overlaps."""
            xy = shapely.get_coordinates(reps)
            inside = (box[0] < xy[:, 0]) & (xy[:, 0] < box[2]) & (box[1] < xy[:, 1]) & (xy[:, 1] < box[3])
            near, far = np.flatnonzero(inside), np.flatnonzero(~inside)
            gi, ci = tree.query(reps[near], predicate="intersects")
            pairs = list(zip(near[gi].tolist(), ci.tolist()))
            gi, ti = self.tile_tree.query(reps[far], predicate="intersects")
            keep = ~in_inner[ti]
            pairs += zip(far[gi[keep]].tolist(), (n + ti[keep]).tolist())
            hit = np.zeros(len(geoms), dtype=bool)
            hit[[i for i, _ in pairs]] = True
            loose = np.flatnonzero(cut | ~hit)
            if len(loose):
                some = geoms[loose]
                gi, ci = tree.query(some, predicate="intersects")
                ok = _overlap(comps[ci], some[gi])
                pairs += zip(loose[gi[ok]].tolist(), ci[ok].tolist())
                gi, ti = self.tile_tree.query(some, predicate="intersects")
                gi, ti = gi[~in_inner[ti]], ti[~in_inner[ti]]
                ok = _overlap(self.tiles[ti], some[gi])
                pairs += zip(loose[gi[ok]].tolist(), (n + ti[ok]).tolist())
            return pairs

        links: dict[int, list[int]] = {}
        ring = np.flatnonzero(in_local & ~in_inner)  # a ring tile lies in one local component
        for i, k in nodes(self.tiles[ring], self.tile_rep[ring], np.zeros(len(ring), dtype=bool)):
            if k < n:
                links.setdefault(k, []).append(n + int(ring[i]))
                links.setdefault(n + int(ring[i]), []).append(k)
        full = np.asarray(sorted(state.tiles), dtype=int)
        seeds = (n + full[~in_inner[full]]).tolist()
        held = full[in_inner[full]]
        if len(held):
            geoms = self.tiles[held]
            seeds += [k for _, k in nodes(geoms, self.tile_rep[held], shapely.relate_pattern(geoms, seen, CUT))]
        if state.pieces:
            geoms = np.asarray(state.pieces, dtype=object)
            seeds += [
                k for _, k in nodes(geoms, shapely.point_on_surface(geoms), shapely.relate_pattern(geoms, seen, CUT))
            ]
        reached = set(seeds)
        todo = deque(reached)
        while todo:
            u = todo.popleft()
            nbrs = links.get(u, [])
            if u >= n:
                nbrs = nbrs + [n + v for v in self.adjacent[u - n] if not in_inner[v]]
            for v in nbrs:
                if v not in reached:
                    reached.add(v)
                    todo.append(v)
        kept = comps[sorted(u for u in reached if u < n)]
        box = self._box(inner)
        x0, y0, x1, y1 = box.bounds
        b = shapely.bounds(kept).reshape(-1, 4)
        out = (b[:, 0] < x0) | (b[:, 1] < y0) | (b[:, 2] > x1) | (b[:, 3] > y1)  # reach past the inner box
        kept[out] = shapely.intersection(kept[out], box)
        seen_now = shapely.intersects(kept, vq2)
        kept[seen_now] = shapely.difference(kept[seen_now], snapped)
        pieces = [g for k in kept for g in _parts(k)]
        return frozenset(u - n for u in reached if u >= n), pieces


def _overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise: whether a[k] and b[k] share more than a sliver."""
    return shapely.area(shapely.intersection(a, b)) > MIN_AREA_M2


def _parts(geom) -> list[Polygon]:
    return [g for g in shapely.get_parts(geom) if g.geom_type == "Polygon" and g.area > MIN_AREA_M2]
