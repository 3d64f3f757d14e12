"""The long fuzzing run: the suite's fuzz tests with many random examples (hypothesis profile
"long"), printing how many cases each ran and what they found, and the dense grid of starts
over the catalogue floors (every plan must verify).

    python tests/fuzz/run_fuzz.py [--examples N] [--starts GRID_M] [--only mavlink|floors|starts]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


def fuzz(examples: int, which: list[str]) -> int:
    os.environ["LABYRINTH_FUZZ_PROFILE"] = "long"
    os.environ["LABYRINTH_FUZZ_EXAMPLES"] = str(examples)
    files = [str(HERE / f"test_fuzz_{w}.py") for w in which]
    return pytest.main([*files, "-q", "-p", "no:cacheprovider", "--hypothesis-show-statistics"])


def starts(grid_m: float) -> int:
    sys.path.insert(0, str(HERE.parent / "planner"))
    from test_starts import flyable_starts

    from planner.errors import NoPlanError
    from planner.floors.catalogue import STANDARD_FLOORS
    from planner.planning import PlanOptions, make_plan
    from planner.verifier import verify_plan

    total = bad = 0
    for name, make in STANDARD_FLOORS.items():
        floor, t0, n = make(), time.perf_counter(), 0
        for start in flyable_starts(floor, grid_m):
            n += 1
            try:
                outcome = make_plan(floor, PlanOptions(drones=None, start=start, time_limit_s=120.0))
            except NoPlanError as exc:
                print(f"  {name} from {start[0]:.2f},{start[1]:.2f}: no plan ({exc})")
                continue
            if not verify_plan(outcome.plan, seeds=(0,)).cleared:
                bad += 1
                print(f"  FAIL {name} from {start[0]:.2f},{start[1]:.2f}: the plan does not verify")
        total += n
        print(f"{name}: {n} starts in {time.perf_counter() - t0:.0f} s", flush=True)
    print(f"starts: {total} plans, {bad} failed verification")
    return int(bad > 0)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--examples", type=int, default=2000, help="hypothesis examples per fuzz test (default 2000)")
    p.add_argument("--starts", type=float, default=0.5, metavar="GRID_M", help="grid of starts (default 0.5 m)")
    p.add_argument("--only", choices=["mavlink", "floors", "starts"], action="append")
    args = p.parse_args()
    which = args.only or ["mavlink", "floors", "starts"]
    sys.path.insert(0, str(HERE))
    codes = []
    fuzzed = [w for w in which if w != "starts"]
    if fuzzed:
        codes.append(fuzz(args.examples, fuzzed))
    if "starts" in which:
        codes.append(starts(args.starts))
    return max(codes)


if __name__ == "__main__":
    sys.exit(main())
