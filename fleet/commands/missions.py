"""`fleet missions PLAN.json --origin LAT,LON[,ALT] -o OUTDIR`: mission files for an existing plan
(a building plan's: every level's, in OUTDIR/levels/N, with the plans that `fleet run OUTDIR` flies)."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from fleet.commands.arguments import add_output, number, origin_option
from fleet.commands.verify import file_format
from fleet.errors import FleetInputError
from missions.dwell import DWELL_S
from missions.export import write_missions
from missions.mission import End, Firmware
from missions.outdir import Outdir
from planner.building_plan import FORMAT as BUILDING_FORMAT
from planner.building_plan import read_building_plan, write_building_plan
from planner.floors.geodesy import GeoOrigin
from planner.levels.search import on_level
from planner.plan_file import read_plan, write_plan

DESCRIPTION = (
    "Write OUTDIR/missions/<drone>.waypoints (QGC WPL 110), <drone>.plan "
    "(QGroundControl) and mission_map.json for every drone of a pursuit-plan/1 file."
)


def arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "plan",
        metavar="PLAN.json",
        help="a pursuit-plan/1 file, or a pursuit-building-plan/1 (building_plan.json): then OUTDIR gets it and "
        "levels/N/ each level's plan.json and missions, its drones taking off at the level's height",
    )
    p.add_argument(
        "--origin",
        metavar="LAT,LON[,ALT]",
        help="WGS84 origin of the plan's metres (needed when the plan has none; "
        "overrides the plan's); ALT: home altitude AMSL in metres",
    )
    p.add_argument(
        "--firmware",
        choices=[f.value for f in Firmware],
        default=Firmware.ARDUPILOT.value,
        help="autopilot flavour (default: ardupilot; px4 has no home item)",
    )
    p.add_argument(
        "--end",
        choices=[e.value for e in End if e is not End.HOME],  # home is flown by fleet run
        default=End.HOLD.value,
        help="what each drone does after its last waypoint: hold (default: it stays there, as the plan "
        "requires while teammates still search, until fleet run ends the whole search, landing by "
        "default), land, or rtl (flies straight home: through walls indoors)",
    )
    p.add_argument(
        "--dwell",
        type=number("time in seconds", positive=False),
        default=DWELL_S,
        metavar="S",
        help=f"hold time at each waypoint after the first, so the drone settles on it (default {DWELL_S:g})",
    )
    add_output(p, required=True, old=("--outdir",), help="output folder (its missions/ subfolder)")


def run(args: argparse.Namespace) -> int:
    origin = origin_option(args.origin)
    if file_format(args.plan) == BUILDING_FORMAT:
        return _building(args, origin)
    plan = read_plan(args.plan)
    paths = write_missions(plan, args.out, origin=origin, firmware=args.firmware, end=args.end, dwell_s=args.dwell)
    print(f"wrote {len(plan.drones)} missions ({args.firmware}, end {args.end}) to {paths[-1].parent}")
    return 0


def _building(args: argparse.Namespace, origin: GeoOrigin | None) -> int:
    building = read_building_plan(args.plan)
    anchor = origin or building.origin
    if anchor is None:
        raise FleetInputError(f"{args.plan}: the building plan has no origin: give --origin LAT,LON[,ALT]")
    levels = tuple(
        replace(lv, plan=replace(lv.plan, origin=on_level(anchor, lv.elevation_m))) for lv in building.levels
    )
    building = replace(building, levels=levels, origin=anchor)
    out = Outdir(Path(args.out))
    out.root.mkdir(parents=True, exist_ok=True)
    write_building_plan(building, out.building_plan)
    for lv in building.levels:
        folder = out.level(lv.ordinal)
        folder.root.mkdir(parents=True, exist_ok=True)
        write_plan(lv.plan, folder.plan)
        paths = write_missions(
            lv.plan, folder.root, origin=lv.plan.origin, firmware=args.firmware, end=args.end, dwell_s=args.dwell
        )
        print(
            f"level {lv.name}: wrote {len(lv.plan.drones)} missions ({args.firmware}, end {args.end}) "
            f"to {paths[-1].parent}"
        )
    print(f"wrote {out.building_plan}: fly it with fleet run {out.root} --vehicle ID=CONNECTION ...")
    return 0
