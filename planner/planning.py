"""From a floor to a `pursuit-plan/1` Plan, with the structures behind it for debugging."""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import shapely.errors

from planner.budget import Budget
from planner.cooperation.team_planning import TeamPlan, plan_team
from planner.endurance import fit_endurance
from planner.errors import EnduranceError, GeometryError, NoPlanError
from planner.floors.floorplan import Floor, reflex_vertices
from planner.floors.flyable import without_closed_parts
from planner.floors.geodesy import GeoOrigin
from planner.geometry.robust import nominal_clearance_m
from planner.plan_file import DronePlan, Endurance, Plan, Waypoint
from planner.single_drone import OneDronePlan, plan_single_drone, structures_json
from planner.starts import min_gap, separate_starts
from planner.verifier import verify_plan

if TYPE_CHECKING:
    from planner.composed.composition import Progress
    from planner.cooperation.deliberate import ProtocolDeliberation


@dataclass(frozen=True)
class PlanOptions:
    drones: int | None = 1  # None: the fewest the team planner reaches ("--drones auto")
    start: tuple[float, float] | None = None
    team_starts: tuple[tuple[float, float], ...] = ()  # the other drones' starts (`planner.starts`)
    clearance_m: float = 0.3
    speed_m_s: float = 1.0
    altitude_m: float = 1.5
    time_limit_s: float = 60.0
    origin: GeoOrigin | None = None
    sensor_range_m: float | None = None  # a drone sees within this of its centre (None: unlimited)
    position_error_m: float = 0.0  # a drone may be anywhere within this of its planned position (0: points)
    endurance: Endurance | None = None  # flights per battery (None: unlimited; `planner.endurance`)
    spares_at: tuple[float, float] | None = None  # where spares take off (None: the first drone's start)
    separation_m: float | None = None  # between airborne drones (None: with an endurance `min_gap`, else unchecked)
    # leave out, unsearched, what lies behind passages no drone passes (`without_closed_parts`)
    leave_out_closed: bool = False


@dataclass(frozen=True)
class PlanOutcome:
    plan: Plan
    route: OneDronePlan | TeamPlan  # each gives .critical_points and .flyable
    planning_time_s: float
    debug: dict = field(default_factory=dict)
    deliberation: tuple[dict, ...] = ()  # protocol log for deliberation.jsonl (team plans)
    summary: tuple[str, ...] = ()  # who did what, for deliberation.txt


def _geometry_errors(plan_fn):
    """A GEOS failure that the planner's own fallbacks (`visibility.overlay`) did not absorb
    becomes a one-line GeometryError rather than a traceback; a NoPlanError at a position
    error says so."""

    @functools.wraps(plan_fn)
    def planned(floor: Floor, *args, **kwargs):
        try:
            return plan_fn(floor, *args, **kwargs)
        except NoPlanError as exc:
            error_m = args[0].position_error_m if args else 0.0
            if error_m <= 0.0 or isinstance(exc, EnduranceError):
                raise
            raise NoPlanError(f"{exc}, for drones anywhere within {error_m:g} m of their points") from None
        except shapely.errors.GEOSException as exc:
            raise GeometryError(
                f"the geometry library failed while planning {floor.name or 'this floor'} ({exc}); "
                "please report it with the floor file"
            ) from None

    return planned


@_geometry_errors
def make_plan(
    floor: Floor,
    options: PlanOptions,
    *,
    clock: Callable[[], float] = time.perf_counter,
    mapper: Callable = map,
    progress: Progress | None = None,
) -> PlanOutcome:
    """Plan a search of `floor`; raises NoPlanError / PlanningTimeout (see planner.errors).
    `mapper` runs independent tasks (a worker pool's map); `progress(phase, done, total)` hears
    how far a long plan is. With `leave_out_closed` the floor planned (the plan's environment)
    is `floor` less what lies behind passages no drone passes, named in the stats' `left_out`."""
    if options.leave_out_closed:
        floor, closed = without_closed_parts(floor, options.clearance_m, start=options.start)
        if closed:
            outcome = make_plan(
                floor, replace(options, leave_out_closed=False), clock=clock, mapper=mapper, progress=progress
            )
            return replace(outcome, plan=outcome.plan.with_stats(left_out=[c.describe() for c in closed]))
    if options.drones != 1:
        return _team_plan(floor, options, clock=clock, mapper=mapper, progress=progress)
    t0 = clock()
    route = plan_single_drone(
        floor,
        clearance_m=nominal_clearance_m(options.clearance_m, options.position_error_m, bool(reflex_vertices(floor))),
        start=options.start,
        budget=Budget(clock, t0 + options.time_limit_s, options.time_limit_s),
        mapper=mapper,
        progress=progress,
        sensor_range_m=options.sensor_range_m,
        position_error_m=options.position_error_m,
    )
    elapsed = clock() - t0
    origin = options.origin or floor.origin
    plan = Plan(
        environment=floor,
        drones=(DronePlan("d1", tuple(Waypoint(x, y) for x, y in route.waypoints)),),
        origin=origin,
        clearance_m=options.clearance_m,
        sensor_range_m=options.sensor_range_m,
        position_error_m=options.position_error_m,
        speed_m_s=options.speed_m_s,
        altitude_m=options.altitude_m,
        stats={
            "drones": 1,
            "path_length_m": round(route.length_m, 3),
            "makespan_s": round(route.length_m / options.speed_m_s, 3),
            "planning_time_s": round(elapsed, 3),
            "verified": None,
        },
    )
    return _fitted(PlanOutcome(plan, route, elapsed, route.debug_info()), options, t0, clock)


