"""The planner on office floors nobody tuned it on: each family x seed x M planned as `fleet plan` does.

    python benchmarks/layouts.py [--families F ...] [--seeds N] [--position-error M ...]
        [--time-limit S] [--drones auto|N] [--keep DIR]

Floors: planner.floors.offices (--families, default all; seeds 0 to N-1, default 3), simplified
by fleet plan's default 3 cm. Each is planned by `make_plan` (clearance 0.3 m, --drones default
auto, --time-limit default 60 s, --position-error default 0 and 0.3 m) and the plan checked by
`verify_plan`, as `fleet plan` does. Per floor: the outcome (verified; SELF-CHECK, exit 4: the
plan failed its own verification; no plan; timeout; TRACEBACK and the exception's type), drones,
lower bound, static cover, method and planning time; per family and M: floors, verified,
self-check failures, no plan, timeouts, tracebacks, floors at the lower bound, median and max
planning time. --keep DIR writes every floor that did not verify as DIR/FAMILY-SEED.json.
Targets (issue 23): 0 self-check failures, 0 tracebacks, median planning time <= 5 s.
"""

from __future__ import annotations

import argparse
import json
import signal
import statistics
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from planner.errors import NoPlanError, PlannerError, PlanningTimeout
from planner.floors.floorplan import SIMPLIFY_M, Floor, checked_floor
from planner.floors.flyable import CLEARANCE_M
from planner.floors.offices import FAMILIES, office_floor
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan

OUTCOMES = ("verified", "SELF-CHECK", "no-plan", "timeout", "TRACEBACK")


class HardLimit(Exception):
    """The plan and its check ran far past the time limit."""


@dataclass
class Result:
    outcome: str
    detail: str = ""
    drones: int | None = None
    lower_bound: int | None = None
    static_cover: int | None = None
    method: str = ""
    plan_s: float | None = None
    verify_s: float | None = None


def fleet_floor(family: str, seed: int) -> Floor:
    """The floor as `fleet plan` reads it from a file: simplified by its default tolerance."""
    f = office_floor(family, seed)
    return checked_floor(f.outer, f.holes, name=f.name, simplify_m=SIMPLIFY_M)


def _alarm(signum, frame):
    raise HardLimit


def run_one(floor: Floor, options: PlanOptions) -> Result:
    """Plan and verify `floor`; never raises (a crash is a TRACEBACK result)."""
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(int(4 * options.time_limit_s + 60))
    t0 = time.perf_counter()
    try:
        outcome = make_plan(floor, options)
        plan_s = time.perf_counter() - t0
        t1 = time.perf_counter()
        report = verify_plan(outcome.plan)
        s = outcome.plan.stats
        result = Result(
            "verified" if report.cleared else "SELF-CHECK",
            "" if report.cleared else _left(report),
            s.get("drones"),
            s.get("drones_lower_bound"),
            s.get("drones_static_cover"),
            str(s.get("method", "one drone")),
            plan_s,
            time.perf_counter() - t1,
        )
    except NoPlanError as exc:
        result = Result("no-plan", str(exc).splitlines()[0][:160])
    except PlanningTimeout as exc:
        result = Result("timeout", str(exc).splitlines()[0][:160])
    except HardLimit:
        result = Result("timeout", f"hard limit: still running after {4 * options.time_limit_s + 60:.0f} s")
    except PlannerError as exc:  # a one-line refusal (fleet plan's exit 1-3), not a crash
        result = Result("no-plan", f"{type(exc).__name__}: {str(exc).splitlines()[0][:160]}")
    except Exception as exc:  # noqa: BLE001 - counted, never fatal
        where = traceback.extract_tb(exc.__traceback__)[-1]
        result = Result(
            "TRACEBACK", f"{type(exc).__name__}: {str(exc)[:120]} at {Path(where.filename).name}:{where.lineno}"
        )
    finally:
        signal.alarm(0)
    if result.plan_s is None:
        result.plan_s = time.perf_counter() - t0
    return result


def _left(report) -> str:
    left_m2 = max((t.contaminated_area_m2 for t in report.timings), default=float("nan"))
    return f"{left_m2:.1f} m2 left" + ("; " + "; ".join(report.problems) if report.problems else "")


def _summary(family: str, m: str, results: list[Result]) -> str:
    counts = {k: sum(r.outcome == k for r in results) for k in OUTCOMES}
    times = [r.plan_s for r in results if r.outcome in ("verified", "SELF-CHECK") and r.plan_s is not None]
    at_bound = sum(r.outcome == "verified" and r.drones is not None and r.drones == r.lower_bound for r in results)
    above = [
        r.drones - r.lower_bound
        for r in results
        if r.outcome == "verified" and r.drones is not None and r.lower_bound is not None
    ]
    t = f"{statistics.median(times):6.1f} {max(times):6.1f}" if times else f"{'-':>6s} {'-':>6s}"
    return (
        f"{family:14s} {m:>4s} {len(results):3d} {counts['verified']:4d} {counts['SELF-CHECK']:5d} "
        f"{counts['no-plan']:5d} {counts['timeout']:5d} {counts['TRACEBACK']:5d} {at_bound:5d} "
        f"{(max(above) if above else 0):5d} {t}"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--position-error", type=float, nargs="+", default=[0.0, 0.3])
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--drones", default="auto", help="auto or N (as fleet plan --drones)")
    ap.add_argument("--keep", metavar="DIR", help="write floors that did not verify here")
    args = ap.parse_args(argv)
    drones = None if args.drones == "auto" else int(args.drones)
    table: dict[tuple[str, float], list[Result]] = {}
    print(
        f"{'floor':18s} {'M':>4s} {'outcome':10s} {'drones':>6s} {'lower':>5s} {'cover':>5s} {'plan s':>7s}  "
        "method / detail"
    )
    for family in args.families:
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            try:
                floor = fleet_floor(family, seed)
            except (ValueError, PlannerError) as exc:
                print(f"{family}-{seed}: no floor ({exc})")
                continue
            for error_m in args.position_error:
                options = PlanOptions(
                    drones=drones, clearance_m=CLEARANCE_M, time_limit_s=args.time_limit, position_error_m=error_m
                )
                r = run_one(floor, options)
                table.setdefault((family, error_m), []).append(r)
                cols = (r.drones, r.lower_bound, r.static_cover)
                nums = " ".join(f"{'-' if v is None else v:>{w}}" for v, w in zip(cols, (6, 5, 5)))
                print(
                    f"{floor.name:18s} {error_m:4g} {r.outcome:10s} {nums} {r.plan_s:7.1f}  {r.method} {r.detail}",
                    flush=True,
                )
                if args.keep and r.outcome != "verified":
                    Path(args.keep).mkdir(parents=True, exist_ok=True)
                    doc = {"name": floor.name, "units": "m", **floor.to_json()}
                    (Path(args.keep) / f"{floor.name}.json").write_text(json.dumps(doc) + "\n")
    print()
    print(
        f"{'family':14s} {'M':>4s} {'n':>3s} {'ver':>4s} {'self':>5s} {'noplan':>5s} {'tmo':>5s} {'tb':>5s} "
        f"{'at LB':>5s} {'>LB':>5s} {'med s':>6s} {'max s':>6s}"
    )
    for (family, error_m), results in table.items():
        print(_summary(family, f"{error_m:g}", results))
    everything = [r for rs in table.values() for r in rs]
    print(_summary("all", "all", everything))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
