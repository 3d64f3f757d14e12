"""A building's search: every level planned on its own, its portal landings held throughout.

Soundness. A guard is posted on each level where its view, robust to the position error and
within the sensor range, covers landings of the portals there; guards stand from t = 0 to the
end. Then no landing cell of any level is ever unseen, so no contamination passes between
levels (a portal's landings are joined only through unseen cells), and each level is on its
own as its floor plan is. Its plan, searched on that floor, clears it against the worst-case
evader; the guards only add to what is seen, and more seen at every moment leaves less
contaminated (the step rule's passable set shrinks and its cleared set grows), so the level
is clear when its plan is, and the building when every level is. Levels start independently:
a level not yet searched lets nothing through its held landings.
`planner.verifier.building` checks the whole, levels and portals together.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.building_plan import BuildingPlan, Landing, LevelPlan, Portal
from planner.errors import NoPlanError
from planner.floors.building import Building, level_floor
from planner.floors.floorplan import Floor
from planner.floors.flyable import without_closed_parts
from planner.floors.geodesy import GeoOrigin
from planner.geometry.robust import nominal_clearance_m
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint
from planner.planning import PlanOptions, make_plan
from planner.search.space import BOUND_SLACK_M2, Space, first_best

MIN_LANDING_M2 = 0.05  # a landing's part in a level's free space smaller than this is no landing
POST_SPACING_M = 0.4  # candidate guard posts round a landing
POST_REACH_M = 4.0  # ... within this of it
COVER_SLACK_M2 = 1e-3  # a landing counts as covered with less than this unseen


@dataclass(frozen=True)
class LevelJob:
    """One level to plan and its landings to hold (picklable, for a worker)."""

    level: str
    floor: Floor
    landings: tuple[Polygon, ...]
    options: PlanOptions


def portals_of(building: Building, floors: dict[str, Floor]) -> tuple[Portal, ...]:
    """The building's connectors as portals: their landings' parts in the levels' free space,
    where at least two levels keep one."""
    out = []
    for c in building.connectors:
        landings = []
        for level_id, footprint in zip(c.level_ids, c.footprints):
            if level_id not in floors:
                continue
            part = footprint.intersection(floors[level_id].polygon)
            pieces = [g for g in shapely.get_parts(part) if isinstance(g, Polygon) and g.area >= MIN_LANDING_M2]
            landings += [Landing(level_id, Polygon(g.exterior)) for g in pieces]
        if len({a.level for a in landings}) >= 2:
            out.append(Portal(c.id, c.category, tuple(landings)))
    return tuple(out)


def landing_guards(floor: Floor, landings: Sequence[Polygon], options: PlanOptions) -> list[tuple[float, float]]:
    """Posts whose robust views together cover every landing: landing after landing, what the
    posts chosen so far see taken off, greedily, largest gain first among the posts round it;
    NoPlanError when a landing cannot be covered from within `POST_REACH_M` of it."""
    if not landings:
        return []
    clearance = nominal_clearance_m(options.clearance_m, options.position_error_m)
    flyable = floor.polygon.buffer(-clearance)
    space = Space(floor.polygon, options.sensor_range_m, options.position_error_m)
    todo = shapely.union_all([a.buffer(0) for a in landings]).intersection(floor.polygon)
    views: dict[tuple[float, float], Polygon] = {}
    posts: list[tuple[float, float]] = []
    for landing in shapely.get_parts(todo):  # its own point first: it often sees it all
        for q in posts:
            landing = landing.difference(views[q])
        posts += _cover(floor, space, _candidates(flyable, landing), landing, views)
    return posts


def _cover(floor: Floor, space: Space, candidates, todo, views) -> list[tuple[float, float]]:
    """Posts among `candidates` whose views cover `todo`, greedily (`views`: remembered): each
    the first candidate that sees all that is left, else the first that sees the most."""
    posts: list[tuple[float, float]] = []
    nominal: dict[tuple[float, float], Polygon] = {}
    while todo.area > COVER_SLACK_M2:
        best, gain = _best_post(space, candidates, todo, views, nominal)
        if best is None or gain <= COVER_SLACK_M2:
            x, y = todo.representative_point().coords[0]
            raise NoPlanError(
                f"{floor.name}: no guard post sees the stair or lift landing near ({x:.1f}, {y:.1f}) "
                f"({todo.area:.2f} m2 unseen)"
            )
        posts.append(best)
        todo = todo.difference(views[best])
    return posts


def _best_post(space: Space, candidates, todo, views, nominal) -> tuple[tuple[float, float] | None, float]:
    """The first of `candidates` whose view holds all of `todo` (but a slack), else the first
    of those that see the most of it. A robust view lies in the nominal one, so nominal gains
    bound the robust ones: robust views (the costly part) are taken only where the bound allows."""

    def seen(q, of) -> float:
        if q not in of:
            of[q] = space.view(q) if of is views else space.nominal_view(q)
        return of[q].intersection(todo).area

    whole = todo.area - COVER_SLACK_M2
    bound = []
    for q in candidates:
        bound.append(seen(q, nominal) if space.position_error_m > 0 else math.inf)
        if bound[-1] + BOUND_SLACK_M2 >= whole and (g := seen(q, views)) >= whole:
            return q, g
    best, gain = first_best(bound, lambda i: seen(candidates[i], views), 0.0)
    return (None if best is None else candidates[best]), gain


def _candidates(flyable, todo) -> list[tuple[float, float]]:
    """Grid points `POST_SPACING_M` apart in the flyable space within `POST_REACH_M` of the landings,
    the landings' own representative points first."""
    region = flyable.intersection(todo.buffer(POST_REACH_M))
    firsts = []
    for g in shapely.get_parts(flyable.intersection(todo)):
        if not g.is_empty:
            p = g.representative_point()
            firsts.append((round(p.x, 3), round(p.y, 3)))
    if region.is_empty:
        return firsts
    xmin, ymin, xmax, ymax = region.bounds
    xs = np.arange(xmin + POST_SPACING_M / 2, xmax, POST_SPACING_M)
    ys = np.arange(ymin + POST_SPACING_M / 2, ymax, POST_SPACING_M)
    gx, gy = np.meshgrid(xs, ys)
    inside = shapely.contains_xy(region, gx, gy)
    grid = [(round(float(x), 3), round(float(y), 3)) for x, y in zip(gx[inside], gy[inside])]
    return list(dict.fromkeys(firsts + grid))


