"""Planning and verifying a whole building: drones per level (searchers and guards at the stair
and lift landings) and in all, planning and verification time, verified through the portals.

A generated office building by default (`office_building`: LEVELS storeys of a straight-corridor
office of ROOMS rooms, two stairwells and a lift through all of them), or a venue (IMDF folder
or zip, OSM indoor XML) given as a path; the levels are planned on `--workers` processes.

    python benchmarks/building_plan.py [VENUE] [--levels 5] [--rooms 48] [--door 1.5]
        [--position-error 0.3] [--drones auto|N] [--time-limit 120] [--workers 2] [--doors-infer]
        [--fly SPEEDUP]

--fly SPEEDUP then flies the plan as `fleet run OUTDIR` does (`fleet.manager.building_run`):
one mock ArduCopter per drone homed on its start at its level's height, running SPEEDUP times
faster than real time, every level's team at once, and checks what was flown through the
stairs and lifts; it prints each level's search time and the flown check.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from fleet.commands.sim import plan_starts
from fleet.manager.building_run import run_building
from fleet.manager.live import RunOptions
from fleet.workers import Workers
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.runner import Simulation, SimVehicle
from missions.export import write_missions
from missions.outdir import Outdir
from missions.upload import Target
from planner.building_plan import write_building_plan
from planner.floors.doors import infer_doors
from planner.floors.generated import office_building
from planner.floors.geodesy import GeoOrigin
from planner.floors.venues import read_building
from planner.levels.search import plan_building, summary_line
from planner.plan_file import write_plan
from planner.planning import PlanOptions
from planner.verifier.building import format_building_report, verify_building

CMAC = GeoOrigin(-35.363262, 149.165237, 584.0)  # SITL's home, for a generated building


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("venue", nargs="?", help="an IMDF or OSM indoor building (default: a generated office building)")
    ap.add_argument("--levels", type=int, default=5)
    ap.add_argument("--rooms", type=int, default=48, help="rooms per level (even)")
    ap.add_argument("--door", type=float, default=1.5, help="door width in metres of the generated offices")
    ap.add_argument("--doors-infer", action="store_true", help="a venue without openings: infer its doors")
    ap.add_argument("--position-error", type=float, default=0.3)
    ap.add_argument("--drones", default="auto", help="per level: at most N searchers, or auto")
    ap.add_argument("--time-limit", type=float, default=120.0, help="per level, seconds")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=1, help="seeded timings verified besides the nominal one")
    ap.add_argument("--fly", type=float, metavar="SPEEDUP", help="then fly it on mock ArduCopters this much faster")
    args = ap.parse_args()
    if args.venue:
        building = read_building(args.venue)
        if args.doors_infer:
            building = infer_doors(building)
    else:
        building = office_building(args.levels, args.rooms, door_m=args.door)
    options = PlanOptions(
        drones=None if args.drones == "auto" else int(args.drones),
        position_error_m=args.position_error,
        time_limit_s=args.time_limit,
        origin=building.origin or (CMAC if args.fly else None),
    )
    print(f"{building.name}: {len(building.levels)} levels, {len(building.connectors)} connectors")
    with Workers(args.workers) as pool:
        t0 = time.perf_counter()
        plan = plan_building(building, options, mapper=pool.map)
        plan_s = time.perf_counter() - t0
        print(f"planned in {plan_s:.1f} s: {summary_line(plan)}")
        for lv in plan.levels:
            s = lv.plan.stats
            print(
                f"  level {lv.name}: {s['searchers']} searching ({s['method']}), {s['landing_guards']} at landings, "
                f"path {s['path_length_m']:.1f} m"
            )
        t0 = time.perf_counter()
        report = verify_building(plan, seeds=tuple(range(args.seeds)), mapper=pool.map)
        verify_s = time.perf_counter() - t0
    for line in format_building_report(report, "building plan"):
        print(line)
    print(f"planning {plan_s:.1f} s, verification {verify_s:.1f} s, total {plan_s + verify_s:.1f} s")
    if args.fly:
        fly(plan, args.fly)


def fly(plan, speedup: float) -> None:
    """The building plan flown on mocks, every level's team at once, and the flown check."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Outdir(Path(tmp))
        write_building_plan(plan, out.building_plan)
        for lv in plan.levels:
            folder = out.level(lv.ordinal)
            folder.root.mkdir(parents=True)
            write_plan(lv.plan, folder.plan)
            write_missions(lv.plan, folder.root, origin=lv.plan.origin)
        starts = plan_starts(out.root)
        vehicles = [
            SimVehicle(CopterConfig(sysid=k + 1, home_lat_deg=lat, home_lon_deg=lon, home_alt_msl_m=alt), 0)
            for k, (_, lat, lon, alt) in enumerate(starts)
        ]
        t0 = time.perf_counter()
        with Simulation(vehicles, speedup=speedup) as sim:
            targets = [Target(d, f"tcp:127.0.0.1:{r.tcp_address[1]}") for (d, *_), r in zip(starts, sim.runners)]
            outcome = run_building(out.root, targets, RunOptions(timeout_s=1800.0), show=lambda line: None)
        wall_s = time.perf_counter() - t0
    for level, o in outcome.levels.items():
        took = f"search {o.search_s * speedup:.1f} s simulated" if o.search_s is not None else o.phase.value
        print(f"  flown level {level}: {took}")
    if outcome.report is not None:
        for line in format_building_report(outcome.report, "flown"):
            print(line)
    verdict = "CLEARED" if outcome.cleared else "NOT cleared"
    print(f"flown {verdict}: {len(vehicles)} mocks, {wall_s:.1f} s wall at {speedup:g}x")


if __name__ == "__main__":
    main()
