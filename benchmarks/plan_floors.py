"""Plan (and verify) every floor in a folder; print per-floor results and a summary.

    python benchmarks/plan_floors.py [FOLDER ...] [--time-limit S] [--limit N] [--no-verify] [--recontamination]
    python benchmarks/plan_floors.py [FOLDER ...] --drones auto|N [...]
    python benchmarks/plan_floors.py [FOLDER ...] --sensor-range [M ...] [...]

FOLDER defaults to ../shared/floorplans/houseexpo. Targets (2 cores): median planning time
<= 1 s, p95 <= 10 s, no floor over 60 s, and every plan called clearing verifies.
With --drones (the team planner): per floor the drones used, the lower bound, the static-cover
bound, planning time, metres flown, makespan, verified, and whether a smaller team was ruled out or only not
found; per floor set, how many team floors (2 or more drones) are at the lower bound and the
drones above it (median, max). Targets: every floor planned and verified, drones used at most
half the static-cover bound in median, median planning time <= 2 s, p95 <= 20 s.
--recontamination also counts, among one-drone plans of 3 or more waypoints, those the search
finds no more once moves that recontaminate a cleared area are pruned.
--sensor-range plans teams (--drones, default auto) for each sensor range given in metres
("unlimited" for none; with no value: unlimited, 8, 4 and 2), FOLDER defaulting to
../shared/floorplans/houseexpo and ../shared/floorplans/generated: per floor and range the
drones, the lower bound (with the range bound of `line_sweep`), the static cover at that range,
metres flown, planning time (wall and CPU: the CPU time is steadier on a shared machine) and
verified at that range; per floor set and range the medians, the floors above their static
cover (there should be none) and how many verified.
Targets on HouseExpo at 4 m: median planning time <= 3 s, every floor that has a plan verified.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from planner.errors import NoPlanError, PlannerError, PlanningTimeout
from planner.floors.floorplan import load_floor
from planner.planning import PlanOptions, PlanOutcome, make_plan
from planner.search.space import Space
from planner.search.surveillance import SurveillanceGraph, search
from planner.single_drone import SingleDronePlan
from planner.verifier import verify_plan


def percentile(values: list[float], q: float) -> float:
    values = sorted(values)
    if not values:
        return float("nan")
    k = min(len(values) - 1, max(0, round(q * (len(values) - 1))))
    return values[k]


def print_times(times: list[float]) -> None:
    print(
        f"planning time s: median {statistics.median(times):.3f}, p95 {percentile(times, 0.95):.3f}, "
        f"max {max(times):.3f}"
    )


SHARED_FLOORS = Path(__file__).resolve().parents[1] / ".." / "shared" / "floorplans"


def floor_files(args) -> list[Path]:
    files = []
    default = ["houseexpo", "generated"] if args.sensor_range is not None else ["houseexpo"]
    for folder in args.folders or [str(SHARED_FLOORS / name) for name in default]:
        found = sorted(p for p in Path(folder).glob("*.json") if not p.name.endswith(".plan.json"))  # witnesses
        files += found[: args.limit] if args.limit else found
    return files


def timed_plan(path: Path, options: PlanOptions) -> tuple[str, PlanOutcome | None, float]:
    """("ok" | "no-plan" | "timeout" | "error", the outcome, planning seconds) for one floor."""
    floor = load_floor(path)
    t0 = time.perf_counter()
    try:
        return "ok", make_plan(floor, options), time.perf_counter() - t0
    except NoPlanError:
        result = "no-plan"
    except PlanningTimeout:
        result = "timeout"
    except PlannerError as exc:
        result = "error"
        print(f"  {path.name}: {exc}", file=sys.stderr)
    return result, None, time.perf_counter() - t0


def needs_recontamination(outcome: PlanOutcome) -> bool:
    """True when the pruned search (no move may recontaminate a cleared area) finds no plan."""
    route = outcome.route
    gs = SurveillanceGraph(Space(outcome.plan.environment.polygon), route.gv)
    try:
        search(gs, list(route.gv.nodes), prune_recontamination=True)
    except NoPlanError:
        return True
    return False


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="*", default=None)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--limit", type=int, default=0, help="only the first N floors of each folder")
    ap.add_argument("--no-verify", action="store_true")
    ap.add_argument("--drones", help="auto or N: plan teams (see team_main)")
    ap.add_argument("--recontamination", action="store_true", help="count plans that need recontamination")
    ap.add_argument("--sensor-range", nargs="*", metavar="M", help="plan at each range (see range_main)")
    args = ap.parse_args()
    if args.sensor_range is not None:
        return range_main(args)
    if args.drones is not None:
        return team_main(args)
    rows, outcomes = [], []
    print(f"{'floor':<36} {'result':<10} {'plan_s':>7} {'path_m':>7} {'verify_s':>8} verified")
    for f in floor_files(args):
        result, outcome, plan_s = timed_plan(f, PlanOptions(time_limit_s=args.time_limit))
        result = "solved" if result == "ok" else result
        verified, path_m, vt = None, float("nan"), float("nan")
        if outcome is not None:
            path_m = outcome.plan.stats["path_length_m"]
            if not args.no_verify:
                t1 = time.perf_counter()
                verified = verify_plan(outcome.plan).cleared
                vt = time.perf_counter() - t1
        rows.append((f.stem, result, plan_s, path_m, vt, verified))
        if outcome is not None:
            outcomes.append(outcome)
        print(f"{f.stem[:36]:<36} {result:<10} {plan_s:7.2f} {path_m:7.2f} {vt:8.2f} {verified}", flush=True)
    times = [r[2] for r in rows]
    solved = [r for r in rows if r[1] == "solved"]
    print()
    print(
        f"floors {len(rows)}: solved with one drone {len(solved)}, no single-drone plan "
        f"{sum(r[1] == 'no-plan' for r in rows)}, timeout {sum(r[1] == 'timeout' for r in rows)}, "
        f"error {sum(r[1] == 'error' for r in rows)}"
    )
    print_times(times)
    if not args.no_verify:
        bad = [r[0] for r in solved if not r[5]]
        vts = [r[4] for r in solved]
        print(
            f"verified {len(solved) - len(bad)}/{len(solved)} solved plans"
            + (f"; FAILED: {', '.join(bad)}" if bad else "")
            + (f"; verify time s median {statistics.median(vts):.3f} max {max(vts):.3f}" if vts else "")
        )
    if args.recontamination:
        counted = [
            needs_recontamination(o)
            for o in outcomes
            if isinstance(o.route, SingleDronePlan) and len(o.route.waypoints) >= 3
        ]
        print(f"recontamination needed: {sum(counted)} of {len(counted)} one-drone plans with 3+ waypoints")
    lengths = [r[3] for r in solved]
    if lengths:
        print(f"path length m (solved): median {statistics.median(lengths):.2f}, max {max(lengths):.2f}")
    return 0


def print_lower_bound(name: str, planned: list) -> None:
    """How close the team floors (planned with 2 or more drones) of one floor set come to the
    lower bound: how many are at it, and the drones above it (median and maximum)."""
    team = [r for r in planned if r[2] > 1]
    above = [r[2] - r[3] for r in team]
    print(
        f"floor set {name}: {sum(a == 0 for a in above)} of {len(team)} team floors at the lower bound; "
        f"drones above it: median {statistics.median(above) if above else 0:g}, max {max(above, default=0)}"
    )


def team_main(args) -> int:
    """The multi-drone case: fewest drones the team planner reaches (at most N)."""
    drones = None if args.drones == "auto" else int(args.drones)
    rows = []
    print(
        f"{'floor':<36} {'result':<9} {'drones':>6} {'lower':>5} {'cover':>5} {'method':<13} "
        f"{'plan_s':>7} {'path_m':>7} {'makespan_s':>10} verified  smaller team"
    )
    for f in floor_files(args):
        result, outcome, plan_s = timed_plan(f, PlanOptions(drones=drones, time_limit_s=args.time_limit))
        result = "planned" if result == "ok" else result
        n = lower = cover = None
        method, path_m, makespan, verified, smaller = "-", float("nan"), float("nan"), None, ""
        if outcome is not None:
            s = outcome.plan.stats
            n, lower, cover = s["drones"], s["drones_lower_bound"], s["drones_static_cover"]
            method, path_m, makespan = s["method"], s["path_length_m"], s["makespan_s"]
            smaller = outcome.route.smaller_team.verdict
            if not args.no_verify:
                verified = verify_plan(outcome.plan).cleared
        rows.append((f.stem, result, n, lower, cover, method, plan_s, makespan, verified, f.parent))
        print(
            f"{f.stem[:36]:<36} {result:<9} {n or '-':>6} {lower or '-':>5} {cover or '-':>5} {method:<13} "
            f"{plan_s:7.2f} {path_m:7.1f} {makespan:10.1f} {str(verified):<9} {smaller}",
            flush=True,
        )
    planned = [r for r in rows if r[1] == "planned"]
    times = [r[6] for r in rows]
    print()
    print(
        f"floors {len(rows)}: planned {len(planned)}, no-plan {sum(r[1] == 'no-plan' for r in rows)}, "
        f"timeout {sum(r[1] == 'timeout' for r in rows)}, error {sum(r[1] == 'error' for r in rows)}"
    )
    if planned:
        ratio = [r[2] / r[4] for r in planned]
        by_method = {m: sum(r[5] == m for r in planned) for m in sorted({r[5] for r in planned})}
        print(
            f"drones used: median {statistics.median(r[2] for r in planned)}, max {max(r[2] for r in planned)}; "
            f"static cover: median {statistics.median(r[4] for r in planned)}, max {max(r[4] for r in planned)}; "
            f"used/cover median {statistics.median(ratio):.2f}; by method {by_method}"
        )
    for folder in sorted({r[9] for r in rows}):
        print_lower_bound(str(folder), [r for r in planned if r[9] == folder])
    print_times(times)
    if not args.no_verify:
        bad = [r[0] for r in planned if not r[8]]
        print(
            f"verified {len(planned) - len(bad)}/{len(planned)} plans" + (f"; FAILED: {', '.join(bad)}" if bad else "")
        )
    return 0


def ranges_of(values: list[str]) -> list[float | None]:
    if not values:
        return [None, 8.0, 4.0, 2.0]
    return [None if v == "unlimited" else float(v) for v in values]


def range_main(args) -> int:
    """Teams at each sensor range: per floor and range, then per floor set and range."""
    drones = None if args.drones in (None, "auto") else int(args.drones)
    ranges = ranges_of(args.sensor_range)
    files = floor_files(args)
    rows = []
    print(
        f"{'floor':<36} {'range':>9} {'result':<9} {'drones':>6} {'lower':>5} {'cover':>5} {'method':<18} "
        f"{'route_m':>7} {'plan_s':>7} {'cpu_s':>7} verified"
    )
    for f in files:
        for rng in ranges:
            options = PlanOptions(drones=drones, time_limit_s=args.time_limit, sensor_range_m=rng)
            cpu0 = time.process_time()
            result, outcome, plan_s = timed_plan(f, options)
            cpu_s = time.process_time() - cpu0
            n = cover = lower = None
            method, route_m, verified = "-", float("nan"), None
            if outcome is not None:
                s = outcome.plan.stats
                n, cover, route_m = s["drones"], s.get("drones_static_cover", 1), s["path_length_m"]
                lower = s.get("drones_lower_bound", 1)
                method = s.get("method", "single drone")
                if not args.no_verify:
                    verified = verify_plan(outcome.plan).cleared
            name = "unlimited" if rng is None else f"{rng:g} m"
            rows.append((f.parent.name, name, result, n, cover, route_m, plan_s, cpu_s, verified))
            print(
                f"{f.stem[:36]:<36} {name:>9} {result:<9} {n or '-':>6} {lower or '-':>5} {cover or '-':>5} "
                f"{method[:18]:<18} "
                f"{route_m:7.1f} {plan_s:7.2f} {cpu_s:7.2f} {verified}",
                flush=True,
            )
    print()
    for folder in sorted({r[0] for r in rows}):
        for rng in ranges:
            name = "unlimited" if rng is None else f"{rng:g} m"
            mine = [r for r in rows if r[0] == folder and r[1] == name]
            ok = [r for r in mine if r[2] == "ok"]
            line = f"{folder} at {name}: {len(ok)}/{len(mine)} planned"
            if ok:
                line += (
                    f"; drones median {statistics.median(r[3] for r in ok):g} max {max(r[3] for r in ok)}, "
                    f"static cover median {statistics.median(r[4] for r in ok):g}, "
                    f"above the cover {sum(r[3] > r[4] for r in ok)}; "
                    f"route m median {statistics.median(r[5] for r in ok):.1f}"
                )
            times = [r[6] for r in mine]
            cpus = [r[7] for r in mine]
            line += (
                f"; planning s median {statistics.median(times):.2f} p95 {percentile(times, 0.95):.2f} "
                f"max {max(times):.2f} (CPU median {statistics.median(cpus):.2f})"
            )
            if not args.no_verify:
                line += f"; verified {sum(bool(r[8]) for r in ok)}/{len(ok)}"
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
