"""How planning scales: generated corridor offices (8..128 rooms, with and without a corridor
loop) and a rack warehouse, each planned and verified in a fresh process; then the CLI's
start-up, a small house end to end, and the small-floor figures of `plan_floors.py`.

    python benchmarks/plan_scale.py [FOLDER ...] [--sizes 8,16,24,48,96,128] [--loops 24,48]
        [--workers 1,2] [--exact-up-to 16] [--small-limit N] [--no-small]

Per floor: rooms, drones, planning and verification seconds (wall), peak memory (max RSS of the
process), route length, verified, and the growth exponent of the total time against the
previous size. Targets (issue 11, 2 cores): 96 rooms planned and verified <= 60 s, t(96)/t(24)
<= 6, the 48-room loop within the same limits, routes <= 1.15 x the exact search's where both
finish, the 60 x 40 m warehouse within 2 x 9 s with 2 drones, `fleet --help` <= 0.3 s, a
4-room house <= 1.0 s end to end, peak memory <= 2 GiB, every plan verified; >= 1.6 x speed-up
with 2 workers on 96 rooms. FOLDER (default ../shared/floorplans/houseexpo and .../generated)
are planned by `plan_floors.py` (one drone; team with --drones auto for generated/).
"""

from __future__ import annotations

import argparse
import compileall
import json
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT / ".." / "shared" / "floorplans"
HOUSE = ROOT / "examples" / "houseexpo" / "1dfb7bd5d9a447175a9719096fbacea7.json"
FLAT = ROOT / "examples" / "houseexpo" / "1f99717550c31ae321ca2313edceedcc.json"


