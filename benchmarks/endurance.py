"""Plans fitted to an endurance: a floor planned, then fitted to an endurance that is a fraction
of its longest flight (half by default), and verified.

    python benchmarks/endurance.py [FLOOR] [--rooms 96] [--drones N|auto] [--fraction 0.5]
        [--reserve 60] [--separation M] [--position-error 0.3] [--workers 2] [--seeds 5] [--fly SPEEDUP]

FLOOR (default: the generated 96-room corridor office, `planner.floors.generated`) is planned
as `fleet plan` would (one drone for the generated office), then `fit_endurance` cuts it for
endurance = fraction x its longest nominal flight, `--reserve` of it kept back, drones kept
`--separation` apart (default `planner.starts.min_gap`). Prints the plan's drones and longest
flight, then the fitted plan's drones, spares, reliefs by kind, longest flight, when the search
ends now (each swap on a leg delays it by 2 x separation / speed), the closest approach of any
two airborne drones (nominal timing), verified, and the seconds of planning, fitting and
verifying (`--seeds 0`: the nominal timing only, a sixth of the time). `--fly K`: then flies it live on mock
ArduCopters (one per drone, each at home on its waypoint 0, spares on their pad) K times
faster than real time, and prints the run's end, the journal's check and every flown swap's
gap between the relief's arrival at its stand-off and the relieved drone's departure (simulated
seconds), and the flown closest approach (a relieved drone counted until it leaves its post).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

from fleet.demo import DEMO_ORIGIN, demo_fleet
from fleet.manager.journal import read_flown
from fleet.manager.live import RunOptions, run_search
from fleet.workers import Workers
from missions.export import write_missions
from missions.mission import End
from planner.endurance import RESERVE_S, fit_endurance, flights_s
from planner.floors.floorplan import load_floor
from planner.floors.generated import corridor_office
from planner.plan_file import Endurance, Plan, write_plan
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan, verify_track_set


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("floor", nargs="?", help="floor file (default: the generated corridor office)")
    ap.add_argument("--rooms", type=int, default=96, help="rooms of the generated office (default 96)")
    ap.add_argument("--drones", default=None, help="N or auto (default: 1 for the generated office, else auto)")
    ap.add_argument("--fraction", type=float, default=0.5, help="endurance / longest flight (default 0.5)")
    ap.add_argument("--reserve", type=float, default=RESERVE_S, help=f"reserve in seconds (default {RESERVE_S:g})")
    ap.add_argument("--separation", type=float, default=None, help="metres between airborne drones")
    ap.add_argument("--position-error", type=float, default=0.3, help="M in metres (default 0.3)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=5, help="seeded timings verified besides the nominal one")
    ap.add_argument("--fly", type=float, metavar="K", help="then fly it on mock copters K times real time")
    args = ap.parse_args()
    floor = load_floor(args.floor) if args.floor else corridor_office(args.rooms)
    drones = args.drones or ("auto" if args.floor else "1")
    options = PlanOptions(
        drones=None if drones == "auto" else int(drones), position_error_m=args.position_error, time_limit_s=600.0
    )
    with Workers(args.workers) as pool:
        t0 = time.perf_counter()
        outcome = make_plan(floor, options, mapper=pool.map)
        t1 = time.perf_counter()
        plan = outcome.plan
        flights = flights_s(plan)
        longest_s = max(down - up for up, down in flights.values())
        end_s = max(down for _, down in flights.values())
        endurance = Endurance(args.fraction * longest_s, args.reserve)
        print(
            f"{floor.name}: {len(plan.drones)} drone(s), route {plan.stats['path_length_m']:.1f} m, longest flight "
            f"{longest_s:.1f} s, planned in {t1 - t0:.1f} s"
        )
        print(
            f"endurance {endurance.endurance_s:.1f} s ({args.fraction:g} x), reserve {args.reserve:g} s: "
            f"budget {endurance.budget_s:.1f} s per flight"
        )
        t2 = time.perf_counter()
        fitted = fit_endurance(plan, endurance, outcome.route.flyable, separation_m=args.separation)
        t3 = time.perf_counter()
        report = verify_plan(fitted, mapper=pool.map, seeds=tuple(range(args.seeds)))
        t4 = time.perf_counter()
    after = flights_s(fitted)
    kinds = Counter(r.kind.value for r in fitted.reliefs)
    sep = report.separation
    print(
        f"fitted: {len(fitted.drones)} drones ({len(plan.drones)} + {len(fitted.reliefs)} spares: "
        f"{kinds.get('guard', 0)} guard reliefs, {kinds.get('leg', 0)} legs), longest flight "
        f"{max(d - u for u, d in after.values()):.1f} s, search ends at {max(d for _, d in after.values()):.1f} s "
        f"(was {end_s:.1f} s), path {fitted.stats['path_length_m']:.1f} m"
    )
    gaps = [s.nominal_gap_s for s in report.swaps]
    print(
        f"verified {report.cleared} ({len(report.timings)} timings, cell {report.cell_m:g} m), swaps held "
        f"{sum(s.held for s in report.swaps)}/{len(report.swaps)}, nominal gap "
        f"{min(gaps, default=0):.2f}..{max(gaps, default=0):.2f} s, closest approach "
        f"{'-' if sep is None else f'{sep.distance_m:.2f} m ({sep.drones[0]}, {sep.drones[1]})'}"
    )
    print(f"seconds: plan {t1 - t0:.1f}, fit {t3 - t2:.2f}, verify {t4 - t3:.1f}")
    if args.fly:
        fly(replace(fitted, origin=DEMO_ORIGIN, stats={**fitted.stats, "verified": report.cleared}), args.fly)


def fly(plan: Plan, speedup: float) -> None:
    """Flies `plan` on mocks into a new temporary OUTDIR and prints what the journal says."""
    outdir = Path(tempfile.mkdtemp(prefix="labyrinth-endurance-"))
    write_plan(plan, outdir / "plan.json")
    write_missions(plan, outdir)
    t0 = time.perf_counter()
    with demo_fleet(plan, outdir, speedup=speedup, ardupilot=None, show=lambda _: None) as targets:
        outcome = run_search(outdir, targets, RunOptions(end=End.LAND, timeout_s=3600.0), show=lambda _: None)
    t1 = time.perf_counter()
    flown = read_flown(outdir / "run.jsonl")
    report = verify_track_set(flown)
    t2 = time.perf_counter()
    gaps = ", ".join(f"{s.relieved}->{s.relief} {s.nominal_gap_s * speedup:.1f} s" for s in report.swaps)
    search = "-" if outcome.search_s is None else f"{outcome.search_s * speedup:.0f} s"
    print(
        f"flown on mocks at {speedup:g}x: {outcome.phase.value}, search {search} (simulated), journal verified "
        f"{report.cleared}, swaps held {sum(s.held for s in report.swaps)}/{len(report.swaps)} ({gaps}), closest "
        f"approach {'-' if report.separation is None else f'{report.separation.distance_m:.2f} m'}; "
        f"seconds: flight {t1 - t0:.0f}, journal check {t2 - t1:.0f}; {outdir}"
    )


if __name__ == "__main__":
    main()
