"""Checking plans and timed tracks against the worst-case evader."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from planner.floors.floorplan import Floor
from planner.plan_file import Plan
from planner.verifier.contamination import sweep
from planner.verifier.errors import VerifierInputError
from planner.verifier.raster import Raster, auto_cell_m, build_raster
from planner.verifier.refine import refined
from planner.verifier.report import TimingResult, VerificationReport, timing_result
from planner.verifier.robust_views import min_wall_distance_m
from planner.verifier.schedule import (
    Deadlock,
    event_times,
    find_deadlock,
    moving_drones,
    plan_tracks,
    timings,
)
from planner.verifier.separation import closest_approach
from planner.verifier.swaps import SwapCheck, check_swaps
from planner.verifier.tracks import Track, TrackSet
from planner.verifier.visibility import Walls, walls_of

DEFAULT_SEEDS = (0, 1, 2, 3, 4)
ONE_MOVER_NOTE = (
    "at most one drone moves, so every timing gives the same sequence of views: only the nominal timing is checked"
)


@dataclass(frozen=True, eq=False)
class Space:
    """What a check runs on: the floor's polygon (prepared), its raster and its walls."""

    polygon: Polygon
    raster: Raster
    walls: Walls


def verify_plan(
    plan: Plan,
    *,
    floor: Floor | None = None,
    seeds: Sequence[int] = DEFAULT_SEEDS,
    cell_m: float | None = None,
    position_error_m: float | None = None,
    mapper: Callable = map,
) -> VerificationReport:
    """Check `plan` (on `floor` instead of its own environment if given) under the nominal
    timing and one seeded timing per seed; with at most one moving drone every timing shows
    the same sequence of views, so only the nominal one is run. Each drone may be anywhere
    flyable within `position_error_m` of where the plan puts it (None: the plan's own
    `position_error_m`; see `robust_views`). Every relief must hold make-before-break
    (`swaps`), and the drones must keep the plan's `separation_m` over the nominal timing (a
    plan's promise, broken before anyone flies: not verified). `mapper` (a pool's map) computes
    the views of each timing's samples ahead, in parallel. A check that leaves only slivers is
    run again on finer cells (`refine`)."""

    def at(cell: float | None) -> VerificationReport:
        return _verify_plan(plan, floor, seeds, cell, position_error_m, mapper)

    return refined(at(cell_m), at)


def _verify_plan(
    plan: Plan,
    floor: Floor | None,
    seeds: Sequence[int],
    cell_m: float | None,
    position_error_m: float | None,
    mapper: Callable,
) -> VerificationReport:
    if not plan.speed_m_s > 0:
        raise VerifierInputError(f"plan speed_m_s must be positive, not {plan.speed_m_s}")
    error_m = plan.position_error_m if position_error_m is None else position_error_m
    if not (math.isfinite(error_m) and error_m >= 0):
        raise VerifierInputError(f"position error must be a finite number >= 0 m, not {error_m}")
    space = space_of(floor or plan.environment, cell_m)
    base = _setting(space, len(plan.drones), plan.sensor_range_m, error_m)
    problems = _plan_geometry_problems(plan, space.polygon)
    if not problems and error_m > 0:
        problems = _too_close_problems(plan, space, error_m)
    cycle = find_deadlock(plan)
    if cycle is not None:
        problems += (f"deadlock: {Deadlock(cycle)}",)
    if problems:
        return VerificationReport(cleared=False, timings=(), problems=problems, deadlock=cycle, **base)
    notes: tuple[str, ...] = ()
    chosen = timings(tuple(seeds))
    if moving_drones(plan) <= 1 and len(chosen) > 1:
        chosen = chosen[:1]
        notes = (ONE_MOVER_NOTE,)
    tracks = [plan_tracks(plan, t) for t in chosen]
    results = tuple(
        _check(space, tr, t.name, t.seed, plan.sensor_range_m, error_m, mapper) for t, tr in zip(chosen, tracks)
    )
    swaps = check_swaps(plan, [event_times(plan, t) for t in chosen] if plan.reliefs else [])
    report = VerificationReport(
        cleared=all(r.cleared for r in results) and all(s.held for s in swaps),
        timings=results,
        notes=notes,
        separation=closest_approach(tracks[0]),
        swaps=swaps,
        separation_m=plan.separation_m,
        **base,
    )
    return replace(report, cleared=report.cleared and report.separated)


def verify_tracks(
    floor: Floor,
    tracks: Sequence[Track],
    *,
    cell_m: float | None = None,
    sensor_range_m: float | None = None,
    swaps: Sequence[SwapCheck] = (),
    separation_m: float | None = None,
) -> VerificationReport:
    """Check timed trajectories (e.g. flown ones) on `floor`: one timing, named "tracks",
    on the positions themselves (no position error); every swap flown must have held. Drones
    closer than `separation_m` are reported, not failed: what was flown is past, and whether it
    cleared the floor does not depend on it. A check that leaves only slivers is run again on
    finer cells (`refine`)."""

    def at(cell: float | None) -> VerificationReport:
        return _verify_tracks(floor, tracks, cell, sensor_range_m, swaps, separation_m)

    return refined(at(cell_m), at)


def verify_track_set(flown: TrackSet, *, floor: Floor | None = None, cell_m: float | None = None) -> VerificationReport:
    """`verify_tracks` of a tracks file or a run's journal (`read_checkable`): its floor (or
    `floor`), range, flown swaps and separation."""
    return verify_tracks(
        floor or flown.environment,
        flown.tracks,
        cell_m=cell_m,
        sensor_range_m=flown.sensor_range_m,
        swaps=flown.swaps,
        separation_m=flown.separation_m,
    )


