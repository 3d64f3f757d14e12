"""Re-planning after a trouble: a fresh team plan of the whole floor for the drones still able
to fly, each drone given the plan slot it reaches soonest, with a transit route to it.

Pure planning (no I/O, the clock injected): the driver runs it on the real clock outside the
coordinator. Sound and simple: when the team changes, everything counts as contaminated
again (what was cleared may be recontaminated while the team re-stages), and the new plan
clears the floor from scratch, so the worst-case evader is caught whatever happened before.

    planned = plan_floor(floor, max_drones=4, altitude_m=3, speed_m_s=5, clock=time.perf_counter)
    routes = {d: transit_route(planned.flyable, pos, first_wp) ...}
    plan, routes = assign(planned, positions)        # slots -> vehicles, wait_for renamed
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import networkx as nx
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.ops import nearest_points

from planner.errors import NoPlanError, PlannerError
from planner.floors.floorplan import Floor
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint
from planner.planning import PlanOptions, make_team_plan

Point = tuple[float, float]
MAX_EXACT_ASSIGNMENT = 7  # slots assigned by trying every permutation up to this many drones


@dataclass(frozen=True)
class TeamReplan:
    """A fresh plan of the floor (drones named d1..dk) and where its drones may fly."""

    plan: Plan
    flyable: object  # the flyable region (shapely) transit routes stay in
    areas: frozenset[str]  # the critical points' names ("cp0", ...): all contaminated again
    planning_time_s: float

    @property
    def drones_needed(self) -> int:
        return len(self.plan.drones)


def plan_floor(
    floor: Floor,
    *,
    max_drones: int,
    altitude_m: float,
    speed_m_s: float,
    clearance_m: float = 0.3,
    time_limit_s: float = 30.0,
    clock: Callable[[], float] = time.perf_counter,
    sensor_range_m: float | None = None,
) -> TeamReplan | str:
    """The fewest drones the team planner reaches for `floor`, at most `max_drones`, seeing
    within `sensor_range_m` (None: unlimited); the reason (a string) when there is no such plan."""
    if max_drones < 1:
        return "no drone is left to fly"
    options = PlanOptions(
        drones=max_drones,
        clearance_m=clearance_m,
        speed_m_s=speed_m_s,
        altitude_m=altitude_m,
        time_limit_s=time_limit_s,
        sensor_range_m=sensor_range_m,
    )
    try:
        outcome = make_team_plan(floor, options, clock=clock)
    except NoPlanError as exc:
        return str(exc)
    except PlannerError as exc:
        return f"planning failed: {exc}"
    areas = frozenset(f"cp{i}" for i in range(len(outcome.route.critical_points)))
    return TeamReplan(outcome.plan, outcome.route.flyable, areas, outcome.planning_time_s)


INSIDE_MARGIN_M = 0.02


def _inside(flyable, p: Point) -> Point:
    """`p`, or the nearest point a hair inside the flyable region when `p` is on its edge or
    just outside (near a wall, at a corner): routes from the edge itself graze it."""
    inner = flyable.buffer(-INSIDE_MARGIN_M)
    if inner.covers(ShapelyPoint(p)):
        return p
    q = nearest_points(flyable.buffer(-2 * INSIDE_MARGIN_M), ShapelyPoint(p))[0]
    return (float(q.x), float(q.y))


class TransitGraph:
    """Straight flyable flights between the corners of the flyable region shrunk by a hair,
    built once per re-plan (testing every pair of corners is the costly part); routes attach
    their two ends to it. `check()` is called between batches of segments (a time limit's)."""

    BATCH = 20_000

    def __init__(self, flyable, *, check: Callable[[], None] | None = None):
        self.flyable = flyable
        self.check = check
        self._ends: dict[str, Point] = {}
        inner = flyable.buffer(-INSIDE_MARGIN_M).simplify(INSIDE_MARGIN_M)
        self.corners = [
            (float(x), float(y))
            for part in shapely.get_parts(inner)
            for ring in (part.exterior, *part.interiors)
            for x, y in list(ring.coords)[:-1]
        ]
        shapely.prepare(flyable)
        self.graph = nx.Graph()
        self.graph.add_nodes_from(range(len(self.corners)))
        self._join(list(itertools.combinations(range(len(self.corners)), 2)), self.corners)

    def _join(self, pairs: list[tuple], points: Sequence[Point]) -> None:
        """Adds the pairs (indices into `points`, or a name and an index) a straight flyable flight joins."""
        for k in range(0, len(pairs), self.BATCH):
            if self.check is not None:
                self.check()
            batch = pairs[k : k + self.BATCH]
            ends = [(self._xy(i, points), self._xy(j, points)) for i, j in batch]
            ok = shapely.covers(self.flyable, shapely.linestrings(ends))
            self.graph.add_weighted_edges_from(
                (i, j, math.dist(a, b)) for (i, j), (a, b), good in zip(batch, ends, ok) if good
            )

    def _xy(self, node, points: Sequence[Point]) -> Point:
        return points[node] if isinstance(node, int) else self._ends[node]

    def route(self, start: Point, goal: Point) -> tuple[Point, ...]:
        """The points of a shortest flyable route from `start` to `goal`, both left out (an end
        just outside the flyable region is joined to its nearest flyable point, which is kept)."""
        self._ends = {"a": _inside(self.flyable, start), "b": _inside(self.flyable, goal)}
        pairs = [("a", "b")] + [(e, i) for e in ("a", "b") for i in range(len(self.corners))]
        try:
            self._join(pairs, self.corners)
            try:
                path = nx.shortest_path(self.graph, "a", "b", weight="weight")
            except (nx.NetworkXNoPath, nx.NodeNotFound):
                raise NoPlanError(
                    f"no flyable route from ({start[0]:.1f}, {start[1]:.1f}) to ({goal[0]:.1f}, {goal[1]:.1f})"
                ) from None
        finally:
            self.graph.remove_nodes_from([n for n in ("a", "b") if n in self.graph])
        route = [self._xy(n, self.corners) for n in path]
        return tuple(
            p for i, p in enumerate(route) if not (i == 0 and p == start) and not (i == len(route) - 1 and p == goal)
        )


def transit_route(flyable, start: Point, goal: Point) -> tuple[Point, ...]:
    """The points of a shortest flyable route from `start` to `goal`, both left out (an end
    just outside the flyable region is joined to its nearest flyable point, which is kept):
    a visibility graph over the two ends and the corners of the flyable region shrunk by a
    hair, edges where the straight segment stays flyable."""
    return TransitGraph(flyable).route(start, goal)


def route_length_m(start: Point, route: Sequence[Point], goal: Point) -> float:
    pts = [start, *route, goal]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(pts))


