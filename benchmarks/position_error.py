"""What robustness to a position error costs, and whether perturbed plans still clear.

    python benchmarks/position_error.py [FOLDER] [--errors M ...] [--limit N] [--drones auto|N]
        [--time-limit S] [--trials K] [--seed S] [--seeds N] [--no-robust-check] [--move R]

FOLDER defaults to ../shared/floorplans; its houseexpo/, generated/ and witnesses/ JSON floors
are planned (a folder without those is planned as it is; --limit N: the first N of each). For
each M of --errors (default 0, 0.1 and 0.3 m) every floor is planned with
`PlanOptions(position_error_m=M)` and the plan checked by the verifier at its own M (robust,
unless --no-robust-check). Then, --trials times per plan (default 5, seeded from --seed),
every waypoint is moved by M (or by --move R: R = 0.3 shows what becomes of point plans) in a
uniformly random direction and the moved plan is checked by
the verifier at M = 0 (the nominal timing and --seeds seeded ones, default 5): a trial clears
when that check does. A moved waypoint must stay flyable (at least the plan's clearance from
the walls, as the verifier's model has it): a direction that leaves it closer is drawn again,
and a waypoint with no flyable direction in 64 draws stays where it is (counted as "stuck").
Moved legs may leave the free space; such a trial does not clear ("outside" counts them).

Per floor and M: drones, metres flown, planning time, robust check, trials cleared. Per M:
floors planned, drones (median), metres (median and total), planning time (median), the
share of trials that clear; against M = 0 on the floors planned at both: floors with at most
one drone more, extra drones and metres, the median planning-time ratio. Targets at M = 0.3
on ../shared/floorplans: 100 % of the trials clear, at most one drone more than at M = 0 on
90 % of the floors, median planning time at most 2x that of M = 0.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.errors import NoPlanError, PlannerError, PlanningTimeout
from planner.floors.floorplan import load_floor
from planner.plan_file import Plan
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan

SHARED_FLOORS = Path(__file__).resolve().parents[1] / ".." / "shared" / "floorplans"
SETS = ("houseexpo", "generated", "witnesses")
DRAWS = 64  # directions tried per waypoint before it stays put
FLYABLE_SLACK_M = 1e-3


@dataclasses.dataclass(frozen=True)
class Row:
    floor: str
    error_m: float
    result: str  # ok, no-plan, timeout, error
    drones: int = 0
    path_m: float = math.nan
    plan_s: float = math.nan
    robust: bool | None = None  # the plan verified at its own M
    cleared: int = 0
    trials: int = 0
    outside: int = 0
    stuck: int = 0


def floor_files(folder: Path, limit: int) -> list[Path]:
    folders = [folder / s for s in SETS if (folder / s).is_dir()] or [folder]
    out = []
    for f in folders:
        found = sorted(p for p in f.glob("*.json") if not p.name.endswith(".plan.json"))
        out += found[:limit] if limit else found
    return out


def perturbed(plan: Plan, error_m: float, rng: np.random.Generator) -> tuple[Plan, int]:
    """`plan` with every waypoint moved by error_m in a random flyable direction, and the
    number of waypoints left where they were (no flyable direction found)."""
    polygon = Polygon(plan.environment.outer, plan.environment.holes)
    boundary = polygon.boundary
    shapely.prepare(polygon)
    need = plan.clearance_m - FLYABLE_SLACK_M
    stuck = 0
    drones = []
    for d in plan.drones:
        moved = []
        for w in d.waypoints:
            angles = rng.uniform(0, 2 * math.pi, DRAWS)
            xs, ys = w.x + error_m * np.cos(angles), w.y + error_m * np.sin(angles)
            ok = shapely.contains_xy(polygon, xs, ys) & (shapely.distance(shapely.points(xs, ys), boundary) >= need)
            if ok.any():
                k = int(np.argmax(ok))
                moved.append(dataclasses.replace(w, x=float(xs[k]), y=float(ys[k])))
            else:
                stuck += 1
                moved.append(w)
        drones.append(dataclasses.replace(d, waypoints=tuple(moved)))
    return dataclasses.replace(plan, drones=tuple(drones), position_error_m=0.0), stuck


def run_floor(path: Path, error_m: float, args: argparse.Namespace, seeds: tuple[int, ...]) -> Row:
    floor = load_floor(path)
    drones = None if args.drones == "auto" else int(args.drones)
    options = PlanOptions(drones=drones, time_limit_s=args.time_limit, position_error_m=error_m)
    t0 = time.perf_counter()
    try:
        outcome = make_plan(floor, options)
    except NoPlanError:
        return Row(path.stem, error_m, "no-plan", plan_s=time.perf_counter() - t0)
    except PlanningTimeout:
        return Row(path.stem, error_m, "timeout", plan_s=time.perf_counter() - t0)
    except PlannerError as exc:
        print(f"  {path.name}: {exc}", file=sys.stderr)
        return Row(path.stem, error_m, "error", plan_s=time.perf_counter() - t0)
    plan_s = time.perf_counter() - t0
    plan = outcome.plan
    robust = None if args.no_robust_check else verify_plan(plan, seeds=seeds).cleared
    rng = np.random.default_rng([args.seed, int(round(error_m * 1000)), *path.stem.encode()])
    move_m = error_m if args.move is None else args.move
    trials = args.trials if move_m > 0 else 0
    cleared = outside = stuck = 0
    for _ in range(trials):
        moved, left = perturbed(plan, move_m, rng)
        stuck += left
        report = verify_plan(moved, seeds=seeds, position_error_m=0.0)
        cleared += report.cleared
        outside += bool(report.problems) and not report.deadlock
    return Row(
        path.stem,
        error_m,
        "ok",
        len(plan.drones),
        sum(d.path_length_m for d in plan.drones),
        plan_s,
        robust,
        cleared,
        trials,
        outside,
        stuck,
    )


def summarise(rows: list[Row], errors: list[float]) -> None:
    base = {r.floor: r for r in rows if r.error_m == 0 and r.result == "ok"}
    for m in errors:
        mine = [r for r in rows if r.error_m == m]
        ok = [r for r in mine if r.result == "ok"]
        line = f"M = {m:g} m: {len(ok)}/{len(mine)} floors planned"
        if ok:
            line += (
                f"; drones median {statistics.median(r.drones for r in ok):g}, "
                f"metres median {statistics.median(r.path_m for r in ok):.1f} (total {sum(r.path_m for r in ok):.1f}), "
                f"planning s median {statistics.median(r.plan_s for r in ok):.2f}"
            )
            robust = [r.robust for r in ok if r.robust is not None]
            if robust:
                line += f"; verified at M {sum(robust)}/{len(robust)}"
            trials = sum(r.trials for r in ok)
            if trials:
                cleared = sum(r.cleared for r in ok)
                line += (
                    f"; perturbed trials cleared {cleared}/{trials} ({100 * cleared / trials:.0f} %), "
                    f"{sum(r.outside for r in ok)} left the free space, {sum(r.stuck for r in ok)} waypoints stuck"
                )
        print(line)
        both = [(base[r.floor], r) for r in ok if r.floor in base]
        if m > 0 and both:
            within = sum(r.drones <= b.drones + 1 for b, r in both)
            ratio = statistics.median(r.plan_s / b.plan_s for b, r in both if b.plan_s > 0)
            print(
                f"  against M = 0 on {len(both)} floors: at most one drone more on {within} "
                f"({100 * within / len(both):.0f} %), drones {sum(r.drones - b.drones for b, r in both):+d} in all, "
                f"metres {sum(r.path_m - b.path_m for b, r in both):+.1f} in all "
                f"({statistics.median(r.path_m - b.path_m for b, r in both):+.1f} median), "
                f"planning time ratio median {ratio:.2f}"
            )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", nargs="?", type=Path, default=SHARED_FLOORS)
    ap.add_argument("--errors", type=float, nargs="+", default=[0.0, 0.1, 0.3], metavar="M")
    ap.add_argument("--limit", type=int, default=0, help="only the first N floors of each floor set")
    ap.add_argument("--drones", default="auto", help="auto (default: the team planner's fewest) or N")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--trials", type=int, default=5, help="perturbed trials per plan (at least 5)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=5, help="seeded timings per verification besides the nominal one")
    ap.add_argument("--no-robust-check", action="store_true", help="do not verify each plan at its own M")
    ap.add_argument(
        "--move", type=float, metavar="R", help="move every plan's waypoints by R (default: by the plan's own M)"
    )
    args = ap.parse_args()
    if args.trials < 5:
        ap.error(f"--trials must be at least 5, not {args.trials}")
    if args.move is not None and not (math.isfinite(args.move) and args.move >= 0):
        ap.error("--move must be a finite number >= 0")
    if any(not (math.isfinite(m) and m >= 0) for m in args.errors):
        ap.error("--errors must be finite numbers >= 0")
    seeds = tuple(range(args.seeds))
    errors = sorted(set(args.errors))
    rows = []
    print(f"{'floor':<36} {'M_m':>5} {'result':<8} {'drones':>6} {'path_m':>7} {'plan_s':>7} {'robust':<6} trials")
    for path in floor_files(args.folder, args.limit):
        for m in errors:
            r = run_floor(path, m, args, seeds)
            rows.append(r)
            trials = f"{r.cleared}/{r.trials}" if r.trials else "-"
            if r.outside or r.stuck:
                trials += f" (outside {r.outside}, stuck {r.stuck})"
            print(
                f"{r.floor[:36]:<36} {m:5.2f} {r.result:<8} {r.drones or '-':>6} {r.path_m:7.1f} {r.plan_s:7.2f} "
                f"{str(r.robust):<6} {trials}",
                flush=True,
            )
    print()
    summarise(rows, errors)
    return 0


if __name__ == "__main__":
    sys.exit(main())