def _verify_tracks(
    floor: Floor,
    tracks: Sequence[Track],
    cell_m: float | None,
    sensor_range_m: float | None,
    swaps: Sequence[SwapCheck],
    separation_m: float | None,
) -> VerificationReport:
    tracks = tuple(tracks)
    if not tracks:
        raise VerifierInputError("no tracks to verify")
    space = space_of(floor, cell_m)
    base = _setting(space, len(tracks), sensor_range_m)
    problems = tuple(p for t in tracks for p in _path_problems(t.drone, "track point", t.xy, space.polygon))
    if problems:
        return VerificationReport(cleared=False, timings=(), problems=problems, **base)
    result = _check(space, tracks, "tracks", None, sensor_range_m)
    return VerificationReport(
        cleared=result.cleared and all(s.held for s in swaps),
        timings=(result,),
        separation=closest_approach(tracks),
        swaps=tuple(swaps),
        separation_m=separation_m,
        **base,
    )


def _setting(space: Space, drones: int, sensor_range_m: float | None, position_error_m: float = 0.0) -> dict:
    """The report fields describing what was checked."""
    return {
        "cell_m": space.raster.cell_m,
        "cells": space.raster.n,
        "free_area_m2": space.polygon.area,
        "drones": drones,
        "sensor_range_m": sensor_range_m,
        "position_error_m": position_error_m,
    }


def _check(
    space: Space,
    tracks: tuple[Track, ...],
    name: str,
    seed: int | None,
    sensor_range_m: float | None,
    error_m: float = 0.0,
    mapper: Callable = map,
) -> TimingResult:
    outcome = sweep(
        space.raster,
        space.walls,
        tracks,
        step_m=space.raster.cell_m,
        sensor_range_m=sensor_range_m,
        error_m=error_m,
        mapper=mapper,
    )
    return timing_result(name, seed, outcome, space.raster)


def space_of(floor: Floor, cell_m: float | None) -> Space:
    """The space `verify_plan` and `verify_tracks` check `floor` on (`cell_m` None: from its area)."""
    polygon = Polygon(floor.outer, floor.holes)  # our own copy, prepared below
    if not polygon.is_valid or polygon.area <= 0:
        raise VerifierInputError(f"floor {floor.name}: not a valid polygon ({explain_validity(polygon)})")
    if cell_m is not None and not cell_m > 0:
        raise VerifierInputError(f"cell size must be positive, not {cell_m}")
    shapely.prepare(polygon)
    raster = build_raster(polygon, cell_m or auto_cell_m(polygon))
    if raster.n == 0:
        raise VerifierInputError(f"floor {floor.name}: no cell of {raster.cell_m} m fits; use a smaller cell")
    return Space(polygon, raster, walls_of(polygon))


def _plan_geometry_problems(plan: Plan, polygon: Polygon) -> tuple[str, ...]:
    return tuple(
        p
        for d in plan.drones
        for p in _path_problems(d.id, "waypoint", tuple((w.x, w.y) for w in d.waypoints), polygon)
    )


def _path_problems(drone: str, what: str, points: tuple[tuple[float, float], ...], polygon: Polygon) -> list[str]:
    """Points outside the free space's interior, segments leaving it (first few only)."""
    pts = np.asarray(points, dtype=float)
    out = [
        f"{drone}: {what} {k} ({pts[k, 0]:.2f}, {pts[k, 1]:.2f}) is not inside the free space"
        for k in np.flatnonzero(~shapely.contains_xy(polygon, pts[:, 0], pts[:, 1]))
    ]
    if len(pts) > 1:
        segs = shapely.linestrings(np.stack((pts[:-1], pts[1:]), axis=1))
        out += [
            f"{drone}: segment {what} {k} -> {k + 1} leaves the free space"
            for k in np.flatnonzero(~shapely.covers(polygon, segs))
        ]
    return out[:5]


def _too_close_problems(plan: Plan, space: Space, error_m: float) -> tuple[str, ...]:
    """Waypoints and legs nearer a wall than the robust views allow (`robust_views`: the
    polygon holding a drone's positions is sound there only with d^2 - 2 d delta >= M^2 -
    (c - step)^2), first few per drone."""
    clearance_m = max(0.0, plan.clearance_m - space.raster.cell_m)
    least = min_wall_distance_m(error_m, clearance_m)
    boundary = space.polygon.boundary
    why = (
        f"less than the {least:.3f} m a position error of {error_m:g} m needs at a clearance of {plan.clearance_m:g} m"
    )
    out: list[str] = []
    for d in plan.drones:
        pts = np.array([(w.x, w.y) for w in d.waypoints], dtype=float)
        mine: list[str] = []
        dist = shapely.distance(shapely.points(pts), boundary)
        mine += [
            f"{d.id}: waypoint {k} ({pts[k, 0]:.2f}, {pts[k, 1]:.2f}) is {dist[k]:.3f} m from a wall, {why}"
            for k in np.flatnonzero(dist < least)
        ]
        if len(pts) > 1:
            legs = shapely.linestrings(np.stack((pts[:-1], pts[1:]), axis=1))
            leg_dist = shapely.distance(legs, boundary)
            for k in np.flatnonzero((leg_dist < least) & (dist[:-1] >= least) & (dist[1:] >= least)):
                x, y = shapely.get_coordinates(shapely.shortest_line(legs[k], boundary))[0]
                mine.append(
                    f"{d.id}: leg {k} -> {k + 1} passes {leg_dist[k]:.3f} m from a wall at ({x:.2f}, {y:.2f}), {why}"
                )
        out += mine[:5]
    return tuple(out)
