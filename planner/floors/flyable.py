"""The flyable space: free space eroded by the drone's radius, and the passages that close.

A drone is a disk of radius `clearance_m`; its centre stays in `free.buffer(-clearance_m)`.
Sight lines still use the whole free space. Erosion can split the free space: each part cut
off from the searched component is reported with where the narrow passage is and how much
floor is lost. Parts where no drone fits at all (closets, slots) are reported the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry import Point as ShapelyPoint

from planner.errors import FloorPlanError
from planner.floors.floorplan import Floor, checked_floor
from planner.points import Point

CLEARANCE_M = 0.3
ADJACENT_M = 1e-4
"""Pieces of free space closer than this touch (walls are far thicker)."""
MIN_REPORT_M2 = 0.1
"""Smaller unreachable pieces (room corners a disk cannot fill) are not reported."""
SURE = 1e-9
"""Relative margin: a group of pieces this much under MIN_REPORT_M2 loses less than it."""


@dataclass(frozen=True)
class Passage:
    """Where a cut-off part meets the searched one; `width_m` estimates its width."""

    location: Point
    width_m: float


@dataclass(frozen=True)
class Closure:
    """A part of the floor no drone can reach from the searched component."""

    passages: tuple[Passage, ...]
    unreachable_m2: float
    cut_off_at: Point
    """A point inside the unreachable part."""
    components: tuple[int, ...]
    """Indices into `FlyableSpace.components` behind the passages (empty: no drone fits there)."""
    clearance_m: float

    def describe(self) -> str:
        limit = f"narrower than {2 * self.clearance_m:.2f} m"
        where = ", ".join(f"({p.location[0]:.2f}, {p.location[1]:.2f})" for p in self.passages)
        wide = ", ".join(f"{p.width_m:.2f}" for p in self.passages)
        lost = f"{self.unreachable_m2:.1f} m2 unreachable"
        if not self.components:
            return f"space near {where}, about {wide} m wide ({limit}): no drone fits; {lost}"
        lost += f" beyond, around ({self.cut_off_at[0]:.2f}, {self.cut_off_at[1]:.2f})"
        if len(self.passages) == 1:
            return f"door near {where}, about {wide} m wide ({limit}), closes; {lost}"
        return f"doors near {where}, about {wide} m wide ({limit}), close; {lost}"


@dataclass(frozen=True)
class FlyableSpace:
    """Where a drone's centre may be; `components[main]` is the part searched."""

    free: Polygon
    clearance_m: float
    geometry: Polygon | MultiPolygon
    components: tuple[Polygon, ...]
    """Connected parts of `geometry`, largest first."""
    main: int
    closures: tuple[Closure, ...]

    @property
    def reachable(self) -> Polygon:
        return self.components[self.main]

    def component_at(self, p: Point) -> int | None:
        """Index of the component holding `p` (boundary included), or None."""
        q = ShapelyPoint(p)
        return next((k for k, c in enumerate(self.components) if c.covers(q)), None)

    def report(self) -> tuple[str, ...]:
        return tuple(c.describe() for c in self.closures)


def _parts(geom) -> list[Polygon]:
    return [g for g in shapely.get_parts(geom) if isinstance(g, Polygon) and not g.is_empty and g.area > 0]


def flyable_space(
    floor: Floor, clearance_m: float = CLEARANCE_M, *, start: Point | None = None, min_report_m2: float = MIN_REPORT_M2
) -> FlyableSpace:
    """Erode `floor` by `clearance_m`; the searched component holds `start` (default: largest)."""
    if not clearance_m > 0:
        raise FloorPlanError(f"clearance must be positive, got {clearance_m!r} m")
    free = floor.polygon
    r = clearance_m
    eroded = free.buffer(-r)
    comps = sorted(_parts(eroded), key=lambda g: -g.area)
    if not comps:
        raise FloorPlanError(
            f"{floor.name}: no flyable space: no part of the floor is {2 * r:.2f} m wide (clearance {r:g} m)"
        )
    main = 0
    if start is not None:
        q = ShapelyPoint(start)
        main = next((k for k, c in enumerate(comps) if c.covers(q)), -1)
        if main < 0:
            raise FloorPlanError(
                f"{floor.name}: start ({start[0]:.2f}, {start[1]:.2f}) is not flyable: "
                f"outside the floor or closer than {r:g} m to a wall"
            )
    # What each component's disks cover; a hair over r so no numerical slivers stay along walls.
    sweeps = [c.buffer(r + ADJACENT_M / 10).intersection(free) for c in comps]
    residual = [g for g in _parts(free.difference(shapely.union_all(sweeps))) if g.area > ADJACENT_M**2]
    closures = _closures(free, comps, sweeps, residual, main, r, min_report_m2)
    return FlyableSpace(free, r, eroded, tuple(comps), main, closures)


