"""`fleet demo`: the whole product on built-in defaults: plan a bundled floor that needs a team,
start mock drones, fly the search live, verify the journal."""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from fleet.commands.arguments import (
    add_endurance,
    add_output,
    add_position_error,
    add_sensor_range,
    endurance_option,
    position_error,
)
from fleet.commands.plan import _drones
from fleet.commands.run import add_verbose, add_web_options, check_web_options, print_outcome, run_hooks, start_web
from fleet.console import Console
from fleet.demo import (
    ACCEPT_RADIUS_M,
    DEFAULT_FLOOR,
    FALLBACK_FLOOR,
    SITL_ACCEPT_RADIUS_M,
    demo_fleet,
    find_sitl,
    plan_demo,
)
from fleet.errors import FleetInputError
from fleet.manager.journal import read_flown
from fleet.manager.live import RunOptions, run_search
from fleet.plan_first import describe_plan
from missions.mission import End
from missions.outdir import JOURNAL_FILE, Outdir
from planner.verifier import format_report, verify_track_set

DESCRIPTION = (
    f"Plan a bundled floor that needs a team (default {DEFAULT_FLOOR.name}; if the team "
    f"planner finds no plan in time, the one-drone {FALLBACK_FLOOR.name}), write its missions at a "
    "fixed origin, start one mock ArduCopter per drone on loopback TCP, fly the search live "
    "(fleet run) faster than real time and check the journal (fleet verify). "
    "Exit 0 only if the flown tracks verify as cleared."
)


def arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--floor", type=Path, metavar="FLOOR", help="plan this floor instead of the bundled one")
    p.add_argument(
        "--drones",
        type=_drones,
        default=None,
        metavar="N|auto",
        help="number of drones, or auto for the fewest the team planner reaches (default auto)",
    )
    p.add_argument(
        "--speedup",
        type=float,
        metavar="K",
        help="the drones' time runs K times real time (default 20 for the mocks, 5 on SITL)",
    )
    p.add_argument(
        "--sitl",
        action="store_true",
        help="fly real ArduCopter SITL copters instead of mocks (the binary from $ARDUPILOT_HOME or "
        "../shared/sitl/ardupilot, started by sitl_configs/ardupilot/launch_copters.sh into OUTDIR/sitl)",
    )
    p.add_argument("--time-limit", type=float, default=30.0, metavar="S", help="planning time limit (default 30)")
    add_sensor_range(p)
    add_position_error(p)
    add_endurance(p)
    p.add_argument(
        "--timeout",
        type=float,
        default=120.0,
        metavar="S",
        help="abort the flight after this many seconds (default 120)",
    )
    p.add_argument(
        "--no-console",
        action="store_true",
        help="plain log lines instead of the live vehicle table (the default when standard output is not a terminal)",
    )
    add_web_options(p)
    add_verbose(p)
    add_output(p, type=Path, help="output folder (default: a new labyrinth-demo-* folder in the temp directory)")


def run(args: argparse.Namespace) -> int:
    if args.speedup is None:
        args.speedup = 5.0 if args.sitl else 20.0
    ardupilot = find_sitl() if args.sitl else None  # refused in one line, before anything is planned
    for name in ("speedup", "time_limit", "timeout"):
        if not getattr(args, name) > 0:
            raise FleetInputError(f"--{name.replace('_', '-')} must be positive")
    position_error_m = position_error(args.position_error)
    endurance = endurance_option(args)
    if args.out is not None and Outdir(args.out).journal.exists():
        raise FleetInputError(f"{args.out}: holds a flown run ({JOURNAL_FILE}); give the demo a new -o OUTDIR")
    check_web_options(args)
    started = time.monotonic()
    outdir = args.out or Path(tempfile.mkdtemp(prefix="labyrinth-demo-"))
    say = lambda line: print(line, flush=True)  # noqa: E731
    choice = plan_demo(
        outdir,
        floor=args.floor,
        drones=args.drones,
        time_limit_s=args.time_limit,
        sensor_range_m=args.sensor_range,
        position_error_m=position_error_m,
        endurance=endurance,
        spares_at=args.spares_at,
        separation_m=args.separation,
        show=say,
    )
    plan = choice.outcome.plan
    say(describe_plan(choice.outcome, choice.floor.name))
    web = start_web(args, outdir, say)
    console = None
    if not args.no_console and sys.stdout.isatty():
        console = Console(sys.stdout)
    elif not args.no_console:
        say("standard output is not a terminal: plain log lines instead of the live vehicle table")
    show = console.log if console else say
    radius_m = SITL_ACCEPT_RADIUS_M if args.sitl else ACCEPT_RADIUS_M
    options = RunOptions(end=End.LAND, timeout_s=args.timeout, accept_radius_m=radius_m, verbose=args.verbose)
    operator, view = run_hooks(console, web, show)
    with demo_fleet(plan, outdir, speedup=args.speedup, ardupilot=ardupilot, show=say) as targets:
        outcome = run_search(
            outdir,
            targets,
            options,
            operator=operator,
            show=show,
            view=view,
            preflight=web.preflight if web else None,
        )
    if console:
        console.close()
    flown_ok = print_outcome(outcome, show=say) == 0
    verified = False
    if outcome.verification is not None:  # the search started: fleet verify OUTDIR/run.jsonl, from the file alone
        flown = read_flown(outcome.journal)
        report = verify_track_set(flown)
        for line in format_report(report, str(outcome.journal)):
            say(line)
        verified = report.cleared
    say(f"floor: {choice.floor}" + (f" (fallback: {choice.fallback_reason})" if choice.fallback_reason else ""))
    for path in (*choice.written, outcome.journal):
        say(f"wrote {path}")
    cleared = flown_ok and verified  # the run ended and the manager's check and fleet verify's agree
    say(
        f"demo {'CLEARED' if cleared else 'NOT cleared'}: {len(plan.drones)} drone(s), "
        f"{time.monotonic() - started:.1f} s wall, speedup {args.speedup:g}; everything is in {outdir}"
    )
    if web is not None:
        web.linger(args.web_linger, show=say)
    return 0 if cleared else 1
