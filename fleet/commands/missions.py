"""`fleet missions PLAN.json --origin LAT,LON[,ALT] -o OUTDIR`: mission files for an existing plan."""

from __future__ import annotations

import argparse

from fleet.commands.arguments import add_output, number, origin_option
from missions.dwell import DWELL_S
from missions.export import write_missions
from missions.mission import End, Firmware
from planner.plan_file import read_plan


def register(subparsers, help_text: str) -> None:
    p = subparsers.add_parser(
        "missions",
        help=help_text,
        description="Write OUTDIR/missions/<drone>.waypoints (QGC WPL 110), <drone>.plan "
        "(QGroundControl) and mission_map.json for every drone of a pursuit-plan/1 file.",
    )
    p.add_argument("plan", metavar="PLAN.json", help="a pursuit-plan/1 file")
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
        choices=[e.value for e in End],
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
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    origin = origin_option(args.origin)
    plan = read_plan(args.plan)
    paths = write_missions(plan, args.out, origin=origin, firmware=args.firmware, end=args.end, dwell_s=args.dwell)
    print(f"wrote {len(plan.drones)} missions ({args.firmware}, end {args.end}) to {paths[-1].parent}")
    return 0