def _closures(free: Polygon, comps, sweeps, residual, main: int, r: float, min_report_m2: float) -> tuple[Closure, ...]:
    """Group what hangs off the main component: swept areas and leftover pieces that touch."""
    pieces = list(sweeps) + list(residual)
    n = len(comps)
    others = [k for k in range(len(pieces)) if k != main]  # the main sweep's edges are not followed
    rest = [pieces[k] for k in others]
    graph = nx.Graph()
    graph.add_nodes_from(others)
    a, b = shapely.STRtree(rest).query(rest, predicate="dwithin", distance=ADJACENT_M)
    graph.add_edges_from((others[i], others[j]) for i, j in zip(a.tolist(), b.tolist()) if i < j)
    out = []
    reach = sweeps[main]
    for group in nx.connected_components(graph):
        behind = tuple(sorted(k for k in group if k < n))
        # What is lost lies in the group's pieces: smaller ones are dropped without the overlay
        # (the ~4 corners of every room; subtracting the floor-wide reach from each was 0.24 s).
        if not behind and sum(pieces[k].area for k in group) < min_report_m2 * (1 - SURE):
            continue
        lost = shapely.union_all([pieces[k] for k in group]).difference(reach)
        if lost.area < min_report_m2 and not behind:
            continue
        inside = (comps[behind[0]] if behind else lost).point_on_surface()
        contact = [
            _contact(pieces[k], reach) if k < n else pieces[k]
            for k in group
            if shapely.dwithin(pieces[k], reach, ADJACENT_M)
        ]
        passages = _passages(free, contact or [lost])
        out.append(Closure(passages, lost.area, (round(inside.x, 6), round(inside.y, 6)), behind, r))
    return tuple(sorted(out, key=lambda c: -c.unreachable_m2))


def _contact(sweep, reach):
    """Where two swept areas meet: their overlap, or the gap between them when they only touch."""
    overlap = sweep.intersection(reach)
    return overlap if overlap.area > 0 else shapely.shortest_line(sweep, reach)


def _passages(free: Polygon, contact: list) -> tuple[Passage, ...]:
    """One passage per connected patch of the contact regions: its centre and estimated width."""
    patches = _parts(shapely.union_all([g.buffer(ADJACENT_M) for g in contact]))
    out = []
    for patch in sorted(patches, key=lambda g: -g.area):
        c = patch.centroid
        if not free.covers(c):
            c = patch.point_on_surface()
        out.append(Passage((round(c.x, 6), round(c.y, 6)), 2 * free.boundary.distance(c)))
    return tuple(out)


def without_closed_parts(
    floor: Floor, clearance_m: float = CLEARANCE_M, *, start: Point | None = None
) -> tuple[Floor, tuple[Closure, ...]]:
    """`floor` less each part that lies behind passages no drone passes (closures with flyable
    space behind them), cut off where the searched part's reach ends, and those closures. What
    is left out is not searched: a plan of the rest clears the rest only while nobody passes
    those passages (a person holds them, or they are shut)."""
    space = flyable_space(floor, clearance_m, start=start)
    closed = tuple(c for c in space.closures if c.components)
    if not closed:
        return floor, ()
    behind = shapely.union_all([space.components[k] for c in closed for k in c.components])
    reach = space.reachable.buffer(clearance_m + ADJACENT_M / 10).intersection(floor.polygon)
    # what the searched part's drones cannot cover, in pieces: those joined to the space behind
    # (its rooms, and the passage's own slot) go
    rest = _parts(floor.polygon.difference(reach))
    rest_tree = shapely.STRtree(rest)
    pieces = nx.Graph()
    pieces.add_nodes_from(range(len(rest)))
    a, b = rest_tree.query(rest, predicate="dwithin", distance=ADJACENT_M)
    pieces.add_edges_from(zip(a.tolist(), b.tolist()))
    touched = {int(k) for k in rest_tree.query(behind, predicate="intersects")}
    gone = [rest[k] for group in nx.connected_components(pieces) if group & touched for k in group]
    kept = floor.polygon.difference(shapely.union_all(gone))
    part = next(g for g in _parts(kept) if g.intersects(space.reachable))
    out = checked_floor(
        part.exterior.coords[:-1], [r.coords[:-1] for r in part.interiors], origin=floor.origin, name=floor.name
    )
    return out, closed
