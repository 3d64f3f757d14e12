"""Division by guards, the paper's complex cut made exact: static guards (at G_v nodes here,
at any flyable post in `fewest_guards`) whose views cut the unseen floor into parts, and
explorers that clear the parts one by one.

An evader inside a part P (a connected component of the floor the guards do not see) cannot
leave P unseen: P is bounded by walls and by the guards' views, and the guards never move. So
once P has been cleared it stays clear, whatever the explorers do next, and parts can be
cleared in any order and at the same time by different explorers. A part is cleared either
by a G_v node that sees it whole (one stop), or by a single-drone plan of P taken as a floor
of its own (sound: inside P the explorer sees no more than the floor lets it), or on a floor
of rooms (`room_structures`) by the plan of the room holding P, from its door point and back
(sound alike: the room's walls and shut door block every sight line the floor's walls do;
tried first where the rooms were planned already, as the composed tour plans them). Guards are
chosen greedily until no part encloses a hole and every part has a clearing route. With a
sensor range, views end at the range (`Space.view`): parts are also bounded by the guards'
range polygons, and each part's plan is made for the same range."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import networkx as nx
import shapely
import shapely.errors
import shapely.ops
from shapely.geometry import Polygon

from planner.budget import Budget
from planner.composed.regions import Room
from planner.composed.structures import FloorStructures
from planner.cooperation.guard_posts import unseen_parts
from planner.cooperation.synchronise import drone_ids
from planner.errors import FloorPlanError, NoPlanError, PlanningTimeout
from planner.floors.floorplan import floor_from_rings
from planner.floors.routes import GraphStage, Router, Stage, TransitStage
from planner.floors.transit import transit_route
from planner.plan_file import DronePlan, Waypoint
from planner.points import Point
from planner.search.moves import Apart
from planner.search.surveillance import separation_m
from planner.search.visibility_graph import cornered_graph
from planner.single_drone import RoomRoutes, plan_single_drone

MIN_PART_M2 = 1e-4  # a route leaving less of its part unseen clears it (as the verifier's raster would)
PINCH_M = 1e-4  # channels narrower than twice this, along a guard's view, are closed
ROUTE_TOLERANCE_M = 1e-6  # route points on the flyable boundary keep their straight flights
HAND_OUT_NEAR = 8  # parts whose flights are compared for the next one an explorer visits
SIGHT_STEP_M = 0.25  # a part's route must see all of it from points this far apart (a sanity check)


@dataclass(frozen=True)
class Part:
    region: Polygon
    route: tuple[Point, ...]  # explorer waypoints that clear it (one point: a node that sees it whole)
    length_m: float


@dataclass(frozen=True)
class Division:
    guards: tuple[Point, ...]  # guard posts (flyable points, G_v nodes or not)
    parts: tuple[Part, ...]
    explorers: tuple[tuple[Point, ...], ...]  # waypoints per explorer, transit legs included

    def with_explorers(self, fs: FloorStructures, explorers: int) -> Division:
        """The same guards and parts shared among `explorers`."""
        return Division(self.guards, self.parts, _hand_out(fs, list(self.parts), explorers))

    @property
    def drones(self) -> int:
        return len(self.guards) + len(self.explorers)

    @property
    def makespan_m(self) -> float:
        return max((_length(r) for r in self.explorers), default=0.0)

    @property
    def length_m(self) -> float:
        return sum(_length(r) for r in self.explorers)

    def drone_plans(self, assigned: Sequence[int] | None = None) -> tuple[DronePlan, ...]:
        """The explorers' routes, then the guard posts, route i flown by drone `assigned[i]`
        (default: in that order); every drone starts at its first waypoint."""
        routes = [*self.explorers, *((g,) for g in self.guards)]
        order = list(assigned) if assigned is not None else list(range(len(routes)))
        by_drone: list[tuple[Point, ...]] = [()] * len(routes)
        for route, k in zip(routes, order):
            by_drone[k] = route
        return tuple(
            DronePlan(i, tuple(Waypoint(x, y) for x, y in r)) for i, r in zip(drone_ids(len(routes)), by_drone)
        )


def divide(
    fs: FloorStructures,
    *,
    max_drones: float,
    clearance_m: float,
    budget: Budget,
    min_guards: int = 0,
    rooms_planned: RoomRoutes | None = None,
) -> Division:
    """Guards and one explorer's route with at most `max_drones` drones (NoPlanError if the
    greedy choice needs more); `min_guards` 1 when one drone is known not to clear the floor;
    `rooms_planned`: the rooms' local routes (`single_drone.room_routes`), tried first for the
    parts inside them."""
    guards: list[int] = []
    cache: dict = {}
    for room in fs.rooms:
        route = (rooms_planned or {}).get(room.polygon.wkb)
        if route is not None and all(fs.flyable.covers(shapely.Point(p)) for p in route):
            cache[room] = _from_door(fs, room, route, _length(route))
    while len(guards) + 1 <= max_drones:
        budget.check()
        parts = list(unseen_parts(fs.space.free, [fs.views[g] for g in guards]))
        enclosing = [p for p in parts if p.interiors]
        if not enclosing and len(guards) >= min_guards:
            cleared, failed = clear_parts(fs, parts, clearance_m, budget, cache)
            if failed is None:
                return Division(
                    tuple(fs.xy(g) for g in guards),
                    tuple(cleared),
                    _hand_out(fs, cleared, 1, floor_router(fs, budget.check)),
                )
            target = failed
        else:
            target = parts[0] if not enclosing and parts else None
        guards.append(_next_guard(fs.views, parts, guards, target, budget.check))
    raise NoPlanError(f"division by guards needs more than {max_drones:g} drones")


def division_at(
    fs: FloorStructures,
    guards: Sequence[Point],
    parts: Sequence[Polygon],
    clearance_m: float,
    budget: Budget,
    cache: dict,
    router: Router | None = None,
) -> Division | None:
    """The division with guards at `guards` (flyable points) whose unseen `parts` (largest
    first) enclose no hole; None when some part has no clearing route or the explorer no flight
    between two."""
    if not parts:
        return None  # the guards see everything: a static cover, planned as such
    cleared, failed = clear_parts(fs, parts, clearance_m, budget, cache)
    if failed is not None:
        return None
    try:
        explorers = _hand_out(fs, cleared, 1, router or floor_router(fs, budget.check))
    except NoPlanError:  # no flyable path between two parts' routes (HouseExpo 00922f91): no division here
        return None
    return Division(tuple(guards), tuple(cleared), explorers)


def clear_parts(fs, parts, clearance_m: float, budget: Budget, cache: dict) -> tuple[list[Part], Polygon | None]:
    """How explorers clear `parts` (largest first, those `joined_parts` links taken as one, and
    those one room's route clears), up to the first part with no route (the largest that has
    none, returned second; None when every part has one)."""
    cleared: list[Part] = []
    for p in joined_parts(fs.space.free, parts):
        c = _clear(fs, p, clearance_m, budget, cache)
        if c is None:
            return cleared, p
        # parts of one room cleared by the room's route: one visit
        same = next((k for k, o in enumerate(cleared) if len(o.route) > 1 and o.route == c.route), None)
        if same is None:
            cleared.append(c)
        else:
            cleared[same] = Part(shapely.union_all([cleared[same].region, c.region]), c.route, c.length_m)
    return cleared, None


def _next_guard(
    views: dict, parts: list[Polygon], guards: list[int], target: Polygon | None, check: Callable[[], None]
) -> int:
    """The node that leaves the fewest holes enclosed by the unseen floor, then sees the most
    of it (of `target` alone when a part has no clearing route)."""
    unseen = [target] if target is not None else parts

    def score(n: int):
        check()
        seen_m2 = -sum(views[n].intersection(p).area for p in unseen if views[n].intersects(p))
        if target is not None:  # only what it sees of the target counts
            return (0, seen_m2, n)
        rest = [p.difference(views[n]) for p in parts]
        enclosed = sum(len(g.interiors) for r in rest for g in shapely.get_parts(r) if g.geom_type == "Polygon")
        return (enclosed, seen_m2, n)

    return min((n for n in views if n not in guards), key=score)


def joined_parts(free: Polygon, parts: Sequence[Polygon]) -> list[Polygon]:
    """`parts` (largest first) with those that a free segment shorter than `separation_m` links
    across the guards' seen strip (`Apart`) closed into one part, the strip's narrow end with
    them: the verifier's raster lets contamination across so thin a strip, so parts the
    explorers clear one at a time must be kept farther apart than that (issue 23: a pillar room
    whose part, cleared first, was recontaminated at 0.104 m cells from the part beside it,
    cleared later). A group that does not close into one polygon stays a MultiPolygon, which
    only a stop that sees it whole clears."""
    apart = Apart(free, separation_m(free))
    links = nx.Graph()
    links.add_nodes_from(range(len(parts)))
    tree = shapely.STRtree(list(parts))
    for i, p in enumerate(parts):
        for j in tree.query(p, predicate="dwithin", distance=apart.distance_m):
            if i < j and apart.joins(p, parts[j]):
                links.add_edge(i, int(j))
    out: list[Polygon] = []
    for group in nx.connected_components(links):
        if len(group) == 1:
            out.append(parts[next(iter(group))])
            continue
        members = shapely.union_all([parts[k] for k in group])
        r = apart.distance_m / 2 + PINCH_M
        closed = members.buffer(r, join_style="mitre").buffer(-r, join_style="mitre").intersection(free)
        pieces = [g for g in shapely.get_parts(closed) if g.intersection(members).area > MIN_PART_M2]
        out.append(shapely.union_all([members, *pieces]))
    return sorted(out, key=lambda g: -g.area)


def _clear(fs: FloorStructures, part: Polygon, clearance_m: float, budget: Budget, cache: dict) -> Part | None:
    """How an explorer clears `part`: a stop at a node that sees it whole, else a single-drone
    plan of the part as a floor (None: no route found)."""
    key = part.wkb
    if key not in cache:
        try:
            cache[key] = _clear_uncached(fs, part, clearance_m, budget, cache)
        except _OutOfShare:  # not cached: a later try, on a share of its own, may find the route
            return None
    return cache[key]


class _OutOfShare(Exception):
    """A part's or room's one-drone plan ran out of its share of the time: no route found, but
    none ruled out (a set of guards tried later must not take it for the part's verdict)."""


def _clear_uncached(fs, part, clearance_m, budget, cache: dict) -> Part | None:
    budget.check()
    for n, view in fs.views.items():
        if part.area - view.intersection(part).area <= MIN_PART_M2:
            return Part(part, (fs.xy(n),), 0.0)
    room = next((r for r in fs.rooms if part.difference(r.polygon).area <= MIN_PART_M2), None)
    # A room's route clears the room as a floor of its own, whose walls and shut door block at
    # least the sight lines the floor's walls do, so it clears every part inside the room.
    found = cache.get(room)  # the room's route, if planned already
    if found is not None:
        return Part(part, *found)
    floor = _part_floor(part)
    found = _planned(fs, floor, clearance_m, budget) if floor is not None else None
    if found is not None and _sees(fs, found[0], part, budget):
        return Part(part, *_from_door(fs, room, found[0], found[1]))
    # The part as a floor of its own keeps its drone off the guards' view edges, whose wedges
    # it may then not see into (issue 23: nook rooms cut by a view through the door); the room
    # holding it, a floor of walls and its shut door, is planned once for all its parts instead.
    if room is None or room in cache:  # (tried above)
        return None
    room_plan = _planned(fs, _room_floor(room), clearance_m, budget, room.door_point)
    cache[room] = found = None if room_plan is None else _from_door(fs, room, room_plan[0], room_plan[1])
    return None if found is None else Part(part, *found)


def _planned(fs, floor, clearance_m: float, budget: Budget, start: Point | None = None):
    """A one-drone plan of `floor` (a part or a room) whose route is flyable on the whole floor,
    as (route, length, the plan); None if there is none; `_OutOfShare` if its time ran out."""
    try:
        single = plan_single_drone(
            floor,
            clearance_m=clearance_m,
            start=start,
            budget=budget.share(),
            sensor_range_m=fs.space.sensor_range_m,
            position_error_m=fs.space.position_error_m,
        )
    except PlanningTimeout:
        raise _OutOfShare from None
    except (NoPlanError, FloorPlanError, shapely.errors.GEOSException):
        # GEOS can fail on a part's float outline (two_corridors-5 of `planner.floors.offices`:
        # "found two shells in EdgeRing list"): no route for it, as for a part one drone cannot clear
        return None
    route = tuple(single.waypoints)
    if not all(fs.flyable.covers(shapely.Point(p)) for p in route):
        return None
    return route, single.length_m, single


def _room_floor(room: Room):
    return floor_from_rings(room.polygon.exterior.coords[:-1], name="room")


def _from_door(
    fs: FloorStructures, room: Room | None, route: tuple[Point, ...], length_m: float
) -> tuple[tuple[Point, ...], float]:
    """A route in `room` from its door point (a G_v node) and back to it, so that explorers
    come and go over G_v, not over the whole floor's corners (each flight between parts cost a
    search of thousands of edges on offices of rooms, issue 23). Every way in passes the door,
    so this costs little more. Without a room, the route as it is."""
    if room is None:
        return route, length_m
    inside = fs.flyable.intersection(room.polygon)
    door = room.door_point
    try:
        into = transit_route(inside, door, route[0]) if route[0] != door else None
        back = transit_route(inside, route[-1], door) if route[-1] != door else None
    except NoPlanError:
        return route, length_m
    full = _dedupe([*((door, *into) if into is not None else ()), *route, *((*back, door) if back is not None else ())])
    return full, _length(full)


def _sees(fs, route, part, budget: Budget) -> bool:
    """Whether `route` sees all of `part` from its stops and points `SIGHT_STEP_M` apart along it."""
    unseen = part
    for p in [*route, *_along(route, SIGHT_STEP_M)]:  # the stops first: they usually see it all
        budget.check()
        unseen = unseen.difference(fs.view_at(p))
        if unseen.area <= MIN_PART_M2:
            return True
    return False


def _along(route, step_m: float) -> list[Point]:
    """Points along `route` at most `step_m` apart (for the check that it sees its part)."""
    out = [route[0]]
    for a, b in zip(route, route[1:]):
        k = max(1, math.ceil(math.dist(a, b) / step_m))
        out += [(a[0] + (b[0] - a[0]) * i / k, a[1] + (b[1] - a[1]) * i / k) for i in range(1, k + 1)]
    return out


def _part_floor(part: Polygon):
    """The part as a floor of its own. Where a guard's view grazes an obstacle, the part
    reaches around it through a channel of float width, which the guard sees: the channel is
    closed (opening by `PINCH_M`) and the obstacle joined to the part's outline by a slit
    there, so the part stays one simply connected floor. None if it encloses a hole."""
    clean = part.buffer(-PINCH_M, join_style="mitre").buffer(PINCH_M, join_style="mitre")
    if clean.geom_type != "Polygon" or clean.is_empty:
        return None
    for ring in clean.interiors:
        a, b = shapely.ops.nearest_points(shapely.LinearRing(ring), clean.exterior)
        if a.distance(b) > 4 * PINCH_M:
            return None  # a real hole inside the part
        clean = clean.difference(shapely.LineString([a, b]).buffer(a.distance(b) / 2 + PINCH_M, cap_style="flat"))
    if clean.geom_type != "Polygon" or clean.interiors:
        return None
    try:
        return floor_from_rings(clean.exterior.coords[:-1], name="part")
    except (ValueError, FloorPlanError):
        return None


def _hand_out(
    fs: FloorStructures, parts: list[Part], explorers: int, router: Router | None = None
) -> tuple[tuple[Point, ...], ...]:
    """Parts handed out longest first to the explorer that would finish them soonest; each
    explorer visits its parts nearest first along G_v."""
    router = router or floor_router(fs)
    loads: list[list[Part]] = [[] for _ in range(explorers)]
    for part in sorted(parts, key=lambda p: -p.length_m):
        k = min(range(explorers), key=lambda e: (sum(p.length_m for p in loads[e]) + _spread(loads[e], part), e))
        loads[k].append(part)
    routes = []
    for load in loads:
        if not load:
            continue
        route = list(load[0].route)
        rest = load[1:]
        while rest:
            # Among many parts, the nearest by flight of the few nearest in a straight line (a
            # flight costs a search).
            near = (
                rest
                if len(rest) <= HAND_OUT_NEAR
                else sorted(rest, key=lambda p: math.dist(route[-1], p.route[0]))[:HAND_OUT_NEAR]
            )
            nxt = min(near, key=lambda p: _distance(router, route[-1], p.route[0]))
            rest.remove(nxt)
            route += router.path(route[-1], nxt.route[0])[1:] + list(nxt.route[1:])
        routes.append(_dedupe(route))
    return tuple(routes)


def _spread(load: list[Part], part: Part) -> float:
    """Rough transit cost of adding `part` to an explorer's parts (straight-line distance)."""
    return min((math.dist(p.route[-1], part.route[0]) for p in load), default=0.0)


def floor_router(fs: FloorStructures, check: Callable[[], None] | None = None) -> Router:
    """Shortest flyable paths between points over G_v (each pair's path found once); where G_v
    has none, over G_v with the flyable space's near corners (for points in narrow passages no
    node sees), then over every corner (a door between two rooms' corners)."""
    cornered: list[nx.Graph] = []

    def with_corners() -> nx.Graph:  # built when first needed; ours, so a and b join it only for the search
        if not cornered:
            cornered.append(cornered_graph(fs.cps, fs.flyable, check=check))
        return cornered[0]

    stages: list[Stage] = [GraphStage(fs.gv.copy), GraphStage(with_corners, own=True), TransitStage(fs.flyable, check)]
    return Router(fs.flyable, stages, tolerance_m=ROUTE_TOLERANCE_M, check=check, cache=True)


def _distance(router: Router, a: Point, b: Point) -> float:
    return _length(router.path(a, b))


def _dedupe(route: list[Point]) -> tuple[Point, ...]:
    out = [route[0]]
    for p in route[1:]:
        if p != out[-1]:
            out.append(p)
    return tuple(out)


def _length(route) -> float:
    return sum(math.dist(a, b) for a, b in zip(route, route[1:]))
