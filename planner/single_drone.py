"""One drone: floor -> flyable space -> CP -> G_v -> G_s search -> a clearing plan; on large
floors with rooms, a composed plan (`planner.composed.composition`) first."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import networkx as nx
import shapely

from planner.budget import Budget
from planner.composed.structures import FloorStructures, floor_structures
from planner.errors import NoPlanError, PlanningTimeout
from planner.floors.floorplan import Floor
from planner.floors.flyable import flyable_space
from planner.search.critical_points import CriticalKind, CriticalPoint
from planner.search.moves import Apart
from planner.search.space import Space
from planner.search.surveillance import SearchResult, SurveillanceGraph, search, separation_m

if TYPE_CHECKING:  # the composed plan loads only for a large floor (`plan_composed`)
    from planner.composed.composition import ComposedRoute, Progress
    from planner.composed.regions import Room

COMPOSE_REFLEX = 24  # floors with more reflex vertices than this are composed from their rooms first,
MIN_ROOMS = 8  # when they have this many rooms behind doors (a house's few rooms: the exact search)
COMPOSE_SHARE = 0.5  # of the time left, for the composed plan
RoomRoutes = dict[bytes, tuple[tuple[float, float], ...] | None]  # a room's local route by its outline (WKB)
VIEW_WINDOW_M = 15.0  # the composed plan's check sees this far along either axis (conservative)


@dataclass(frozen=True)
class SingleDronePlan:
    """The route (G_v nodes) and the structures it was found on, for output and debugging."""

    waypoints: tuple[tuple[float, float], ...]
    length_m: float
    critical_points: tuple[CriticalPoint, ...]
    gv: nx.Graph
    result: SearchResult
    flyable: object  # shapely geometry of the component flown in

    def debug_info(self) -> dict:
        """CP, G_v and the G_s search, as plain JSON."""
        return {
            **structures_json(self.critical_points, self.gv),
            "surveillance_graph": {
                "states_expanded": self.result.states_expanded,
                "move_maps_computed": self.result.relations_computed,
                "route": list(self.result.path),
                "length_m": round(self.length_m, 4),
            },
        }


@dataclass(frozen=True)
class ComposedPlan:
    """A route composed from the rooms' local routes (`planner.composed.composition`): no G_v
    and no G_s search, its route checked step by step instead."""

    route: ComposedRoute
    flyable: object  # shapely geometry of the component flown in

    @property
    def waypoints(self) -> tuple[tuple[float, float], ...]:
        return self.route.waypoints

    @property
    def length_m(self) -> float:
        return self.route.length_m

    @property
    def critical_points(self) -> tuple[CriticalPoint, ...]:
        """The route's waypoints, as the picture marks critical points."""
        return tuple(CriticalPoint(x, y, CriticalKind.ROUTE) for x, y in self.route.waypoints)

    def debug_info(self) -> dict:
        """The route's points and how it was composed, as plain JSON."""
        r = self.route
        return {
            "critical_points": points_json(self.critical_points),
            "composed_route": {
                "rooms": r.rooms,
                "room_shapes": r.shapes,
                "steps_checked": r.steps_checked,
                "length_m": round(r.length_m, 4),
            },
        }


OneDronePlan = SingleDronePlan | ComposedPlan


def points_json(points: Sequence[CriticalPoint]) -> list[dict]:
    """Critical points as plain JSON (planner_debug.json)."""
    return [
        {"id": i, "x": round(p.x, 4), "y": round(p.y, 4), "kind": p.kind.value, "vertex": p.vertex}
        for i, p in enumerate(points)
    ]


def structures_json(points: Sequence[CriticalPoint], gv: nx.Graph) -> dict:
    """CP and G_v as plain JSON (planner_debug.json)."""
    return {
        "critical_points": points_json(points),
        "visibility_graph": {
            "nodes": gv.number_of_nodes(),
            "edges": [[i, j, round(d["weight"], 4)] for i, j, d in gv.edges(data=True)],
        },
    }


def plan_single_drone(
    floor: Floor,
    *,
    clearance_m: float = 0.3,
    start: tuple[float, float] | None = None,
    budget: Budget | None = None,
    mapper: Callable = map,
    progress: Progress | None = None,
    sensor_range_m: float | None = None,
    structures: FloorStructures | None = None,
    position_error_m: float = 0.0,
    exact: bool = True,
    rooms_planned: RoomRoutes | None = None,
) -> OneDronePlan:
    """Shortest single-drone route that clears `floor` against the worst-case evader, for a
    drone that sees within `sensor_range_m` (None: as far as its line of sight) and may be
    anywhere within `position_error_m` of its route (`planner.geometry.robust`; `clearance_m` is then
    where its nominal route keeps from the walls); `structures`:
    the floor's `floor_structures` for these arguments, when the caller has them already.

    Without `start` every critical point is a candidate start (multi-source Dijkstra), which
    gives the start of the shortest plan. Raises NoPlanError when one drone cannot clear it.
    Large floors with rooms are composed from the rooms' local plans (`mapper` runs those, e.g.
    on worker processes); where the composed tour fails, the exact search runs (with `exact`
    False it does not: NoPlanError, for a caller that has a team plan already); `rooms_planned`:
    the rooms' local routes (`room_routes`), when the caller has them already.
    """
    if floor.holes:
        raise NoPlanError(
            f"no single-drone plan: the floor has {len(floor.holes)} hole(s), "
            "and the shadow behind a hole never disappears"
        )
    space = structures.space if structures is not None else Space(floor.polygon, sensor_range_m, position_error_m)
    if len(space.reflex) > COMPOSE_REFLEX:
        from planner.composed.composition import CompositionFailed

        try:
            # Half the time at most, so the exact search still gets its turn where the tour fails.
            share = budget.share(COMPOSE_SHARE) if budget is not None and exact else budget
            return plan_composed(floor, space, clearance_m, start, share, mapper, progress, rooms_planned)
        except (CompositionFailed, PlanningTimeout) as exc:
            if not exact:
                raise NoPlanError(f"no single-drone plan: the composed tour failed ({exc})") from None
    return plan_exact(
        floor,
        clearance_m=clearance_m,
        start=start,
        budget=budget,
        sensor_range_m=sensor_range_m,
        mapper=mapper,
        structures=structures,
        position_error_m=space.position_error_m,
    )


