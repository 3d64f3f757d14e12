"""Planning and verifying a whole building: drones per level (searchers and guards at the stair
and lift landings) and in all, planning and verification time, verified through the portals.

A generated office building by default (`office_building`: LEVELS storeys of a straight-corridor
office of ROOMS rooms, two stairwells and a lift through all of them), or a venue (IMDF folder
or zip, OSM indoor XML) given as a path; the levels are planned on `--workers` processes.

    python benchmarks/building_plan.py [VENUE] [--levels 5] [--rooms 48] [--door 1.5]
        [--position-error 0.3] [--drones auto|N] [--time-limit 120] [--workers 2] [--doors-infer]
"""

from __future__ import annotations

import argparse
import time

from fleet.workers import Workers
from planner.floors.doors import infer_doors
from planner.floors.generated import office_building
from planner.floors.venues import read_building
from planner.levels.search import plan_building, summary_line
from planner.planning import PlanOptions
from planner.verifier.building import format_building_report, verify_building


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


if __name__ == "__main__":
    main()
