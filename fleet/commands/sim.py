"""`fleet sim`: mock ArduCopters served like SITL (TCP 127.0.0.1:5760 + 10*i, sysids 1..N)."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from dataclasses import replace
from pathlib import Path

from fleet.commands.arguments import add_renamed
from mavlink_io.errors import MavlinkInputError
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.flight import Geo
from mavlink_io.mock.runner import Simulation, SimVehicle, sitl_extra_ports, sitl_port
from mavlink_io.mock.warmup import SITL_READY_S
from mavlink_io.signing import Signing, vehicle_signing
from mavlink_io.transports import parse_connection
from missions.outdir import Outdir
from planner.building_plan import read_building_plan
from planner.errors import PlannerError
from planner.floors.geodesy import LocalFrame
from planner.plan_file import read_plan

HOME = "-35.363262,149.165237,584"  # CMAC, SITL's
SPACING_M = 3.0


DESCRIPTION = (
    "Start N mock vehicles (sysids 1..N) in one process, each serving MAVLink on "
    "TCP 127.0.0.1:(5760 + 10*i) and, like SITL's SERIAL1 and SERIAL2, on 5762 + 10*i and "
    "5763 + 10*i, optionally also sending UDP to a ground station. Like ArduCopter, they "
    "stream telemetry on a port only once a ground station asks there, and refuse to arm "
    "until their estimator has warmed up (--warmup). Stops cleanly on Ctrl-C or SIGTERM."
)


def arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--drones", type=int, default=1, metavar="N", help="number of vehicles (default 1)")
    p.add_argument(
        "--home",
        default=HOME,
        metavar="LAT,LON,ALT",
        help="home of vehicle 1 in degrees and metres AMSL (default: CMAC, SITL's)",
    )
    p.add_argument(
        "--spacing",
        type=float,
        default=SPACING_M,
        metavar="M",
        help="each further vehicle's home is this many metres east (default 3)",
    )
    p.add_argument("--speedup", type=float, default=1.0, metavar="K", help="simulated time runs K times real time")
    p.add_argument(
        "--loss", type=float, default=0.0, metavar="P", help="drop each message with probability P in each direction"
    )
    p.add_argument("--signing-key", metavar="HEX", help="MAVLink 2 signing key, 64 hex digits")
    add_renamed(
        p, "--udp-out", old=("--out",), metavar="udp:HOST:PORT", help="also send each vehicle's stream to this UDP port"
    )
    p.add_argument("--instance", type=int, metavar="I", help="start one vehicle alone as SITL instance I")
    p.add_argument("--sysid", type=int, metavar="S", help="with --instance: its system id (default I+1)")
    p.add_argument(
        "--firmware",
        choices=["ardupilot", "px4"],
        default="ardupilot",
        help="behave like ArduCopter (default) or PX4 on the wire",
    )
    p.add_argument(
        "--fast",
        action="store_true",
        help="turn ArduCopter realism off (no boot delays, no home item, no legacy requests)",
    )
    p.add_argument(
        "--warmup",
        type=float,
        metavar="S",
        help=f"simulated seconds after boot before arming is accepted (default {SITL_READY_S:g}, "
        "ArduCopter SITL's from a wiped eeprom; 0 with --fast)",
    )
    p.add_argument("--duration", type=float, metavar="SECONDS", help="stop after this many real seconds")
    p.add_argument(
        "--on-starts",
        type=Path,
        metavar="OUTDIR",
        help="one vehicle per drone of a georeferenced plan (fleet plan --origin OUTDIR; a building's: every "
        "level's drones), homed on its waypoint 0 at its level's height, instances and sysids in the plan's "
        "order; prints the --vehicle arguments for fleet run OUTDIR (instead of --drones, --home, --spacing)",
    )


def _home(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = [float(x) for x in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not (-90 <= values[0] <= 90 and -180 <= values[1] <= 180):
        raise MavlinkInputError(f"--home {text!r}: expected LAT,LON,ALT in degrees and metres")
    return values[0], values[1], values[2]


def plan_starts(outdir: Path) -> list[tuple[str, float, float, float]]:
    """Each drone of OUTDIR's plan (every level's, for a building) and its waypoint 0 as
    (drone, lat_deg, lon_deg, alt_msl_m): on the ground of its level."""
    files = Outdir(outdir)
    try:
        if files.plan.is_file():
            plans = [read_plan(files.plan)]
        elif files.building_plan.is_file():
            plans = [lv.plan for lv in read_building_plan(files.building_plan).levels]
        else:
            raise MavlinkInputError(f"--on-starts {outdir}: no plan.json or building_plan.json there (fleet plan -o)")
    except PlannerError as exc:
        raise MavlinkInputError(f"--on-starts {outdir}: {exc}") from None
    out = []
    for plan in plans:
        if plan.origin is None:
            raise MavlinkInputError(f"--on-starts {outdir}: the plan has no origin (fleet plan --origin LAT,LON)")
        frame = LocalFrame(plan.origin)
        for d in plan.drones:
            lon, lat = frame.to_geo(d.waypoints[0].x, d.waypoints[0].y)
            out.append((d.id, float(lat), float(lon), plan.origin.alt_m))
    if len(out) > 254:
        raise MavlinkInputError(f"--on-starts {outdir}: {len(out)} drones, more than 254 sysids")
    return out


def vehicles_from_args(args: argparse.Namespace) -> list[SimVehicle]:
    if args.on_starts is not None:
        given = [f"--{n}" for n in ("instance", "sysid") if getattr(args, n) is not None]
        if args.drones != 1 or args.home != HOME or args.spacing != SPACING_M or given:
            raise MavlinkInputError(
                "--on-starts places every vehicle: no --drones, --home, --spacing, --instance or --sysid"
            )
    if args.drones < 1 or args.drones > 254:
        raise MavlinkInputError(f"--drones {args.drones}: must be 1..254")
    if args.speedup <= 0:
        raise MavlinkInputError(f"--speedup {args.speedup}: must be positive")
    if not 0 <= args.loss < 1:
        raise MavlinkInputError(f"--loss {args.loss}: must be in [0, 1)")
    if args.warmup is not None and not args.warmup >= 0:
        raise MavlinkInputError(f"--warmup {args.warmup}: must be 0 or more seconds")
    if args.sysid is not None and args.instance is None:
        raise MavlinkInputError("--sysid needs --instance")
    lat, lon, alt = _home(args.home)
    out = parse_connection(args.udp_out, udp="udpout") if args.udp_out else None
    if out is not None and out.kind != "udpout":
        raise MavlinkInputError(f"--udp-out {args.udp_out!r}: expected udp:HOST:PORT or udpout:HOST:PORT")
    if args.instance is not None:
        if args.instance < 0:
            raise MavlinkInputError(f"--instance {args.instance}: must be 0 or more")
        sysid = args.sysid if args.sysid is not None else args.instance + 1
        if not 1 <= sysid <= 254:
            raise MavlinkInputError(f"--sysid {sysid}: must be 1..254")
        slots = [(args.instance, sysid)]
    else:
        slots = [(i, i + 1) for i in range(args.drones)]
    geo = Geo(lat, lon)
    homes = (
        [(i, i + 1, hlat, hlon, halt) for i, (_, hlat, hlon, halt) in enumerate(plan_starts(args.on_starts))]
        if args.on_starts
        else [(instance, sysid, *geo.to_latlon(0.0, instance * args.spacing), alt) for instance, sysid in slots]
    )
    vehicles = []
    for instance, sysid, hlat, hlon, alt in homes:
        if args.firmware == "px4":
            make = CopterConfig.px4
        elif args.fast:
            make = CopterConfig.fast
        else:
            make = lambda sysid, **kw: CopterConfig(sysid=sysid, **kw)  # noqa: E731
        cfg = make(sysid, home_lat_deg=hlat, home_lon_deg=hlon, home_alt_msl_m=alt)
        if args.warmup is not None:
            cfg = replace(cfg, position_ready_after_s=args.warmup)
        vehicles.append(SimVehicle(cfg, sitl_port(instance), out, extra_ports=sitl_extra_ports(instance)))
    return vehicles


def run(args: argparse.Namespace) -> int:
    vehicles = vehicles_from_args(args)
    signing: Signing | None = None
    if args.signing_key:
        signing = vehicle_signing(Signing.from_hex(args.signing_key).key)
    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        sim = Simulation(vehicles, speedup=args.speedup, loss=args.loss, signing=signing)
        with sim:
            names = [d for d, *_ in plan_starts(args.on_starts)] if args.on_starts is not None else []
            for k, v in enumerate(vehicles):
                also = f"  (also to UDP; listen with {v.connection_strings()[1]})" if v.udp_out else ""
                who = f"{names[k]}, " if names else ""
                print(f"{who}sysid {v.config.sysid}: {v.connection_strings()[0]}{also}", flush=True)
            if names:
                vehicle_args = " ".join(f"--vehicle {d}={v.connection_strings()[0]}" for d, v in zip(names, vehicles))
                print(f"fly it with: fleet run {args.on_starts} {vehicle_args}", flush=True)
            print(
                f"{len(vehicles)} mock vehicle(s) running{' (signed)' if signing else ''}; Ctrl-C to stop",
                file=sys.stderr,
                flush=True,
            )
            stop.wait(args.duration)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    print("stopped", file=sys.stderr)
    return 0
