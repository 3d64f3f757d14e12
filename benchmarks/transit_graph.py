"""How long the transit graph of a re-plan takes (`planner.floors.transit.TransitGraph`): built
once per re-plan, then one route per vehicle and slot.

    python benchmarks/transit_graph.py [--routes N] [--replan]

Per generated floor (corridor offices of 24, 48 with a loop, and 96 rooms; the 60 x 40 m
warehouse): corners joined, flights kept, the build's seconds and the mean milliseconds of a
route between random flyable points. `--replan` also times a whole re-plan of the 48-room loop
for 3 drones outside the live loop, as `fleet.manager.replanning` runs it: the plan, its
verification and the transit costs from three positions.
"""

from __future__ import annotations

import argparse
import random
import time

import shapely

from planner.floors.flyable import flyable_space
from planner.floors.generated import corridor_office, warehouse
from planner.floors.transit import TransitGraph


def random_points(flyable, n: int, seed: int) -> list[tuple[float, float]]:
    rng = random.Random(seed)
    x0, y0, x1, y1 = flyable.bounds
    inside = flyable.buffer(-0.05)
    out: list[tuple[float, float]] = []
    while len(out) < n:
        p = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        if inside.contains(shapely.Point(p)):
            out.append(p)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--routes", type=int, default=20, help="routes timed per floor")
    ap.add_argument("--replan", action="store_true", help="also time a whole re-plan of the 48-room loop")
    args = ap.parse_args()
    floors = [corridor_office(24), corridor_office(48, loop=True), corridor_office(96), warehouse()]
    print(f"{'floor':<22} {'corners':>7} {'flights':>7} {'build_s':>8} {'route_ms':>8}")
    for floor in floors:
        flyable = flyable_space(floor, 0.3).reachable
        t0 = time.perf_counter()
        graph = TransitGraph(flyable)
        build_s = time.perf_counter() - t0
        pts = random_points(flyable, 2 * args.routes, seed=7)
        t0 = time.perf_counter()
        for a, b in zip(pts[::2], pts[1::2]):
            graph.route(a, b)
        route_ms = 1000 * (time.perf_counter() - t0) / args.routes
        edges = graph.graph.number_of_edges()
        print(f"{floor.name:<22} {len(graph.corners):>7} {edges:>7} {build_s:8.2f} {route_ms:8.1f}")
    if args.replan:
        from planner.replan import plan_floor, transit_costs
        from planner.verifier import verify_plan

        floor = corridor_office(48, loop=True)
        t0 = time.perf_counter()
        planned = plan_floor(floor, max_drones=3, altitude_m=1.5, speed_m_s=1.0, time_limit_s=60.0)
        t1 = time.perf_counter()
        if isinstance(planned, str):
            print(f"re-plan of {floor.name}: no plan: {planned}")
            return 1
        cleared = verify_plan(planned.plan).cleared
        t2 = time.perf_counter()
        transit_costs(planned, {"a": (1.0, 1.0), "b": (60.0, 5.0), "c": (30.0, 3.0)})
        t3 = time.perf_counter()
        print(
            f"re-plan of {floor.name} for 3 drones: plan {t1 - t0:.2f} s ({planned.drones_needed} drones), "
            f"verify {t2 - t1:.2f} s (cleared {cleared}), transit costs {t3 - t2:.2f} s"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