def _fitted(
    outcome: PlanOutcome, options: PlanOptions, t0: float, clock: Callable[[], float] = time.perf_counter
) -> PlanOutcome:
    """`outcome` with its plan fitted to `options.endurance` (none: as it is, but for the
    separation asked), planning time counted from `t0`."""
    if options.endurance is None:
        if options.separation_m is None:
            return outcome
        return replace(outcome, plan=replace(outcome.plan, separation_m=options.separation_m))
    plan = fit_endurance(
        outcome.plan,
        options.endurance,
        outcome.route.flyable,
        pad=options.spares_at,
        separation_m=options.separation_m,
    )
    elapsed = clock() - t0
    return replace(outcome, plan=plan.with_stats(planning_time_s=round(elapsed, 3)), planning_time_s=elapsed)


def _team_plan(
    floor: Floor,
    options: PlanOptions,
    *,
    clock: Callable[[], float] = time.perf_counter,
    mapper: Callable = map,
    progress: Progress | None = None,
) -> PlanOutcome:
    """`options.drones` None (auto) or N > 1: the fewest drones the team planner reaches, at most N."""
    t0 = clock()
    log: list[dict] = []
    summary: list[str] = []

    def protocol(n: int) -> ProtocolDeliberation:
        from planner.cooperation.deliberate import ProtocolDeliberation  # with the team methods

        return ProtocolDeliberation(n, log, summary, log[-1]["t_s"] + 1.0 if log else 0.0)

    team = plan_team(
        floor,
        max_drones=options.drones,
        clearance_m=nominal_clearance_m(options.clearance_m, options.position_error_m, bool(reflex_vertices(floor))),
        start=options.start,
        budget=Budget(clock, t0 + options.time_limit_s, options.time_limit_s),
        deliberate=protocol,
        mapper=mapper,
        progress=progress,
        sensor_range_m=options.sensor_range_m,
        position_error_m=options.position_error_m,
        min_gap_m=min_gap(options.clearance_m),
    )
    summary.append(_team_summary(team))
    plan = Plan(
        environment=floor,
        drones=team.drones,
        origin=options.origin or floor.origin,
        clearance_m=options.clearance_m,
        sensor_range_m=options.sensor_range_m,
        position_error_m=options.position_error_m,
        speed_m_s=options.speed_m_s,
        altitude_m=options.altitude_m,
        stats={
            "drones": len(team.drones),
            "drones_lower_bound": team.lower_bound,
            "drones_above_lower_bound": len(team.drones) - team.lower_bound,
            "smaller_team": str(team.smaller_team),
            "drones_static_cover": team.upper_bound,
            **(
                {
                    "drones_range_lower_bound": team.range_bound.drones,
                    "range_bound_square_m": round(team.range_bound.side_m, 3),
                }
                if team.range_bound is not None
                else {}
            ),
            "method": team.method,
            "path_length_m": round(team.result.length_m, 3),
            "makespan_s": round(team.result.makespan_m / options.speed_m_s, 3),
            "verified": None,
        },
    )
    starts = ((options.start,) if options.start is not None else ()) + options.team_starts
    plan = separate_starts(
        plan,
        team.flyable,
        starts=starts if len(plan.drones) > 1 else (),
        min_gap_m=max(min_gap(options.clearance_m), options.separation_m or 0.0),
        judge=_judge,
    )
    elapsed = clock() - t0
    plan = plan.with_stats(planning_time_s=round(elapsed, 3))
    outcome = PlanOutcome(plan, team, elapsed, team_debug_info(team), deliberation=tuple(log), summary=tuple(summary))
    return _fitted(outcome, options, t0, clock)


make_team_plan = _geometry_errors(_team_plan)


def _judge(plan: Plan, full: bool) -> tuple[bool, float | None]:
    """Does `plan` clear (under the nominal timing, or `full`: every timing the verifier tries),
    and how close do its drones come over the nominal timing?"""
    report = verify_plan(plan) if full else verify_plan(plan, seeds=())
    return report.cleared, None if report.separation is None else report.separation.distance_m


def _team_summary(team: TeamPlan) -> str:
    tried = "; ".join(f"{a.drones} drone(s) by {a.method}: {a.outcome.value}" for a in team.attempts)
    return (
        f"result: {len(team.drones)} drone(s) by {team.method} (lower bound {team.lower_bound}, static-guard "
        f"cover {team.upper_bound}); tried {tried}; a smaller team: {team.smaller_team}"
    )


def team_debug_info(team: TeamPlan) -> dict:
    """CP, G_v, the static cover and each team size tried, as plain JSON."""
    fs = team.structures
    out = {
        **structures_json(fs.cps, fs.gv),
        "static_cover": [[round(x, 4), round(y, 4)] for x, y in team.cover],
        "attempts": [
            {
                "drones": a.drones,
                "method": a.method,
                "outcome": a.outcome.value,
                "time_s": round(a.time_s, 3),
                "detail": a.detail,
            }
            for a in team.attempts
        ],
    }
    out.update(team.result.debug_info())
    return out
