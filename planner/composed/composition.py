"""Composed single-drone plans for large floors: rooms cleared by local plans, glued along a
route that an exact conservative check follows from start to end.

The floor F is cut at its doors into dead-end rooms and a core (`planner.composed.regions`). Each room's
local problem, "clear this room from just inside its door", is solved once per room shape by
the exact planner (passed in as `local_plan`: the G_s search of `planner.search.surveillance`) on the
room taken as a floor of its own, and re-used for every room of that shape. A greedy tour then
glues them: from where the drone is, it takes the nearest room (or core viewpoint) whose visit
clears something and lets nothing clear become contaminated again, flies there along the
shortest flyable path it knows, and flies the room's local route.

Soundness. The composition only proposes; what makes the plan clearing is the check it passes,
which follows the worst-case contamination C (the region where the evader may be) along the
whole route with the shadow-union rule of `planner.search.moves`, on polygons (`planner.composed.route_check`
does it on tiles of the floor, so a step costs what it sees):

* at the start, C = F minus the view from the start;
* over a straight step q -> q', an arbitrarily fast evader can be anywhere unseen at q or at q'
  and connected there to where it was: in a simply connected floor a point seen from both q and
  q' is seen from the whole step (the triangle q, q', x lies in F), so every unseen evader path
  stays in Z = F minus (V(q) and V(q')), and C' = (the components of Z that meet C) minus V(q');
* a step whose C' is larger than C is bisected (down to `MIN_STEP_M`) before it is accepted:
  finer steps only make C' smaller, both stay conservative.

The views may be clipped to a window round the viewpoint (`planner.composed.views`): seeing less only
makes C larger, so the rule stays conservative. With a sensor range the views V are those within
range (`Space.view`, culled the same way by `planner.composed.views`), and the rule holds as it is: a point
within range of both q and q' is within range of the whole step (the distance to a point is
convex along a segment). Rooms' local plans and the core's viewpoints are made for the same
range.

Local plans never enter the argument except through the route they add: a room is clear when the
check says so. The plan is returned only if C is empty at the end; otherwise the composition
fails (`CompositionFailed`) and the caller falls back to the exact search. Only simply connected
floors are composed (one drone never clears a floor with a hole). The independent verifier
(`planner.verifier`) still checks every plan `fleet plan` writes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from planner.budget import Budget
from planner.composed.regions import Regions, Room, core_points
from planner.composed.route_check import MIN_AREA_M2, RouteCheck, State
from planner.composed.views import ViewCache
from planner.errors import FloorPlanError, NoPlanError, PlanningTimeout
from planner.floors.floorplan import Floor, floor_from_rings
from planner.floors.routes import PointsStage, Router
from planner.points import Point
from planner.search.space import Space

Progress = Callable[[str, int, int], None]  # (phase, done, total)
LocalPlan = Callable[[Floor, Point, float, Budget | None], tuple[Point, ...]]
MAX_TRIES = 8  # candidate visits simulated per tour stop
MAX_STOPS_PER_TASK = 3
NEAR_POINTS = 16  # transit flights are tried to this many nearest points first
ROUTE_TOLERANCE_M = 1e-6  # route points on the flyable boundary keep their straight flights
SHAPE_DECIMALS = 3


class CompositionFailed(NoPlanError):
    """The composed tour did not clear the floor (the exact search may still)."""


@dataclass(frozen=True)
class ComposedRoute:
    waypoints: tuple[Point, ...]
    length_m: float
    rooms: int
    shapes: int  # distinct room shapes planned
    steps_checked: int


@dataclass(frozen=True)
class _Task:
    route: tuple[Point, ...]  # flown in order; route[0] is where the visit starts
    room: int | None  # index of the room (None: a core viewpoint)
    door: Point | None  # outside point of the room's door (transit goes through it)


def local_routes(
    rooms: Sequence[Room],
    clearance_m: float,
    local_plan: LocalPlan,
    mapper: Callable = map,
    budget: Budget | None = None,
) -> list[tuple[Point, ...] | None]:
    """Each room's local route (from its door point; None where none was found in time), planned
    once per shape; `mapper` runs the distinct shapes' plans (`map`, or a pool's map)."""
    keys, frames = [], []
    for room in rooms:
        key, frame = _shape_key(room)
        keys.append(key)
        frames.append(frame)
    distinct = sorted(set(keys))
    left_s = None if budget is None else budget.left_s()
    planned = dict(zip(distinct, mapper(_plan_shape(local_plan), [(k, clearance_m, left_s) for k in distinct])))
    return [
        None if planned[key] is None else tuple(frame.to_world(p) for p in planned[key])
        for key, frame in zip(keys, frames)
    ]


class _plan_shape:
    """Picklable job: plan one normalised room shape (door point at the origin) within the
    seconds left (on a worker's own clock)."""

    def __init__(self, local_plan: LocalPlan):
        self.local_plan = local_plan

    def __call__(self, job) -> tuple[Point, ...] | None:
        (ring, start), clearance_m, left_s = job
        budget = Budget.on_worker(left_s, left_s)
        try:
            return tuple(self.local_plan(floor_from_rings(ring, name="room"), start, clearance_m, budget))
        except (NoPlanError, PlanningTimeout, FloorPlanError):
            return None


@dataclass(frozen=True)
class _Frame:
    origin: Point
    cos: float
    sin: float

    def to_world(self, p: Point) -> Point:
        x, y = p
        return (self.origin[0] + self.cos * x - self.sin * y, self.origin[1] + self.sin * x + self.cos * y)

    def to_local(self, p: Point) -> Point:
        x, y = p[0] - self.origin[0], p[1] - self.origin[1]
        return (self.cos * x + self.sin * y, -self.sin * x + self.cos * y)


def _shape_key(room: Room):
    """The room in a frame with its door point at the origin and the door along +x, rounded,
    its ring starting at its lowest vertex: equal keys are the same room up to a rigid move."""
    (ax, ay), (bx, by) = room.door
    px, py = room.door_point
    # Orient the door so that the room is on its left.
    cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    if cross < 0:
        ax, ay, bx, by = bx, by, ax, ay
    angle = math.atan2(by - ay, bx - ax)
    frame = _Frame(room.door_point, math.cos(angle), math.sin(angle))
    ring = [frame.to_local(p) for p in list(room.polygon.exterior.coords)[:-1]]
    ring = [(round(x, SHAPE_DECIMALS) + 0.0, round(y, SHAPE_DECIMALS) + 0.0) for x, y in ring]
    k = min(range(len(ring)), key=lambda i: ring[i])
    ring = ring[k:] + ring[:k]
    return (tuple(ring), (0.0, 0.0)), frame


def compose(
    space: Space,
    flyable,
    regions: Regions,
    routes: list[tuple[Point, ...]],
    *,
    clearance_m: float,
    start: Point | None,
    budget: Budget | None,
    views: ViewCache,
    mapper: Callable = map,
    progress: Progress | None = None,
) -> ComposedRoute:
    """The greedy tour over the rooms' local `routes` (and the core's viewpoints), checked;
    `mapper` computes the views of the tour's candidate stops ahead (on workers, say)."""
    if space.free.interiors:
        raise CompositionFailed("a floor with holes is not composed")
    tick = budget.check if budget else None
    core = [
        p.xy for p in core_points(regions, flyable, clearance_m, tick, space.sensor_range_m, space.position_error_m)
    ]
    tasks = [_Task(r, k, room.outside_point) for k, (room, r) in enumerate(zip(regions.rooms, routes))]
    tasks += [_Task((p,), None, None) for p in core]
    points = [p for t in tasks for p in t.route] + [room.outside_point for room in regions.rooms]
    router = Router(flyable, [PointsStage(points, NEAR_POINTS)], tolerance_m=ROUTE_TOLERANCE_M)
    views.prefetch([p for t in tasks for p in t.route] + [room.outside_point for room in regions.rooms], mapper)
    check = RouteCheck(space, regions, views, budget)
    failed: CompositionFailed | None = None
    # The tour starts at an end of the floor (from `start`, it flies there first); if the tour
    # from one end fails, from the other.
    for first in _ends(tasks, space):
        try:
            route = _tour(tasks, first, start, router, check, budget, progress, len(regions.rooms))
        except CompositionFailed as exc:
            failed = exc
            continue
        waypoints = _dedupe(route)
        length = sum(math.dist(a, b) for a, b in zip(waypoints, waypoints[1:]))
        return ComposedRoute(waypoints, length, len(regions.rooms), len(set(routes)), check.steps)
    raise failed or CompositionFailed("no room to start from")


def _tour(tasks, first: int, start, router, check, budget, progress, total: int) -> list[Point]:
    """The greedy tour from task `first` (see the module docstring); CompositionFailed if it
    cannot go on without letting a cleared room be contaminated again."""
    task = tasks[first]
    route = list(task.route) if start is None else _leg(router, start, task.route[0], task.door) + list(task.route[1:])
    state = check.follow(route, check.start(route[0]))
    here = route[-1]
    for _stop in range(MAX_STOPS_PER_TASK * len(tasks) + 1):
        if state.area <= MIN_AREA_M2:
            break
        if budget is not None:
            budget.check()
        useful = [i for i, t in enumerate(tasks) if _useful(check, t, state)]
        if not useful:
            raise CompositionFailed("the tour has nothing left to visit but the floor is not clear")
        if progress is not None:
            progress("rooms cleared", total - len(state.dirty), total)
        order = sorted(useful, key=lambda i: (tasks[i].room is None, math.dist(here, tasks[i].route[0]), i))
        chosen = None
        for i in order[:MAX_TRIES]:
            legs = _leg(router, here, tasks[i].route[0], tasks[i].door) + list(tasks[i].route[1:])
            after = check.follow(legs, state)
            gained = len(after.dirty) < len(state.dirty) or (
                tasks[i].room is None and after.area < state.area - MIN_AREA_M2
            )
            if after.dirty <= state.dirty and gained:
                chosen = (legs, after)
                break
        if chosen is None:
            raise CompositionFailed("every next visit the tour tried lets a cleared room be contaminated again")
        legs, state = chosen
        route += legs[1:]
        here = route[-1]
    else:
        raise CompositionFailed("the tour goes round in circles")
    if progress is not None:
        progress("rooms cleared", total, total)
    return route


def _ends(tasks: list[_Task], space: Space) -> list[int]:
    """The ends of the floor: the room farthest from the room farthest from the centre, and
    that one (the two ends of the region tree's longest path, roughly)."""
    rooms = [i for i, t in enumerate(tasks) if t.room is not None] or list(range(len(tasks)))
    c = space.free.centroid
    far = max(rooms, key=lambda i: (math.dist((c.x, c.y), tasks[i].route[0]), -i))
    other = max(rooms, key=lambda i: (math.dist(tasks[far].route[0], tasks[i].route[0]), -i))
    return list(dict.fromkeys([other, far]))


def _useful(check: RouteCheck, task: _Task, state: State) -> bool:
    """Whether the visit would see contaminated area."""
    if task.room is not None:
        return task.room in state.dirty
    return check.contaminated_area(check.views.view(task.route[0]), state) > MIN_AREA_M2


def _leg(router: Router, a: Point, b: Point, via: Point | None) -> list[Point]:
    """A flyable path from `a` to `b`, through `via` (a room's door) when `b` is in sight of it."""
    try:
        if router.straight(a, b):
            return [a, b]
        if via is not None and via != a and router.straight(via, b):
            return router.search(a, via) + [b]
        return router.search(a, b)
    except NoPlanError as exc:
        raise CompositionFailed(str(exc)) from None


def _dedupe(route: list[Point]) -> tuple[Point, ...]:
    out = [route[0]]
    for p in route[1:]:
        if math.dist(p, out[-1]) > 1e-9:
            out.append(p)
    return tuple(out)
