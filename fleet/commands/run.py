"""`fleet run OUTDIR --vehicle d1=tcp:127.0.0.1:5760 ...`: fly a planned search live."""

from __future__ import annotations

import argparse
import queue
import re
import sys
import threading
from pathlib import Path

from fleet.commands.arguments import (
    add_endurance,
    add_outdir,
    add_output,
    add_position_error,
    add_sensor_range,
    endurance_option,
    note_floor_units,
    origin_option,
    position_error,
)
from fleet.commands.plan import _drones
from fleet.commands.upload import add_fence_argument, add_vehicle_arguments, targets_from_args
from fleet.console import Console, parse_command
from fleet.errors import FleetInputError
from fleet.manager.building_run import run_building
from fleet.manager.halt import describe_contamination
from fleet.manager.live import Outcome, RunOptions, run_search
from fleet.manager.preflight import PreflightLimits
from fleet.manager.run_state import RunPhase
from fleet.plan_first import outdir_for_run
from fleet.web.live import LiveWeb, parse_address, require_aiohttp
from missions.mission import End
from missions.outdir import Outdir
from missions.upload import Target
from planner.planning import PlanOptions
from planner.verifier.building import format_building_report

_SPARE_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


DESCRIPTION = (
    "Wait for every vehicle, run the pre-flight checks (refusing with a report if any "
    "fails), upload and verify the missions, take off, bring every drone to its first waypoint, "
    "start the missions together and release each guard hold once the drones it waits for have "
    "really reached their waypoints; land or return at the end and check what was flown. "
    "Everything goes to OUTDIR/run.jsonl; started again on the same OUTDIR, it resumes the run. "
    "When a drone of the team is lost, rebooted, low on battery or stuck, every vehicle holds, the "
    "team deliberates and re-plans the floor (OUTDIR/replan-N/), a --spare joining when the team is "
    "too small; without enough drones the run halts and reports what may be contaminated. "
    "Operator commands on standard input, one a line: pause, resume, abort, release DRONE. "
    "Exit 0 when the search ended and the flown tracks verify as cleared, 1 if not."
)


def arguments(p: argparse.ArgumentParser) -> None:
    add_outdir(
        p,
        "directory with plan.json and missions/ (fleet plan --origin), or a floor file to plan first",
        metavar="OUTDIR|FLOOR",
    )
    add_vehicle_arguments(p)
    p.add_argument(
        "--spare",
        action="append",
        default=[],
        metavar="[NAME=]CONNECTION",
        help="a spare vehicle, pre-flight checked and idle on the ground until the team needs it "
        "(repeat per spare; default names spare1, spare2, ...)",
    )
    add_fence_argument(p)
    p.add_argument(
        "--no-replan",
        action="store_true",
        help="do not re-plan when a drone is in trouble: hold every vehicle and wait for the operator",
    )
    p.add_argument(
        "--replan-time-limit",
        type=float,
        default=60.0,
        metavar="S",
        help="seconds a re-plan may take (plan, check and transit routes; the vehicles hold meanwhile), "
        "then it fails and every guard holds for the operator (default 60)",
    )
    p.add_argument(
        "--end",
        choices=[e.value for e in End],
        default=End.LAND.value,
        help="what every vehicle does once the whole search is complete: land where it is (default "
        f"{End.LAND.value}), home (flies back to where it took off along a flyable route, then lands), "
        "rtl (flies straight home: through walls indoors) or hold",
    )
    p.add_argument(
        "--set-failsafes",
        action="store_true",
        help="before flight, set each failsafe action that would fly home (ArduCopter BATT_FS_LOW_ACT, "
        "BATT_FS_CRT_ACT, FS_THR_ENABLE, FS_GCS_ENABLE, FS_DR_ENABLE; PX4 COM_LOW_BAT_ACT, NAV_DLL_ACT, "
        "NAV_RCL_ACT) to land, and read it back; without it pre-flight refuses them, naming each",
    )
    p.add_argument(
        "--accept-radius",
        type=float,
        default=0.3,
        metavar="M",
        help=(
            "distance that counts as having reached a waypoint: "
            "the autopilot's WP_RADIUS_M (default 0.3, as in sitl_configs)"
        ),
    )
    p.add_argument(
        "--heartbeat-timeout",
        type=float,
        default=15.0,
        metavar="S",
        help="seconds to wait for every vehicle's heartbeat (default 15)",
    )
    p.add_argument(
        "--preflight-timeout",
        type=float,
        default=90.0,
        metavar="S",
        help="seconds to wait for every vehicle to be ready to fly (pre-arm checks, GPS, estimator: "
        "a cold ArduCopter SITL boot takes about 42 s of its time); then refuse with the "
        "autopilot's own reasons (default 90)",
    )
    p.add_argument(
        "--min-battery",
        type=int,
        default=50,
        metavar="PCT",
        help="refuse to start below this battery level (default 50)",
    )
    p.add_argument("--timeout", type=float, metavar="S", help="abort the run after this many seconds")
    p.add_argument(
        "--position-hz",
        type=float,
        default=10.0,
        metavar="HZ",
        help="position reports asked of every vehicle per second (default 10; 0 leaves them)",
    )
    p.add_argument(
        "--cell", type=float, metavar="M", help="raster cell of the journal checks (default: from the floor)"
    )
    p.add_argument("--console", action="store_true", help="show the live vehicle table (fleet console's view)")
    add_verbose(p)
    add_web_options(p)
    # plan first: `fleet run FLOOR --drones auto --origin LAT,LON ...`
    first = p.add_argument_group("planning first, when given a FLOOR instead of an OUTDIR")
    first.add_argument(
        "--drones",
        type=_drones,
        default=None,
        metavar="N|auto",
        help="number of drones, or auto for the fewest the team planner reaches (default auto)",
    )
    first.add_argument("--origin", metavar="LAT,LON[,ALT]", help="WGS84 origin of a local floor's frame")
    add_output(first, help="where to plan (default: FLOOR's folder/<name>-run)")
    first.add_argument("--time-limit", type=float, default=60.0, metavar="S", help="planning time limit (default 60)")
    add_sensor_range(first)
    add_position_error(first)
    add_endurance(first)