def run_case(kind: str, size: int, workers: int, exact: bool) -> dict:
    """Plan and verify one generated floor in this process; a JSON-able row."""
    from fleet.workers import Workers
    from planner.floors.generated import corridor_office, warehouse
    from planner.planning import PlanOptions, make_plan
    from planner.single_drone import ComposedPlan, plan_exact
    from planner.verifier import verify_plan

    floor = warehouse() if kind == "warehouse" else corridor_office(size, loop=kind == "loop")
    drones = 1 if kind == "office" else None
    row: dict = {"floor": floor.name, "kind": kind, "rooms": size, "workers": workers}
    tour: list[float] = []  # the times of the composed tour's first and latest progress reports

    def progress(phase: str, done: int, total: int) -> None:
        now = time.perf_counter()
        tour[:] = [tour[0] if tour else now, now]

    with Workers(workers) as pool:
        t0 = time.perf_counter()
        options = PlanOptions(drones=drones, time_limit_s=600.0)
        outcome = make_plan(floor, options, mapper=pool.map, progress=progress)
        t1 = time.perf_counter()
        report = verify_plan(outcome.plan, mapper=pool.map)
        t2 = time.perf_counter()
    s = outcome.plan.stats
    row.update(
        plan_s=t1 - t0,
        verify_s=t2 - t1,
        drones=s["drones"],
        route_m=s["path_length_m"],
        method=s.get("method", "composed" if isinstance(outcome.route, ComposedPlan) else "exact"),
        verified=report.cleared,
        tour_s=tour[-1] - tour[0] if tour else 0.0,
    )
    if exact:
        t3 = time.perf_counter()
        row["exact_m"] = plan_exact(floor, budget=None).length_m
        row["exact_s"] = time.perf_counter() - t3
    row["peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def child(kind: str, size: int, workers: int, exact: bool) -> dict:
    cmd = [sys.executable, __file__, "--case", kind, str(size), str(workers)] + (["--exact"] if exact else [])
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        return {"floor": f"{kind}-{size}", "kind": kind, "rooms": size, "workers": workers, "error": done.stderr[-300:]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def print_rows(rows: list[dict]) -> None:
    print(
        f"{'floor':<22} {'workers':>7} {'drones':>6} {'method':<22} {'plan_s':>7} {'verify_s':>8} {'total_s':>7} "
        f"{'growth':>6} {'peak_MiB':>8} {'route_m':>8} {'exact_m':>8} {'ratio':>5} verified"
    )
    previous: dict[tuple[str, int], dict] = {}
    for r in rows:
        if "error" in r:
            print(f"{r['floor']:<22} {r['workers']:>7} ERROR {r['error']!r}")
            continue
        total = r["plan_s"] + r["verify_s"]
        prev = previous.get((r["kind"], r["workers"]))
        growth = (
            f"{math.log(total / (prev['plan_s'] + prev['verify_s'])) / math.log(r['rooms'] / prev['rooms']):6.2f}"
            if prev and r["rooms"] != prev["rooms"]
            else "     -"
        )
        previous[(r["kind"], r["workers"])] = r
        exact = f"{r['exact_m']:8.2f} {r['route_m'] / r['exact_m']:5.2f}" if "exact_m" in r else f"{'-':>8} {'-':>5}"
        print(
            f"{r['floor']:<22} {r['workers']:>7} {r['drones']:>6} {r['method'][:22]:<22} {r['plan_s']:7.2f} "
            f"{r['verify_s']:8.2f} {total:7.2f} {growth} {r['peak_mib']:8.0f} {r['route_m']:8.2f} {exact} "
            f"{r['verified']}",
            flush=True,
        )


def best_wall(cmd: list[str], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True, cwd=ROOT)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="*", default=[str(SHARED / "houseexpo"), str(SHARED / "generated")])
    ap.add_argument("--sizes", default="8,16,24,48,96,128", help="office sizes (rooms)")
    ap.add_argument("--loops", default="24,48", help="office sizes with a corridor loop (rooms, multiples of 4)")
    ap.add_argument("--workers", default="1,2", help="worker counts to run the offices with")
    ap.add_argument("--exact-up-to", type=int, default=16, help="also run the exact search up to this size")
    ap.add_argument("--small-limit", type=int, default=0, help="only the first N floors of each folder")
    ap.add_argument("--no-small", action="store_true", help="skip the small floors")
    ap.add_argument("--case", nargs=3, help=argparse.SUPPRESS)
    ap.add_argument("--exact", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        kind, size, workers = args.case
        print(json.dumps(run_case(kind, int(size), int(workers), args.exact)))
        return 0
    sizes = [int(s) for s in args.sizes.split(",") if s and int(s) > 0]
    loops = [int(s) for s in args.loops.split(",") if s and int(s) > 0]  # none: "" or 0
    workers = [int(w) for w in args.workers.split(",") if w]
    if any(n % 4 for n in loops):
        ap.error(f"--loops: corridor loops need a multiple of 4 rooms, not {args.loops}")
    rows = []
    for w in workers:
        rows += [child("office", n, w, exact=n <= args.exact_up_to and w == workers[0]) for n in sizes]
    print("offices (one straight 2 m corridor, 3.5 x 4 m rooms, 0.9 m doors, one drone):")
    print_rows(rows)
    by = {(r["rooms"], r["workers"]): r for r in rows if "error" not in r}
    if (96, 1) in by and (24, 1) in by:
        r96, r24 = by[(96, 1)], by[(24, 1)]
        ratio = (r96["plan_s"] + r96["verify_s"]) / (r24["plan_s"] + r24["verify_s"])
        plan_ratio = r96["plan_s"] / r24["plan_s"]
        print(f"t(96)/t(24): plan and verify {ratio:.2f}, planning alone {plan_ratio:.2f}")
    if (96, 1) in by and (96, 2) in by:
        a, b = by[(96, 1)], by[(96, 2)]
        print(
            f"96 rooms, 2 workers against 1: plan {a['plan_s'] / b['plan_s']:.2f} x, verify "
            f"{a['verify_s'] / b['verify_s']:.2f} x, total "
            f"{(a['plan_s'] + a['verify_s']) / (b['plan_s'] + b['verify_s']):.2f} x"
        )
        print(
            f"  serial: the composed tour and its route check, {a['tour_s']:.2f} of {a['plan_s']:.2f} s planning "
            f"with 1 worker, {b['tour_s']:.2f} of {b['plan_s']:.2f} s with 2 (each step of the check starts from "
            "the contamination the last one left, and the tour's next stop is chosen from it); the rooms' local "
            "plans, the stops' views and the verifier's samples run on the workers"
        )
    print()
    print("offices with a corridor loop (a hole: a team), and the 60 x 40 m warehouse with 20 racks:")
    print_rows([child("loop", n, workers[0], exact=False) for n in loops] + [child("warehouse", 20, workers[0], False)])
    print()
    # The CLI as a user runs it: `pip install` compiles the modules' bytecode; in a checkout where
    # Python may not write it (PYTHONDONTWRITEBYTECODE), every start would compile them again.
    for package in ("planner", "fleet", "missions", "mavlink_io"):
        compileall.compile_dir(ROOT / package, quiet=1)
    with tempfile.TemporaryDirectory() as tmp:
        fleet = [sys.executable, "-m", "fleet.cli"]
        print(f"fleet --help: {best_wall([*fleet, '--help'], 5):.3f} s wall (best of 5)")
        # a point plan, as the figure was first taken (at the default 0.3 m it has no one-drone plan)
        house = best_wall([*fleet, "plan", str(HOUSE), "-o", tmp, "--quiet", "--position-error", "0"], 3)
        print(f"fleet plan {HOUSE.name} (4 rooms, point plan), plan + verify + files: {house:.3f} s wall (best of 3)")
        flat = best_wall([*fleet, "plan", str(FLAT), "-o", tmp, "--quiet"], 3)
        print(f"fleet plan {FLAT.name} (2 rooms, at 0.3 m), plan + verify + files: {flat:.3f} s wall (best of 3)")
    if args.no_small:
        return 0
    for folder in args.folders:
        extra = ["--drones", "auto"] if Path(folder).name == "generated" else []
        limit = ["--limit", str(args.small_limit)] if args.small_limit else []
        print()
        print(f"small floors: plan_floors.py {folder} {' '.join(extra + limit)}")
        done = subprocess.run(
            [sys.executable, str(ROOT / "benchmarks" / "plan_floors.py"), folder, *extra, *limit],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        summary = done.stdout.split("\n\n", 1)[-1]  # the lines after the per-floor table
        print(summary.rstrip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
