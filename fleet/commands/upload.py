"""`fleet upload OUTDIR --vehicle d1=tcp:127.0.0.1:5760 ...`: put every drone's mission on its
vehicle and verify it by reading it back (a building's OUTDIR: every level's, to its drones)."""

from __future__ import annotations

import argparse
from pathlib import Path

from fleet.commands.arguments import add_outdir
from fleet.manager.building_run import level_targets
from mavlink_io.mission import MissionTimeouts
from missions.errors import MissionInputError
from missions.outdir import Outdir
from missions.upload import TRANSFER_TRIES, Target, VehicleResult, upload_missions
from planner.building_plan import read_building_plan


def add_vehicle_arguments(p: argparse.ArgumentParser) -> None:
    """--vehicle ID=CONNECTION per drone, or --connect with --sysid (read by `targets_from_args`)."""
    p.add_argument(
        "--vehicle",
        action="append",
        default=[],
        metavar="ID=CONNECTION",
        help="a drone and its own link, e.g. d1=tcp:127.0.0.1:5760 (repeat per drone)",
    )
    p.add_argument(
        "--connect",
        metavar="CONNECTION",
        help="one link shared by all vehicles, e.g. udpin:0.0.0.0:14550 (with --sysid)",
    )
    p.add_argument(
        "--sysid",
        action="append",
        default=[],
        metavar="ID=N[,ID=N...]",
        help="with --connect: each drone's MAVLink system id",
    )


def add_fence_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--no-fence",
        action="store_true",
        help="do not put the building's geofence (OUTDIR/missions/fence.json) on the ArduPilot vehicles; "
        "by default each gets it, read back, with FENCE_ENABLE 1, FENCE_TYPE 4 (polygons), "
        "FENCE_ACTION 4 (brake or land)",
    )


DESCRIPTION = (
    "Upload each drone's OUTDIR/missions/<drone>.waypoints (as written by "
    "`fleet missions`) to its vehicle, download it back and compare item by item. Prints one "
    "line per vehicle; exits 1 if any vehicle failed (a vehicle that failed once its upload had "
    "begun has its mission cleared)."
)


def arguments(p: argparse.ArgumentParser) -> None:
    add_outdir(
        p, "directory holding missions/mission_map.json, or a building plan's (levels/N/missions/; give every drone)"
    )
    add_vehicle_arguments(p)
    p.add_argument(
        "--heartbeat-timeout",
        type=float,
        default=15.0,
        metavar="S",
        help="seconds to wait for the vehicles' heartbeats, counted from opening all links (default 15)",
    )
    p.add_argument(
        "--retries",
        type=int,
        default=5,
        metavar="N",
        help="resends of each unanswered mission message before giving up (default 5; raise it on lossy radio links)",
    )
    p.add_argument(
        "--tries",
        type=int,
        default=TRANSFER_TRIES,
        metavar="N",
        help=f"start a transfer lost to timeouts again, N times in all (default {TRANSFER_TRIES})",
    )
    add_fence_argument(p)


def id_pairs(values: list[str], option: str) -> list[tuple[str, str]]:
    """`ID=VALUE` options (--sysid also comma-separated) as (id, value) pairs."""
    out = []
    for value in values:
        for part in value.split(",") if option == "--sysid" else [value]:
            drone, sep, rest = part.partition("=")
            if not sep or not drone.strip() or not rest.strip():
                raise MissionInputError(f"expected ID=VALUE, got {part!r}", field=option)
            out.append((drone.strip(), rest.strip()))
    return out


def targets_from_args(args: argparse.Namespace) -> list[Target]:
    if args.connect is None:
        if args.sysid:
            raise MissionInputError("--sysid needs --connect", field="--sysid")
        if not args.vehicle:
            raise MissionInputError(
                "give --vehicle ID=CONNECTION per drone, or --connect with --sysid", field="--vehicle"
            )
        return [Target(d, conn) for d, conn in id_pairs(args.vehicle, "--vehicle")]
    if args.vehicle:
        raise MissionInputError("use either --vehicle or --connect, not both", field="--connect")
    targets = []
    for drone, text in id_pairs(args.sysid, "--sysid"):
        try:
            sysid = int(text)
        except ValueError:
            sysid = 0
        if not 1 <= sysid <= 255:
            raise MissionInputError(f"{drone}: sysid must be 1..255, got {text!r}", field="--sysid")
        targets.append(Target(drone, args.connect, sysid))
    if not targets:
        raise MissionInputError("--connect needs --sysid ID=N for every drone", field="--sysid")
    return targets


def run(args: argparse.Namespace) -> int:
    if not args.heartbeat_timeout > 0:
        raise MissionInputError("must be positive", field="--heartbeat-timeout")
    if not 0 <= args.retries <= 100:
        raise MissionInputError("must be 0..100", field="--retries")
    if not 1 <= args.tries <= 100:
        raise MissionInputError("must be 1..100", field="--tries")

    def report(r: VehicleResult) -> None:
        print(f"{r.drone}: {'OK' if r.ok else 'FAILED'}: {r.detail}", flush=True)

    targets = targets_from_args(args)
    folder = Outdir(Path(args.outdir))
    if folder.building_plan.is_file() and not folder.plan.is_file():
        # a building: each level's missions to that level's drones (`fleet run OUTDIR` flies them)
        building = read_building_plan(folder.building_plan)
        teams = level_targets(building, targets)
        jobs = [(folder.level(lv.ordinal).root, teams[lv.id]) for lv in building.levels]
    else:
        jobs = [(Path(args.outdir), targets)]
    results: list[VehicleResult] = []
    try:
        for outdir, team in jobs:
            results += upload_missions(
                outdir,
                team,
                heartbeat_timeout_s=args.heartbeat_timeout,
                timeouts=MissionTimeouts(retries=args.retries),
                tries=args.tries,
                report=report,
                fence=not args.no_fence,
            )
    except KeyboardInterrupt:
        print("upload interrupted: the fleet does not hold this plan; do not fly it", flush=True)
        raise
    failed = [r.drone for r in results if not r.ok]
    if failed:
        print(
            f"upload FAILED for {len(failed)} of {len(results)} vehicles ({', '.join(failed)}): "
            "the fleet does not hold this plan; do not fly it",
            flush=True,
        )
        return 1
    print(f"all {len(results)} vehicles hold their missions (read back and verified)")
    return 0
