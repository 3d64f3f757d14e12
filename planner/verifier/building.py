"""Checking a building plan worst-case over the whole building: contamination flows between
levels through every portal (stairs, lifts), as `planner.levels` models them.

The levels are checked as one space. Each level's free space is laid out beside the others
(`LEVEL_GAP_M` apart, left to right), and the levels are joined into one polygon by channels
`CHANNEL_M` wide that hold no cell and let no sight through: each runs up from a level's top
edge, across above the levels and down into the next, along grid lines between cell centres
(a straight sight line cannot pass through a bend of a channel that narrow), so no cell of one
level is linked to or seen from another; a drone's view is cast against its own level's walls
alone (they hold it in, and every cell of its level lies inside them: the same view, found
faster). The portals join the landing cells of each connector
on every level through pass-through cells (`portals`). A drone of a level is checked on that
level's part of the space; every level's plan starts at t = 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.affinity import translate
from shapely.geometry import LineString, Polygon

from planner.building_plan import BuildingPlan
from planner.verifier.checker import DEFAULT_SEEDS, Space, _plan_geometry_problems, _too_close_problems
from planner.verifier.contamination import sweep
from planner.verifier.errors import VerifierInputError
from planner.verifier.portals import with_portals
from planner.verifier.raster import GRID_SHIFT_X, GRID_SHIFT_Y, MAX_CELL_M, MIN_CELL_M, TARGET_CELLS, build_raster
from planner.verifier.report import ContaminatedRegion, TimingResult, VerificationReport, timing_result
from planner.verifier.schedule import Deadlock, find_deadlock, moving_drones, plan_tracks, timings
from planner.verifier.tracks import Track
from planner.verifier.visibility import Walls, walls_of

LEVEL_GAP_M = 5.0
CHANNEL_M = 0.002
MAX_BUILDING_CELLS = 8_000_000  # grid cells over the laid-out building's bounding box


@dataclass(frozen=True)
class Layout:
    """Where each level lies in the checked space: level id -> (dx, dy) added to its points,
    and the x range it takes there."""

    shift: dict[str, tuple[float, float]]
    x_range: dict[str, tuple[float, float]]

    def level_at(self, x: float) -> str:
        return next(lv for lv, (a, b) in self.x_range.items() if a - LEVEL_GAP_M / 2 <= x <= b + LEVEL_GAP_M / 2)


@dataclass(frozen=True, eq=False)
class BuildingSpace:
    space: Space
    layout: Layout
    portals: np.ndarray  # mask over cells (n + 1): the pass-through cells
    landing_cells: int
    level_walls: dict[str, Walls]  # each level's own walls, laid out: a drone there sees past no others


@dataclass(frozen=True)
class BuildingReport:
    """The check of a building plan: `report` as for one floor (its regions in their level's
    coordinates), the level of each listed region per timing, and the most contaminated area
    left on each level over the timings."""

    report: VerificationReport
    region_levels: tuple[tuple[str, ...], ...]
    level_area_m2: tuple[tuple[str, float], ...]
    portals: int
    landing_cells: int

    @property
    def cleared(self) -> bool:
        return self.report.cleared


def building_space(plan: BuildingPlan, cell_m: float | None = None) -> BuildingSpace:
    """The space a building plan is checked on (`cell_m` None: from the building's area)."""
    polys = {}
    for lv in plan.levels:
        p = Polygon(lv.plan.environment.outer, lv.plan.environment.holes)
        if not p.is_valid or p.area <= 0:
            raise VerifierInputError(f"level {lv.id}: its floor is not a valid polygon")
        polys[lv.id] = p
    shift, x_range, laid = {}, {}, {}
    x = 0.0
    for lv_id, p in polys.items():
        xmin, ymin, xmax, _ = p.bounds
        shift[lv_id] = (x - xmin, -ymin)
        laid[lv_id] = translate(p, x - xmin, -ymin)
        x_range[lv_id] = (x, x + xmax - xmin)
        x += xmax - xmin + LEVEL_GAP_M
    top = max(q.bounds[3] for q in laid.values())
    area = sum(q.area for q in laid.values())
    width = x - LEVEL_GAP_M
    size = cell_m or _auto_cell_m(area, width, top + 2.0)
    if not size > 0:
        raise VerifierInputError(f"cell size must be positive, not {size}")
    x0, y0 = -GRID_SHIFT_X * size, -GRID_SHIFT_Y * size  # build_raster's grid origin (bounds start at 0, 0)
    channel_y = y0 + math.ceil((top + 1.0 - y0) / size) * size
    joined = shapely.union_all(
        [*laid.values(), *(_channel(a, b, x0, size, channel_y) for a, b in zip(laid.values(), list(laid.values())[1:]))]
    )
    if not isinstance(joined, Polygon) or not joined.is_valid:
        raise VerifierInputError("the levels could not be joined into one space to check")
    shapely.prepare(joined)
    raster = build_raster(joined, size)
    groups, landing_cells = [], 0
    for portal in plan.portals:
        cells = []
        for landing in portal.landings:
            dx, dy = shift[landing.level]
            foot = translate(landing.footprint, dx, dy).intersection(laid[landing.level])
            if not foot.is_empty:
                cells.append(np.flatnonzero(shapely.contains_xy(foot, raster.x, raster.y)).astype(np.int64))
        group = np.concatenate(cells) if cells else np.zeros(0, dtype=np.int64)
        landing_cells += len(group)
        groups.append(group)
    raster, mask = with_portals(raster, groups)
    level_walls = {lv: walls_of(p) for lv, p in laid.items()}
    return BuildingSpace(
        Space(joined, raster, walls_of(joined)), Layout(shift, x_range), mask, landing_cells, level_walls
    )


def _auto_cell_m(area_m2: float, width_m: float, height_m: float) -> float:
    """As `raster.auto_cell_m`, over the laid-out building."""
    size = min(MAX_CELL_M, max(MIN_CELL_M, math.sqrt(area_m2 / TARGET_CELLS)))
    size = max(size, 1.01 * math.sqrt(width_m * height_m / MAX_BUILDING_CELLS))
    return math.ceil(size * 1000) / 1000


def _channel(a: Polygon, b: Polygon, x0: float, cell_m: float, y: float) -> Polygon:
    """A channel from `a`'s top edge up to `y`, across and down into `b`, on grid lines."""
    start, end = _mouth(a, x0, cell_m), _mouth(b, x0, cell_m)
    line = LineString([start, (start[0], y), (end[0], y), end])
    return line.buffer(CHANNEL_M / 2, cap_style="flat", join_style="mitre")


def _mouth(p: Polygon, x0: float, cell_m: float) -> tuple[float, float]:
    """A point just inside `p` below its boundary, on a grid line between cell centres, with
    nothing of `p` above it."""
    xmin, _, xmax, ymax = p.bounds
    for k in range(math.ceil((xmin - x0) / cell_m), math.floor((xmax - x0) / cell_m) + 1):
        gx = x0 + k * cell_m
        cut = p.intersection(LineString([(gx, -1.0), (gx, ymax + 1.0)]))
        if cut.is_empty:
            continue
        y_top = max(c[1] for c in shapely.get_coordinates(cut))
        inside = (gx, y_top - min(cell_m / 4, 0.01))
        if p.contains(shapely.Point(inside)):
            return inside
    raise VerifierInputError("a level is narrower than one cell: it cannot be checked")


def verify_building(
    plan: BuildingPlan,
    *,
    seeds: Sequence[int] = DEFAULT_SEEDS,
    cell_m: float | None = None,
    mapper: Callable = map,
) -> BuildingReport:
    """Check every level's plan at once, the portals joining the levels: under the nominal
    timing and one seeded timing per seed (each level's plan timed as `verify_plan` times it)."""
    if not plan.levels:
        raise VerifierInputError("the building plan has no level")
    bs = building_space(plan, cell_m)
    error_m = max(lv.plan.position_error_m for lv in plan.levels)
    ranges = {lv.plan.sensor_range_m for lv in plan.levels}
    if len(ranges) > 1:
        raise VerifierInputError("the levels' plans have different sensor ranges")
    sensor_range_m = ranges.pop()
    problems: list[str] = []
    for lv in plan.levels:
        moved = _shifted(lv.plan, bs.layout.shift[lv.id])
        problems += [f"level {lv.id}: {p}" for p in _plan_geometry_problems(moved, bs.space.polygon)]
        if error_m > 0:
            problems += [f"level {lv.id}: {p}" for p in _too_close_problems(moved, bs.space, error_m)]
        cycle = find_deadlock(lv.plan)
        if cycle is not None:
            problems.append(f"level {lv.id}: deadlock: {Deadlock(cycle)}")
    drones = plan.drones
    base: dict = {
        "cell_m": bs.space.raster.cell_m,
        "cells": bs.space.raster.n - int(bs.portals.sum()),
        "free_area_m2": sum(Polygon(lv.plan.environment.outer, lv.plan.environment.holes).area for lv in plan.levels),
        "drones": drones,
        "sensor_range_m": sensor_range_m,
        "position_error_m": error_m,
    }
    if problems:
        report = VerificationReport(cleared=False, timings=(), problems=tuple(problems), **base)
        return BuildingReport(report, (), (), len(plan.portals), bs.landing_cells)
    chosen = timings(tuple(seeds))
    notes: tuple[str, ...] = ()
    if sum(moving_drones(lv.plan) for lv in plan.levels) <= 1 and len(chosen) > 1:
        chosen, notes = chosen[:1], ("at most one drone moves: only the nominal timing is checked",)
    runs = []
    for t in chosen:
        pairs = [(lv.id, tr) for lv in plan.levels for tr in plan_tracks(lv.plan, t)]
        tracks = tuple(_shifted_track(tr, bs.layout.shift[lv]) for lv, tr in pairs)
        runs.append((t.name, t.seed, tracks, [bs.level_walls[lv] for lv, _ in pairs]))
    return _judged(plan, bs, runs, sensor_range_m, error_m, notes, base, mapper)


def verify_building_tracks(
    plan: BuildingPlan, flown: Mapping[str, Sequence[Track]], *, cell_m: float | None = None
) -> BuildingReport:
    """Check what was flown on each level (level id -> its tracks, from that level's search
    start; e.g. each level's `fleet run` journal) in the building plan's space, the portals
    joining the levels: one timing, "tracks", on the positions themselves."""
    unknown = set(flown) - {lv.id for lv in plan.levels}
    if unknown:
        raise VerifierInputError(f"tracks for levels the building plan has not: {', '.join(sorted(unknown))}")
    bs = building_space(plan, cell_m)
    ranges = {lv.plan.sensor_range_m for lv in plan.levels}
    sensor_range_m = ranges.pop() if len(ranges) == 1 else None
    pairs = [(lv, tr) for lv, trs in flown.items() for tr in trs]
    tracks = tuple(_shifted_track(tr, bs.layout.shift[lv]) for lv, tr in pairs)
    base: dict = {
        "cell_m": bs.space.raster.cell_m,
        "cells": bs.space.raster.n - int(bs.portals.sum()),
        "free_area_m2": sum(Polygon(lv.plan.environment.outer, lv.plan.environment.holes).area for lv in plan.levels),
        "drones": len(tracks),
        "sensor_range_m": sensor_range_m,
        "position_error_m": 0.0,
    }
    missing = [lv.id for lv in plan.levels if lv.id not in flown]
    notes = (f"no tracks of level(s) {', '.join(missing)}: nobody watches there",) if missing else ()
    runs = [("tracks", None, tracks, [bs.level_walls[lv] for lv, _ in pairs])]
    return _judged(plan, bs, runs, sensor_range_m, 0.0, notes, base, map)


def _judged(plan, bs, runs, sensor_range_m, error_m, notes, base, mapper) -> BuildingReport:
    """Each run (name, seed, tracks in the laid-out space, each track's level walls) followed
    through the building."""
    results, region_levels, worst = [], [], {lv.id: 0.0 for lv in plan.levels}
    for name, seed, tracks, walls in runs:
        outcome = sweep(
            bs.space.raster,
            walls,
            tracks,
            step_m=bs.space.raster.cell_m,
            sensor_range_m=sensor_range_m,
            error_m=error_m,
            mapper=mapper,
            portals=bs.portals,
        )
        result = timing_result(name, seed, outcome, bs.space.raster)
        xs = bs.space.raster.x[np.flatnonzero(outcome.contaminated[:-1])]
        for lv_id, (a, b) in bs.layout.x_range.items():
            worst[lv_id] = max(worst[lv_id], float(((xs >= a) & (xs <= b)).sum()) * bs.space.raster.cell_area_m2)
        local, levels = _local_regions(result, bs.layout)
        results.append(local)
        region_levels.append(levels)
    report = VerificationReport(cleared=all(r.cleared for r in results), timings=tuple(results), notes=notes, **base)
    return BuildingReport(report, tuple(region_levels), tuple(worst.items()), len(plan.portals), bs.landing_cells)


def _shifted(plan, d: tuple[float, float]):
    dx, dy = d
    drones = tuple(
        replace(dp, waypoints=tuple(replace(w, x=w.x + dx, y=w.y + dy) for w in dp.waypoints)) for dp in plan.drones
    )
    return replace(plan, drones=drones)


def _shifted_track(track: Track, d: tuple[float, float]) -> Track:
    dx, dy = d
    return replace(track, xy=tuple((x + dx, y + dy) for x, y in track.xy))  # its take-off and landing kept


def _local_regions(result: TimingResult, layout: Layout) -> tuple[TimingResult, tuple[str, ...]]:
    """The result with its regions in their level's own coordinates, and those levels."""
    levels, regions = [], []
    for r in result.regions:
        lv = layout.level_at(r.point[0])
        dx, dy = layout.shift[lv]
        x0, y0, x1, y1 = r.bbox
        regions.append(
            ContaminatedRegion(
                r.area_m2,
                (round(r.point[0] - dx, 3), round(r.point[1] - dy, 3)),
                (round(x0 - dx, 3), round(y0 - dy, 3), round(x1 - dx, 3), round(y1 - dy, 3)),
            )
        )
        levels.append(lv)
    return replace(result, regions=tuple(regions)), tuple(levels)


def format_building_report(br: BuildingReport, source: str) -> list[str]:
    """Human-readable lines, as `format_report`, with each region's level."""
    r = br.report
    rng = "unlimited" if r.sensor_range_m is None else f"{r.sensor_range_m:g} m"
    lines = [
        f"{source}: {len(br.level_area_m2)} levels, {br.portals} portal(s) ({br.landing_cells} landing cells), "
        f"{r.free_area_m2:.1f} m2 free space, {r.cells} cells of {r.cell_m:g} m, {r.drones} drone(s), "
        f"sensor range {rng}, position error {r.position_error_m:g} m"
    ]
    lines += [f"  note: {n}" for n in r.notes]
    lines += [f"  problem: {p}" for p in r.problems]
    for t, levels in zip(r.timings, br.region_levels):
        head = f"  {t.name:<9}"
        if t.cleared:
            lines.append(f"{head} cleared at t = {t.cleared_at_s:.2f} s ({t.samples} samples)")
            continue
        lines.append(
            f"{head} NOT cleared: {t.contaminated_area_m2:.2f} m2 in {t.region_count} region(s) "
            f"still contaminated at the end (t = {t.end_s:.2f} s)"
        )
        for reg, lv in zip(t.regions, levels):
            lines.append(f"      level {lv}: {reg.area_m2:.2f} m2 around ({reg.point[0]:.2f}, {reg.point[1]:.2f})")
    if r.cleared:
        lines.append(f"VERIFIED: every timing ({len(r.timings)}) clears every level, through the portals")
    else:
        failed = sum(not t.cleared for t in r.timings)
        why = f"{failed} of {len(r.timings)} timings leave contamination" if r.timings else "see problems"
        lines.append(f"NOT VERIFIED: {why}")
    return lines
