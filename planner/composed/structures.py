"""The structures every plan is searched on: flyable space, critical points CP and G_v."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import networkx as nx
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from planner.composed.regions import Room, core_points, decompose
from planner.composed.views import ViewCache
from planner.errors import NoPlanError
from planner.floors.floorplan import Floor
from planner.floors.flyable import flyable_space
from planner.search.critical_points import (
    Check,
    CriticalKind,
    CriticalPoint,
    critical_points,
    reflex_bisectors,
    unseen_from,
    unseen_regions,
)
from planner.search.space import Space
from planner.search.visibility_graph import visibility_graph

MITRE_MARGIN_M = 0.1


@dataclass(frozen=True, eq=False)
class FloorStructures:
    """Free space, flyable region, critical points and G_v (node i carries `point` = cps[i])."""

    floor: Floor
    space: Space
    flyable: BaseGeometry  # where the drone's centre may fly (a Polygon or MultiPolygon)
    cps: tuple[CriticalPoint, ...]
    gv: nx.Graph
    view_cache: ViewCache | None = None  # views culled at the rooms' doors (`room_structures`)
    rooms: tuple[Room, ...] = ()  # the rooms behind doors (`room_structures`; none on other floors)

    def xy(self, node: int) -> tuple[float, float]:
        return self.gv.nodes[node]["point"].xy

    def view_at(self, p: tuple[float, float]) -> Polygon:
        """What a drone at any point of the free space sees (in sight and in range; culled at
        the doors with a `view_cache`)."""
        if self.view_cache is not None:
            return self.view_cache.view(p)
        return self.space.view(p)

    @cached_property
    def _views(self) -> dict[int, Polygon]:
        return {}

    def view(self, node: int) -> Polygon:
        """The visibility polygon of a G_v node, computed once (the cover, the cuts and the division share them)."""
        if node not in self._views:
            self._views[node] = self.view_at(self.xy(node))
        return self._views[node]

    @cached_property
    def views(self) -> dict[int, Polygon]:
        """The visibility polygon of every G_v node."""
        return {n: self.view(n) for n in sorted(self.gv.nodes)}


def floor_structures(
    floor: Floor,
    clearance_m: float,
    start: tuple[float, float] | None = None,
    *,
    check: Check = None,
    sensor_range_m: float | None = None,
    position_error_m: float = 0.0,
) -> FloorStructures:
    """CP and G_v of `floor` for drones seeing within `sensor_range_m` (None: unlimited);
    NoPlanError when some area is seen from no flyable position. `check()` is called all
    along (a time limit's: it raises PlanningTimeout)."""
    flyable = flyable_space(floor, clearance_m, start=start).reachable
    space = Space(floor.polygon, sensor_range_m, position_error_m)
    found = list(critical_points(space, flyable, clearance_m, check=check))
    if start is not None:
        found.insert(0, CriticalPoint(float(start[0]), float(start[1]), CriticalKind.START))
    unseen = unseen_regions(unseen_from(space, found, check=check))
    if unseen:
        c = unseen[0].representative_point()
        raise NoPlanError(
            f"no plan: {sum(g.area for g in unseen):.2f} m2 of the floor (e.g. near {c.x:.2f},{c.y:.2f}) "
            f"is seen from none of the flyable positions tried (a door narrower than {2 * clearance_m:.2f} m?)"
        )
    cps, gv = visibility_graph(tuple(found), flyable, check=check)
    if gv.number_of_nodes() > 1 and not nx.is_connected(gv):
        cps, gv = visibility_graph(tuple(cps) + mitre_offsets(space, flyable, clearance_m), flyable, check=check)
    return FloorStructures(floor, space, flyable, tuple(cps), gv)


def room_structures(
    floor: Floor,
    clearance_m: float,
    start: tuple[float, float] | None = None,
    *,
    check: Check = None,
    min_rooms: int = 1,
    sensor_range_m: float | None = None,
    position_error_m: float = 0.0,
) -> FloorStructures | None:
    """Structures for a large floor of rooms behind doors (None with fewer than `min_rooms`): CP are
    the core's critical points (the floor with every door shut) and every room's door point
    and the point outside its door, so G_v stays small; a room that no door point sees whole
    is planned as a part of its own (`planner.cooperation.division`). Views are culled at the
    doors (`planner.composed.views`)."""
    flyable = flyable_space(floor, clearance_m, start=start).reachable
    space = Space(floor.polygon, sensor_range_m, position_error_m)
    regions = decompose(space, flyable, clearance_m)
    if len(regions.rooms) < min_rooms:
        return None
    found = [CriticalPoint(float(start[0]), float(start[1]), CriticalKind.START)] if start is not None else []
    found += core_points(regions, flyable, clearance_m, check, sensor_range_m, position_error_m)
    for room in regions.rooms:
        found += [
            CriticalPoint(*room.door_point, CriticalKind.DOOR),
            CriticalPoint(*room.outside_point, CriticalKind.DOOR),
        ]
    # Round the core's corners on straight flights (the plain offsets hug them too closely).
    found += mitre_offsets(Space(regions.core), flyable, clearance_m) if regions.core.geom_type == "Polygon" else ()
    cps, gv = visibility_graph(tuple(found), flyable, check=check)
    if gv.number_of_nodes() > 1 and not nx.is_connected(gv):
        return None
    return FloorStructures(floor, space, flyable, tuple(cps), gv, ViewCache(space, regions), regions.rooms)


def mitre_offsets(space: Space, flyable, clearance_m: float) -> tuple[CriticalPoint, ...]:
    """Each reflex vertex moved along its bisector until it is clearance + margin from both of
    its walls' lines: points from which a drone can fly past the corner on straight segments
    (the plain offsets of a square pillar's corners are too close to its sides for that)."""
    inner = flyable.buffer(-1e-3)
    out = []
    for r, d1, bis in reflex_bisectors(space):
        if bis is None:
            continue
        sin_half = abs(d1[0] * bis[1] - d1[1] * bis[0])
        if sin_half < 0.2:
            continue
        p = r + (clearance_m + MITRE_MARGIN_M) / sin_half * bis
        if inner.contains(Point(p)):
            out.append(CriticalPoint(float(p[0]), float(p[1]), CriticalKind.REFLEX, (float(r[0]), float(r[1]))))
    return tuple(out)


def sparse_moves(fs: FloorStructures, *, nearest: int = 2) -> FloorStructures:
    """The same structures with G_v thinned for team moves: a minimum spanning tree plus each
    node's `nearest` shortest edges. Every kept edge is a G_v edge (so every move stays
    flyable); short moves cross fewer visibility events, so their label maps are cheaper."""
    g = fs.gv
    h = nx.minimum_spanning_tree(g, weight="weight")
    for n in g.nodes:
        for m in sorted(g.neighbors(n), key=lambda m: (g.edges[n, m]["weight"], m))[:nearest]:
            h.add_edge(n, m, **g.edges[n, m])
    return FloorStructures(fs.floor, fs.space, fs.flyable, fs.cps, h)