def plan_first(args: argparse.Namespace, show) -> str:
    """The OUTDIR to fly: args.outdir itself, or, for a floor file, the folder it is planned into."""
    if not Path(args.outdir).is_file():
        if (
            args.drones is not None
            or args.origin
            or args.out
            or args.sensor_range is not None
            or args.position_error is not None
            or args.endurance is not None
            or args.separation is not None
        ):
            raise FleetInputError(
                f"{args.outdir}: --drones, --origin, --sensor-range, --position-error, --endurance, --separation and "
                "-o plan a FLOOR file first; this is not a file"
            )
        return args.outdir
    if not args.time_limit > 0:
        raise FleetInputError("--time-limit must be positive")
    options = PlanOptions(
        drones=args.drones,
        origin=origin_option(args.origin),
        time_limit_s=args.time_limit,
        sensor_range_m=args.sensor_range,
        position_error_m=position_error(args.position_error),
        endurance=endurance_option(args),
        spares_at=args.spares_at,
        separation_m=args.separation,
    )
    note_floor_units(args.outdir)
    return str(outdir_for_run(args.outdir, args.out, options, show=show))


def options_from_args(args: argparse.Namespace) -> RunOptions:
    for name in ("accept_radius", "heartbeat_timeout", "preflight_timeout", "replan_time_limit"):
        if not getattr(args, name) > 0:
            raise FleetInputError(f"--{name.replace('_', '-')} must be positive")
    if args.timeout is not None and not args.timeout > 0:
        raise FleetInputError("--timeout must be positive")
    if not 0 <= args.min_battery <= 100:
        raise FleetInputError("--min-battery must be 0..100")
    if not 0 <= args.position_hz <= 100:
        raise FleetInputError("--position-hz must be 0..100")
    return RunOptions(
        end=End(args.end),
        accept_radius_m=args.accept_radius,
        heartbeat_timeout_s=args.heartbeat_timeout,
        preflight_timeout_s=args.preflight_timeout,
        limits=PreflightLimits(min_battery_pct=args.min_battery),
        timeout_s=args.timeout,
        cell_m=args.cell,
        position_hz=args.position_hz,
        replan=not args.no_replan,
        replan_time_limit_s=args.replan_time_limit,
        fence=not args.no_fence,
        verbose=args.verbose,
        set_failsafes=args.set_failsafes,
    )


def spares_from_args(args: argparse.Namespace) -> list[Target]:
    """`--spare NAME=CONNECTION` or `--spare CONNECTION` (named spare1, spare2, ...)."""
    out = []
    for i, text in enumerate(args.spare, start=1):
        name, sep, conn = text.partition("=")
        if not sep or ":" in name:  # "tcp:127.0.0.1:5760" has no name
            name, conn = f"spare{i}", text
        if not _SPARE_NAME.match(name) or not conn:
            raise FleetInputError(f"--spare {text!r}: give [NAME=]CONNECTION (NAME: letters, digits, '_', '.', '-')")
        out.append(Target(name, conn))
    return out


def stdin_operator(stream=sys.stdin, show=print):
    """Reads operator commands from `stream` in a thread; returns the function draining them."""
    q: queue.SimpleQueue = queue.SimpleQueue()

    def read() -> None:
        try:
            for line in stream:
                if not line.strip():
                    continue
                try:
                    q.put(parse_command(line))
                except FleetInputError as exc:
                    show(f"operator: {exc}")
        except (OSError, ValueError):  # no readable standard input: no operator commands
            return

    threading.Thread(target=read, name="operator-input", daemon=True).start()

    def drain() -> list:
        out = []
        while not q.empty():
            out.append(q.get())
        return out

    return drain


