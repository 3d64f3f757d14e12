"""Whether the one-drone exact search is sound: every plan it returns must pass the verifier.

    python benchmarks/exact_sound.py [FOLDER] [--families F ...] [--seeds N] [--errors M ...]
        [--time-limit S] [--clearance M]

Without FOLDER the floors are the seeded simply connected families of
planner.floors.families (--families, default all; seeds 0 to N-1, default 10); with
FOLDER its *.json floors. For each M of --errors (default 0 and 0.3 m) every floor is planned
by `plan_exact` (nominal clearance for M, --time-limit S per plan, default 20 s) and the plan
checked by `verify_plan` at M. Per floor: the outcome (verified, FAILED with the area left, no
plan, timeout) and planning time; per M: floors, planned, verified, no plan, timeouts and the
median planning time of the plans.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from planner.budget import Budget
from planner.errors import NoPlanError, PlanningTimeout
from planner.floors.families import FAMILIES, simple_floor
from planner.floors.floorplan import Floor, load_floor
from planner.geometry.robust import nominal_clearance_m
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.single_drone import plan_exact
from planner.verifier import verify_plan


def floors(folder: str | None, families: list[str], seeds: int) -> list[Floor]:
    if folder is not None:
        return [load_floor(p) for p in sorted(Path(folder).glob("*.json"))]
    out = []
    for family in families:
        for seed in range(seeds):
            try:
                out.append(simple_floor(family, seed))
            except ValueError as exc:
                print(f"  skipped: {exc}")
    return out


def outcome(floor: Floor, error_m: float, clearance_m: float, limit_s: float) -> tuple[str, float | None]:
    """('verified' | 'FAILED ...' | 'no plan' | 'timeout', planning time of a plan)."""
    t0 = time.perf_counter()
    try:
        route = plan_exact(
            floor,
            clearance_m=nominal_clearance_m(clearance_m, error_m),
            budget=Budget(time.perf_counter, t0 + limit_s, limit_s),
            position_error_m=error_m,
        )
    except NoPlanError:
        return "no plan", None
    except PlanningTimeout:
        return "timeout", None
    plan_s = time.perf_counter() - t0
    waypoints = tuple(Waypoint(x, y) for x, y in route.waypoints)
    plan = Plan(environment=floor, drones=(DronePlan("d1", waypoints),), position_error_m=error_m)
    report = verify_plan(plan, seeds=())
    if report.cleared:
        return "verified", plan_s
    left_m2 = max((t.contaminated_area_m2 for t in report.timings), default=float("nan"))
    problems = "; ".join(report.problems)
    return f"FAILED {left_m2:.2f} m2 left{' ' + problems if problems else ''}", plan_s


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", nargs="?")
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--errors", type=float, nargs="+", default=[0.0, 0.3])
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--clearance", type=float, default=0.3)
    args = ap.parse_args(argv)
    todo = floors(args.folder, args.families, args.seeds)
    for error_m in args.errors:
        print(f"M = {error_m:g} m")
        counts: dict[str, int] = {}
        times: list[float] = []
        for floor in todo:
            result, plan_s = outcome(floor, error_m, args.clearance, args.time_limit)
            key = result.split()[0]
            counts[key] = counts.get(key, 0) + 1
            if plan_s is not None:
                times.append(plan_s)
            print(f"  {floor.name:24s} {result:40s} {'' if plan_s is None else f'{plan_s:.2f} s'}")
        planned = counts.get("verified", 0) + counts.get("FAILED", 0)
        median = f"{statistics.median(times):.2f} s" if times else "-"
        print(
            f"M = {error_m:g} m: {len(todo)} floors, {planned} planned, {counts.get('verified', 0)} verified, "
            f"{counts.get('no', 0)} no plan, {counts.get('timeout', 0)} timeouts; median planning time {median}"
        )


if __name__ == "__main__":
    main()
