"""`fleet plan FLOOR -o OUTDIR`: plan a guaranteed search, verify it, write plan.json and plan.png."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fleet.commands.arguments import (
    add_endurance,
    add_output,
    add_position_error,
    add_sensor_range,
    add_worker_arguments,
    endurance_option,
    note_floor_units,
    number,
    origin_option,
    position_error,
    xy_option,
)
from fleet.commands.venue_options import add_venue_arguments, chosen_level_floor, opened_building
from fleet.errors import FleetInputError
from fleet.progress import ProgressBars
from fleet.workers import Workers
from missions.dwell import DWELL_S
from missions.outdir import Outdir
from planner.cooperation.team_planning import TeamPlan
from planner.errors import NoPlanError, PlannerError
from planner.floors.building import level_floor
from planner.floors.floorplan import SIMPLIFY_M, load_floor
from planner.floors.flyable import CLEARANCE_M, flyable_space
from planner.floors.venues import is_venue, read_building
from planner.plan_file import write_plan
from planner.planning import PlanOptions, make_plan
from planner.verifier import format_report, verify_plan


class PlanVerificationFailed(PlannerError):
    """Our own plan failed the independent check: a planner bug."""

    exit_code = 4


def _drones(text: str) -> int | None:
    if text == "auto":  # cooperation: the fewest drones the team planner reaches
        return None
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of drones, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"need at least one drone, got {n}")
    return n


DESCRIPTION = (
    "Plan how drones fly so that an evader hiding anywhere, arbitrarily fast and knowing the "
    "plan, is necessarily seen. Writes OUTDIR/plan.json (pursuit-plan/1), OUTDIR/plan.png and "
    "OUTDIR/planner_debug.json (critical points, visibility graph G_v, surveillance-graph search G_s, "
    "or the composed route; a team's attempts); "
    "with an origin also the missions. Exit 0 planned and verified, 1 no plan with these drones, "
    "2 bad input, 3 time limit, 4 the plan failed its own verification (a bug)."
)


def arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "floor", metavar="FLOOR", help="floor plan (local JSON metres, GeoJSON, WKT), or a building (IMDF, OSM XML)"
    )
    add_output(p, required=True, help="output folder")
    add_venue_arguments(p, level=True)
    p.add_argument(
        "--drones",
        type=_drones,
        default=None,
        metavar="N|auto",
        help="at most N drones, or auto (default): the fewest the team planner reaches",
    )
    p.add_argument(
        "--start",
        type=xy_option,
        action="append",
        default=[],
        metavar="X,Y",
        help="where the first drone starts (default: the start giving the shortest plan); the others "
        "start near it, 2 x clearance + 0.5 m apart, or give --start once per drone",
    )
    p.add_argument(
        "--origin",
        metavar="LAT,LON[,ALT]",
        help="WGS84 origin of the local frame; also writes missions, each drone holding after its last "
        "waypoint (as fleet missions --end hold, its default)",
    )
    p.add_argument(
        "--clearance",
        type=number("radius in metres"),
        default=CLEARANCE_M,
        metavar="M",
        help=f"drone radius; doors narrower than twice this close (default {CLEARANCE_M})",
    )
    p.add_argument(
        "--speed", type=number("speed in m/s"), default=1.0, metavar="M_S", help="cruise speed (default 1.0)"
    )
    p.add_argument(
        "--alt", type=number("altitude in metres"), default=1.5, metavar="M", help="flight altitude (default 1.5)"
    )
    p.add_argument(
        "--simplify",
        type=number("tolerance in metres", positive=False),
        default=SIMPLIFY_M,
        metavar="M",
        help=f"wall simplification tolerance (default {SIMPLIFY_M})",
    )
    p.add_argument(
        "--time-limit",
        type=number("number of seconds"),
        default=60.0,
        metavar="S",
        help="planning time limit (default 60)",
    )
    add_sensor_range(p)
    add_position_error(p)
    add_endurance(p)
    p.add_argument(
        "--firmware",
        choices=("ardupilot", "px4"),
        default="ardupilot",
        help="mission flavour, with an origin (default ardupilot; px4 has no home item)",
    )
    p.add_argument(
        "--dwell",
        type=number("time in seconds", positive=False),
        default=DWELL_S,
        metavar="S",
        help=f"missions: hold time at each waypoint after the first, so the drone settles on it (default {DWELL_S:g})",
    )
    p.add_argument("--no-verify", action="store_true", help="skip the independent verification")
    p.add_argument(
        "--leave-out-closed",
        action="store_true",
        help="leave out, unsearched, what lies behind passages no drone passes (narrower than twice the "
        "clearance): the plan clears the rest only while nobody passes them (hold or shut them); the parts "
        "are named on the terminal and in the plan's stats (left_out)",
    )
    add_worker_arguments(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars on the terminal")


def _count(drones: int) -> str:
    return f"{drones} drone{'s' if drones != 1 else ''}"


def _options(args: argparse.Namespace, origin, position_error_m: float, start=None) -> PlanOptions:
    return PlanOptions(
        drones=args.drones,
        start=start,
        team_starts=tuple(args.start[1:]) if args.start else (),
        clearance_m=args.clearance,
        speed_m_s=args.speed,
        altitude_m=args.alt,
        time_limit_s=args.time_limit,
        origin=origin,
        sensor_range_m=args.sensor_range,
        position_error_m=position_error_m,
        endurance=endurance_option(args),
        spares_at=args.spares_at,
        separation_m=args.separation,
        leave_out_closed=args.leave_out_closed,
    )


def _plan_building(args: argparse.Namespace, building, origin, position_error_m: float) -> int:
    """Every level of a building (no --level given): `plan_building.run_building`."""
    if args.start:
        raise FleetInputError("--start names a point on one level: give --level with it")
    if args.endurance is not None:
        raise FleetInputError(
            "--endurance: a whole building's plan is not fitted to an endurance yet (its landing guards hold "
            "to the end); give --level to plan one level with it"
        )
    from fleet.commands.plan_building import run_building

    with Workers(args.workers, args.scheduler) as pool:
        try:
            return run_building(args, building, _options(args, origin, position_error_m), pool.map)
        except NoPlanError as exc:
            spaces = [flyable_space(level_floor(building, lv).floor, args.clearance) for lv in building.levels]
            raise _with_closed_hint(exc, args, spaces) from None


def _with_closed_hint(exc: NoPlanError, args: argparse.Namespace, spaces) -> NoPlanError:
    """`exc`, naming --leave-out-closed when some floor has parts behind passages no drone passes."""
    if args.leave_out_closed or not any(c.components for s in spaces for c in s.closures):
        return exc
    return NoPlanError(f"{exc} (parts lie behind passages no drone passes: --leave-out-closed plans the rest)")


def run(args: argparse.Namespace) -> int:
    position_error_m = position_error(args.position_error)  # a bad M is refused first, in one line
    endurance_option(args)  # and so is a bad --reserve
    origin = origin_option(args.origin)
    if is_venue(args.floor):
        building, made = opened_building(args, read_building(args.floor, origin=origin, simplify_m=args.simplify))
        if args.level is None and len(building.levels) > 1:
            return _plan_building(args, building, origin, position_error_m)
        floor = chosen_level_floor(args, building, made, simplify_m=args.simplify)
    else:
        floor = load_floor(args.floor, origin=origin, simplify_m=args.simplify)
        note_floor_units(args.floor)
    out = Path(args.out)
    start = args.start[0] if args.start else None
    space = flyable_space(floor, args.clearance, start=start)
    for closure in space.closures:
        left = args.leave_out_closed and closure.components
        print(f"note: {'left out, not searched: ' if left else ''}{closure.describe()}", file=sys.stderr)
    options = _options(args, origin, position_error_m, start)
    bars = ProgressBars(enabled=not args.quiet)
    with Workers(args.workers, args.scheduler) as pool:
        try:
            outcome = make_plan(floor, options, mapper=pool.map, progress=bars)
        except NoPlanError as exc:
            raise _with_closed_hint(exc, args, [space]) from None
        finally:
            bars.close()
        plan = outcome.plan
        if not args.no_verify:
            report = verify_plan(plan, mapper=pool.map)
            plan = plan.with_stats(verified=report.cleared)
    out.mkdir(parents=True, exist_ok=True)
    files = Outdir(out)
    write_plan(plan, files.plan)
    files.debug.write_text(json.dumps(outcome.debug, indent=1) + "\n")
    from planner.render import render_plan  # Pillow: only when a picture is drawn

    team = outcome.route if isinstance(outcome.route, TeamPlan) else None

    render_plan(
        plan,
        files.picture,
        critical_points=[p.xy for p in outcome.route.critical_points],
        flyable=outcome.route.flyable,
        cuts=team.cut_views() if team else (),
        parts=team.parts if team else (),
        title=f"{floor.name}: {_count(len(plan.drones))}, {plan.stats['path_length_m']:.1f} m"
        + ("" if plan.sensor_range_m is None else f", sensor range {plan.sensor_range_m:g} m"),
    )
    written = [files.plan, files.picture, files.debug]
    if outcome.deliberation:  # cooperation: the protocol log and who did what
        from planner.cooperation.deliberate import write_deliberation

        written += write_deliberation(list(outcome.deliberation), list(outcome.summary), out)
    if plan.origin is not None:
        from missions.export import write_missions

        written += write_missions(plan, out, firmware=args.firmware, dwell_s=args.dwell)
    s = plan.stats
    bounds = (
        f" (lower bound {s['drones_lower_bound']}"
        + (f", range bound {s['drones_range_lower_bound']}" if s.get("drones_range_lower_bound") else "")
        + f", static cover {s['drones_static_cover']}; "
        f"a smaller team: {team.smaller_team.verdict})"
        if team is not None
        else ""
    )
    sensing = "" if plan.sensor_range_m is None else f", sensor range {plan.sensor_range_m:g} m"
    sensing += f", position error {plan.position_error_m:g} m"
    if plan.endurance is not None:
        sensing += (
            f", endurance {plan.endurance.endurance_s:g} s (reserve {plan.endurance.reserve_s:g} s): "
            f"{s['spares']} spare(s), longest flight {s['longest_flight_s']:.1f} s"
        )
    print(
        f"planned {floor.name}{sensing}: {_count(s['drones'])}{bounds}, path {s['path_length_m']:.2f} m, "
        f"makespan {s['makespan_s']:.1f} s, planning {s['planning_time_s']:.2f} s, "
        f"{len(outcome.route.critical_points)} critical points, verified {s['verified']}"
    )
    for r in plan.reliefs:
        at = plan.drone(r.relieved).waypoints[r.waypoint]
        print(
            f"relief: {r.relief} relieves {r.relieved} ({r.kind.value}) at ({at.x:.2f}, {at.y:.2f}), taking off at "
            f"{r.takeoff_s:.1f} s, arriving at {r.handover_s:.1f} s"
        )
    for path in written:
        print(f"wrote {path}")
    if not args.no_verify and not report.cleared:
        for line in format_report(report, str(files.plan)):
            print(line, file=sys.stderr)
        raise PlanVerificationFailed("BUG: the plan failed its own verification (kept in OUTDIR for a report)")
    return 0