def plan_exact(
    floor: Floor,
    *,
    clearance_m: float = 0.3,
    start: tuple[float, float] | None = None,
    budget: Budget | None = None,
    sensor_range_m: float | None = None,
    mapper: Callable = map,
    structures: FloorStructures | None = None,
    position_error_m: float = 0.0,
) -> SingleDronePlan:
    """The exact G_s search over the whole floor; from every start, the label maps of all G_v
    edges are needed, so `mapper` (worker processes) computes them ahead. `structures`: as
    for `plan_single_drone`."""
    check = budget.check if budget else None
    fs = structures or floor_structures(
        floor, clearance_m, start, check=check, sensor_range_m=sensor_range_m, position_error_m=position_error_m
    )
    if floor.holes:
        raise NoPlanError(f"no single-drone plan: the floor has {len(floor.holes)} hole(s)")
    gs = SurveillanceGraph(fs.space, fs.gv, budget=budget, apart=Apart(fs.space.free, separation_m(floor.polygon)))
    starts = [0] if start is not None else list(fs.gv.nodes)
    if start is None and mapper is not map and all(gs.shadow(n).components for n in starts):
        gs.prefetch_relations(mapper)  # (a start that sees everything ends the search at once)
    result = search(gs, starts)
    pts = tuple(fs.xy(i) for i in result.path)
    return SingleDronePlan(pts, result.length_m, fs.cps, fs.gv, result, fs.flyable)


def room_route(
    floor: Floor,
    start: tuple[float, float],
    clearance_m: float,
    budget: Budget | None,
    sensor_range_m: float | None = None,
    position_error_m: float = 0.0,
) -> tuple[tuple[float, float], ...]:
    """A room's local plan (module level, so worker processes can run it)."""
    plan = plan_single_drone(
        floor,
        clearance_m=clearance_m,
        start=start,
        budget=budget,
        sensor_range_m=sensor_range_m,
        position_error_m=position_error_m,
    )
    return plan.waypoints


def room_routes(
    rooms: Sequence[Room], space: Space, clearance_m: float, mapper: Callable = map, budget: Budget | None = None
) -> RoomRoutes:
    """Each room's local route from its door point (`local_routes`; None where none was found),
    seen with the space's range and position error, by the room's outline (WKB)."""
    from planner.composed.composition import local_routes

    local = partial(room_route, sensor_range_m=space.sensor_range_m, position_error_m=space.position_error_m)
    return {r.polygon.wkb: p for r, p in zip(rooms, local_routes(rooms, clearance_m, local, mapper, budget))}


def plan_composed(
    floor: Floor,
    space: Space,
    clearance_m: float,
    start: tuple[float, float] | None,
    budget: Budget | None,
    mapper: Callable = map,
    progress: Progress | None = None,
    known: RoomRoutes | None = None,
) -> ComposedPlan:
    """The composed plan (see `planner.composed.composition`); CompositionFailed where its tour
    fails. `known`: the rooms' local routes (`room_routes`), when the caller has them already."""
    from planner.composed.composition import CompositionFailed, compose
    from planner.composed.regions import Regions, decompose
    from planner.composed.views import ViewCache

    flyable = flyable_space(floor, clearance_m, start=start).reachable
    regions = decompose(space, flyable, clearance_m)
    if len(regions.rooms) < MIN_ROOMS:
        raise CompositionFailed(f"{len(regions.rooms)} rooms behind doors: too few to compose")
    if known is not None and all(r.polygon.wkb in known for r in regions.rooms):
        planned = [known[r.polygon.wkb] for r in regions.rooms]
    else:
        planned = list(room_routes(regions.rooms, space, clearance_m, mapper, budget).values())
    # A room without a local plan is left in the core (whose viewpoints the tour visits).
    kept = [k for k, r in enumerate(planned) if r is not None]
    if not kept:
        raise CompositionFailed("no room has a local plan")
    if len(kept) < len(regions.rooms):
        rooms = tuple(regions.rooms[k] for k in kept)
        regions = Regions(rooms, space.free.difference(shapely.union_all([r.polygon for r in rooms])))
    routes = [r for r in planned if r is not None]
    composed = compose(
        space,
        flyable,
        regions,
        routes,
        clearance_m=clearance_m,
        start=start,
        budget=budget,
        views=ViewCache(space, regions, window_m=VIEW_WINDOW_M),
        mapper=mapper,
        progress=progress,
    )
    return ComposedPlan(composed, flyable)