def transit_costs(
    replan: TeamReplan, positions: Mapping[str, Point], *, check: Callable[[], None] | None = None
) -> dict[tuple[str, str], tuple[tuple[Point, ...], float]]:
    """(vehicle, slot) -> (transit route, its length in metres) for every vehicle and slot,
    over one `TransitGraph` (`check` as there)."""
    graph = TransitGraph(replan.flyable, check=check)
    out = {}
    for vehicle, pos in positions.items():
        for slot in replan.plan.drones:
            goal = (slot.waypoints[0].x, slot.waypoints[0].y)
            route = graph.route(pos, goal)
            out[(vehicle, slot.id)] = (route, route_length_m(pos, route, goal))
    return out


def assign(
    replan: TeamReplan, vehicles: Sequence[str], costs: Mapping[tuple[str, str], tuple[tuple[Point, ...], float]]
) -> tuple[Plan, dict[str, tuple[Point, ...]]]:
    """The plan flown by `vehicles` (at least as many as slots): each slot given to a vehicle
    so that the longest transit, then the total, is least; drones renamed to their vehicles
    (wait_for too). Returns the plan and each vehicle's transit route."""
    slots = [d.id for d in replan.plan.drones]
    if len(vehicles) < len(slots):
        raise NoPlanError(f"the plan needs {len(slots)} drones, {len(vehicles)} are left")
    vehicles = sorted(vehicles)

    def key(chosen: Sequence[str]) -> tuple[float, float]:
        lengths = [costs[(v, s)][1] for v, s in zip(chosen, slots)]
        return (max(lengths, default=0.0), sum(lengths))

    best: Sequence[str]
    if len(vehicles) <= MAX_EXACT_ASSIGNMENT:
        best = min(itertools.permutations(vehicles, len(slots)), key=key)
    else:  # greedy: each slot in turn to the nearest vehicle left
        left, greedy = list(vehicles), []
        for s in slots:
            v = min(left, key=lambda v: costs[(v, s)][1])
            left.remove(v)
            greedy.append(v)
        best = greedy
    name = dict(zip(slots, best))
    drones = tuple(
        DronePlan(
            name[d.id],
            tuple(
                Waypoint(w.x, w.y, tuple(WaitFor(name[f.drone], f.waypoint) for f in w.wait_for)) for w in d.waypoints
            ),
        )
        for d in replan.plan.drones
    )
    plan = replace(replan.plan, drones=drones)
    return plan, {name[s]: costs[(name[s], s)][0] for s in slots}
