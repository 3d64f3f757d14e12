"""`fleet verify PLAN.json`: the independent worst-case check of a plan or of flown tracks."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from fleet.commands.arguments import add_worker_arguments, note_floor_units
from fleet.manager.journal import TrackKind, read_checkable, teams_on_one_clock
from fleet.workers import Workers
from missions.outdir import Outdir
from planner.building_plan import FORMAT as BUILDING_FORMAT
from planner.building_plan import read_building_plan
from planner.floors.floorplan import load_floor
from planner.verifier import VerifierInputError, format_report, verify_plan, verify_track_set
from planner.verifier.building import format_building_report, verify_building, verify_building_tracks
from planner.verifier.tracks import TrackSet

DESCRIPTION = (
    "Rasterise the free space and follow an arbitrarily fast evader's contamination "
    "along the plan under the nominal timing and seeded random timings (each segment's "
    "speed scaled in [0.5, 1.5], wait_for respected). Exit 0 only if every timing "
    "clears the floor, 1 if not, 2 on bad input."
)


def arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "plan",
        help="a pursuit-plan/1, pursuit-building-plan/1 or pursuit-tracks/1 JSON file, a run's run.jsonl, "
        "or an OUTDIR of fleet plan",
    )
    p.add_argument("--floor", help="check against this floor plan instead of the file's environment")
    p.add_argument("--seeds", type=int, default=5, metavar="N", help="number of seeded timings (default 5)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="first seed (default 0): seeds S..S+N-1")
    p.add_argument(
        "--cell", type=float, metavar="M", help="raster cell size in metres (default: from the floor's area)"
    )
    p.add_argument(
        "--position-error",
        type=float,
        metavar="M",
        help=(
            "check a plan with each drone anywhere flyable within M metres of where the plan puts it "
            "(default: the plan's position_error_m); tracks are checked on the positions flown"
        ),
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument(
        "--track",
        choices=[k.value for k in TrackKind],
        default=TrackKind.REPORTED.value,
        help="of a run's journal: the positions the vehicles reported (their own estimates), or where "
        "simulated ones really were (ArduPilot SITL's SIMSTATE) (default reported)",
    )
    p.add_argument(
        "--flown",
        action="store_true",
        help="of a building plan: check what each level's team flew (OUTDIR/levels/N/run.jsonl, the --track "
        "positions) together, through the stairs and lifts, instead of the plan; each team on the journals' "
        "own clock (a level flown after another is judged so), watching from its start until its search was "
        "complete",
    )
    add_worker_arguments(p)


def checked_file(given: str) -> str:
    """The file to check: `given`, or for a folder (fleet plan's OUTDIR) its plan.json, said on stderr."""
    folder = Path(given)
    if not folder.is_dir():
        return given
    files = Outdir(folder)
    plan = files.plan
    if not plan.is_file() and files.building_plan.is_file():
        print(f"{folder} is a folder: verifying its building plan, {files.building_plan}", file=sys.stderr)
        return str(files.building_plan)
    if not plan.is_file():
        raise VerifierInputError(
            f"{folder}: a folder without plan.json; give a pursuit-plan/1 or pursuit-tracks/1 file, "
            "a run's run.jsonl, or the OUTDIR of fleet plan"
        )
    flown = files.journal
    also = f" (the flights it holds: fleet verify {flown})" if flown.is_file() else ""
    print(f"{folder} is a folder: verifying its plan, {plan}{also}", file=sys.stderr)
    return str(plan)


def run(args: argparse.Namespace) -> int:
    if args.seeds < 0:
        raise VerifierInputError(f"--seeds must be 0 or more, not {args.seeds}")
    if args.position_error is not None and not args.position_error >= 0:
        raise VerifierInputError(f"--position-error must be 0 or more metres, not {args.position_error}")
    args.plan = checked_file(args.plan)
    if file_format(args.plan) == BUILDING_FORMAT:
        return _verify_building(args)
    if args.flown:
        raise VerifierInputError(f"{args.plan}: --flown is for a building plan (building_plan.json)")
    subject = read_checkable(args.plan, TrackKind(args.track))
    if args.position_error is not None and isinstance(subject, TrackSet):
        raise VerifierInputError(
            f"{args.plan}: --position-error is for plans; tracks are checked on the positions flown"
        )
    floor = load_floor(args.floor) if args.floor else None
    if args.floor:
        note_floor_units(args.floor)
    started = time.perf_counter()
    if isinstance(subject, TrackSet):
        report = verify_track_set(subject, floor=floor, cell_m=args.cell)
    else:
        seeds = tuple(range(args.seed, args.seed + args.seeds))
        with Workers(args.workers, args.scheduler) as pool:
            report = verify_plan(
                subject,
                floor=floor,
                seeds=seeds,
                cell_m=args.cell,
                position_error_m=args.position_error,
                mapper=pool.map,
            )
    elapsed = time.perf_counter() - started
    if args.json:
        print(json.dumps({**report.to_json(), "verify_time_s": round(elapsed, 4)}, indent=1))
    else:
        print("\n".join(format_report(report, args.plan)))
        print(f"verification took {elapsed:.2f} s")
    return 0 if report.cleared else 1


def file_format(path: str) -> str | None:
    """The `format` a JSON file names (None: not JSON, or none named; the readers then say why)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data.get("format") if isinstance(data, dict) else None


def _verify_building(args: argparse.Namespace) -> int:
    """A pursuit-building-plan/1 file: every level at once, the portals joining them."""
    if args.floor or args.position_error is not None:
        raise VerifierInputError(f"{args.plan}: --floor and --position-error are for one floor's plan")
    plan = read_building_plan(args.plan)
    started = time.perf_counter()
    if args.flown:
        folder = Outdir(Path(args.plan).parent)
        journals = {lv.id: folder.level(lv.ordinal).journal for lv in plan.levels}
        flown = {lv: j for lv, j in journals.items() if j.is_file()}
        if not flown:
            raise VerifierInputError(f"{folder.root}: no level holds a flown run (levels/N/run.jsonl)")
        report = verify_building_tracks(plan, teams_on_one_clock(flown, TrackKind(args.track)), cell_m=args.cell)
    else:
        with Workers(args.workers, args.scheduler) as pool:
            report = verify_building(
                plan, seeds=tuple(range(args.seed, args.seed + args.seeds)), cell_m=args.cell, mapper=pool.map
            )
    elapsed = time.perf_counter() - started
    if args.json:
        print(json.dumps({**report.report.to_json(), "verify_time_s": round(elapsed, 4)}, indent=1))
    else:
        print("\n".join(format_building_report(report, args.plan)))
        print(f"verification took {elapsed:.2f} s")
    return 0 if report.cleared else 1