def add_web_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--web",
        metavar="[HOST:]PORT",
        help="serve the live map of the search on http://HOST:PORT/ (host 127.0.0.1 unless given; "
        "port 0: any free one); its buttons need the token printed at the start. Needs aiohttp: "
        "pip install 'labyrinth[web]'",
    )
    p.add_argument(
        "--web-linger",
        type=float,
        metavar="S",
        help="with --web: keep showing the end of the run for S seconds (default: until Ctrl-C)",
    )


def add_verbose(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="keep the autopilots' warm-up texts (PreArm: ...) in the event log and the journal "
        "(default: one warm-up status line per vehicle and change)",
    )


def check_web_options(args: argparse.Namespace) -> None:
    """Fails fast (before planning or connecting) on a bad --web or a missing aiohttp."""
    if args.web is None:
        if args.web_linger is not None:
            raise FleetInputError("--web-linger goes with --web")
        return
    parse_address(args.web)
    require_aiohttp()
    if args.web_linger is not None and not args.web_linger >= 0:
        raise FleetInputError("--web-linger must be 0 or more")


def start_web(args: argparse.Namespace, outdir, show) -> LiveWeb | None:
    """The web view of the run about to be flown in `outdir`, serving (None without --web)."""
    if args.web is None:
        return None
    web = LiveWeb(outdir, parse_address(args.web), cell_m=getattr(args, "cell", None))
    show(f"web view: {web.start()}")
    show(f"operator token: {web.token} (for the page's buttons; or POST /api/command with header X-Labyrinth-Token)")
    return web


def run_hooks(console: Console | None, web: LiveWeb | None, show):
    """The run's `operator` (standard input, and the page's buttons) and `view` hooks."""
    typed = stdin_operator(show=show)
    draws = [hook for hook in (console.draw if console else None, web.observe if web else None) if hook]

    def operator() -> list:
        return typed() + (web.operator() if web else [])

    def view(coord, fleet, now: float) -> None:
        for draw in draws:
            draw(coord, fleet, now)

    return operator, (view if draws else None)


def print_outcome(outcome: Outcome, show=print) -> int:
    """The closing lines; the exit status (0: ended and the flown tracks verify as cleared)."""
    v = outcome.verification
    if outcome.search_s is not None:
        show(f"search complete {outcome.search_s:.1f} s after the start")
    elif outcome.halt is not None:
        show(f"search NOT complete: halted on {outcome.halt.drone} {outcome.halt.kind.value}")
    else:
        show(f"search NOT complete ({outcome.phase.value})")
    if v is not None:
        at = v.timings[0].end_s if v.timings else 0.0
        show("journal check: " + ("CLEARED" if v.cleared else "NOT cleared"))
        for line in describe_contamination(v, at):
            show(line)
        if v.separation is not None:
            sep = v.separation
            pair = f"{sep.drones[0]} and {sep.drones[1]}"
            show(f"closest approach: {pair} {sep.distance_m:.2f} m apart at t = {sep.t_s:.2f} s")
    show(f"journal: {outcome.journal}")
    return 0 if outcome.phase is RunPhase.DONE and v is not None and v.cleared else 1


def run_building_args(args: argparse.Namespace, targets, spares, options: RunOptions, say) -> int:
    """`fleet run OUTDIR` of a building plan: every level's team at once (`building_run`)."""
    given = [f"--{name}" for name, on in (("spare", spares), ("web", args.web), ("console", args.console)) if on]
    if given:
        raise FleetInputError(f"{args.outdir}: {', '.join(given)} not for a building's run (one team per level)")
    if options.replan:
        say(
            "a building run does not re-plan (a level's re-plan would drop its landing guards): trouble halts its level"
        )
    outcome = run_building(args.outdir, targets, options, operator=stdin_operator(show=say), show=say)
    for level, o in outcome.levels.items():
        say(
            f"[{level}] "
            + (
                f"search complete {o.search_s:.1f} s after the start"
                if o.search_s is not None
                else f"search NOT complete ({o.phase.value})"
            )
        )
    if outcome.report is not None:
        for line in format_building_report(outcome.report, str(Outdir(Path(args.outdir)).building_plan)):
            say(line)
    return 0 if outcome.cleared else 1


def run(args: argparse.Namespace) -> int:
    position_error(args.position_error)  # a bad M is refused first, in one line
    targets = targets_from_args(args)
    spares = spares_from_args(args)
    options = options_from_args(args)
    check_web_options(args)
    say = lambda line: print(line, flush=True)  # noqa: E731
    args.outdir = plan_first(args, show=say)
    if Outdir(Path(args.outdir)).building_plan.is_file() and not Outdir(Path(args.outdir)).plan.is_file():
        return run_building_args(args, targets, spares, options, say)
    web = start_web(args, args.outdir, say)
    console = Console(sys.stdout) if args.console else None
    show = console.log if console else say
    operator, view = run_hooks(console, web, show)
    try:
        outcome = run_search(
            args.outdir,
            targets,
            options,
            operator=operator,
            show=show,
            view=view,
            spares=spares,
            preflight=web.preflight if web else None,
        )
    finally:
        if console:
            console.close()
    status = print_outcome(outcome)
    if web is not None:
        web.linger(args.web_linger, show=say)
    return status