def _plan_level(job: LevelJob) -> tuple[str, Plan, list[tuple[float, float]]]:
    guards = landing_guards(job.floor, job.landings, job.options)  # its refusals name the level's floor
    try:
        return job.level, make_plan(job.floor, job.options).plan, guards
    except NoPlanError as exc:
        raise NoPlanError(f"{job.floor.name}: {exc}") from None


def plan_building(
    building: Building,
    options: PlanOptions,
    *,
    mapper: Callable = map,
    clock: Callable[[], float] = time.perf_counter,
) -> BuildingPlan:
    """Plan every level of `building` (a level left out would leave its stairs unheld), the
    levels as independent jobs on `mapper`; raises NoPlanError naming the building and the level
    when a level has none."""
    t0 = clock()
    chosen = building.levels
    floors = {lv.id: level_floor(building, lv).floor for lv in chosen}
    left_out = {}
    if options.leave_out_closed:  # before the portals: a landing behind a closed passage is left out too
        for lv in chosen:
            floors[lv.id], closed = without_closed_parts(floors[lv.id], options.clearance_m)
            left_out[lv.id] = [c.describe() for c in closed]
    portals = portals_of(building, floors)
    jobs: list[LevelJob] = []
    guards: dict[str, list[tuple[float, float]]] = {}
    for lv in chosen:
        mine = [a.footprint for p in portals for a in p.landings if a.level == lv.id]
        jobs.append(LevelJob(lv.id, floors[lv.id], tuple(mine), replace(options, start=None, team_starts=())))
    planned: dict[str, Plan] = {}
    for level_id, plan, posts in mapper(_plan_level, jobs):
        planned[level_id], guards[level_id] = plan, posts
    out_levels = []
    stats_levels = []
    for lv in chosen:
        drones = _renamed(planned[lv.id].drones, f"L{lv.ordinal}d", 0)
        team = len(drones)
        drones += [
            DronePlan(f"L{lv.ordinal}d{team + k + 1}", (Waypoint(x, y),)) for k, (x, y) in enumerate(guards[lv.id])
        ]
        length = sum(d.path_length_m for d in drones)
        level_plan = Plan(
            environment=floors[lv.id],
            drones=tuple(drones),
            origin=on_level(options.origin or building.origin, lv.elevation_m),
            clearance_m=options.clearance_m,
            sensor_range_m=options.sensor_range_m,
            position_error_m=options.position_error_m,
            speed_m_s=options.speed_m_s,
            altitude_m=options.altitude_m,  # above the level, where the drone takes off
            stats={
                **planned[lv.id].stats,
                "drones": len(drones),
                "searchers": team,
                "searchers_lower_bound": planned[lv.id].stats.get("drones_lower_bound", 1),
                "landing_guards": len(guards[lv.id]),
                "method": planned[lv.id].stats.get("method", "one drone"),
                "path_length_m": round(length, 3),
                "verified": None,
                **({"left_out": left_out[lv.id]} if left_out.get(lv.id) else {}),
            },
        )
        out_levels.append(LevelPlan(lv.id, lv.ordinal, lv.name, lv.elevation_m, level_plan))
        stats_levels.append(
            {
                "level": lv.id,
                "drones": len(drones),
                "landing_guards": len(guards[lv.id]),
                "searchers_lower_bound": level_plan.stats["searchers_lower_bound"],
            }
        )
    return BuildingPlan(
        building.name,
        tuple(out_levels),
        portals,
        options.origin or building.origin,
        {
            "drones": sum(len(lv.plan.drones) for lv in out_levels),
            "landing_guards": sum(len(g) for g in guards.values()),
            # each level is searched by its own drones and must be cleared: its lower bound holds
            "drones_lower_bound": sum(s["searchers_lower_bound"] for s in stats_levels),
            "levels": stats_levels,
            "planning_time_s": round(clock() - t0, 3),
            "verified": None,
        },
    )


def on_level(origin: GeoOrigin | None, elevation_m: float) -> GeoOrigin | None:
    """The building's anchor raised to the level: its drones take off there (homes AMSL)."""
    return None if origin is None else replace(origin, alt_m=origin.alt_m + elevation_m)


def _renamed(drones: Sequence[DronePlan], prefix: str, first: int) -> list[DronePlan]:
    """Drones renamed `prefix` + 1, 2, ... from `first` + 1 on, their waits following."""
    names = {d.id: f"{prefix}{first + k + 1}" for k, d in enumerate(drones)}
    return [
        replace(
            d,
            id=names[d.id],
            waypoints=tuple(
                replace(w, wait_for=tuple(WaitFor(names[c.drone], c.waypoint) for c in w.wait_for)) for w in d.waypoints
            ),
        )
        for d in drones
    ]


def summary_line(plan: BuildingPlan) -> str:
    """Drones per level and in all, with the lower bound, in one line."""
    per = ", ".join(
        f"level {lv.name}: {lv.plan.stats.get('drones')} ({lv.plan.stats.get('landing_guards')} at landings)"
        for lv in plan.levels
    )
    bound = plan.stats.get("drones_lower_bound")
    return f"{plan.drones} drones in all, lower bound {bound} ({per})"
