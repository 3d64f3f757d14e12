"""Time `fleet verify` (the library call) on HouseExpo floors and a generated warehouse.

    python benchmarks/verify_plans.py [--limit N] [--houses DIR] [--warehouse FILE ...] [--seeds N]

HouseExpo (key "outer_simplified", else "outer"): per floor, a static drone at a
vertex-offset point, and a tour of up to 8 such points joined by straight flyable segments.
Warehouses: 2 and 3 static drones at corner offsets, then 3 drones each touring 3 corner
offsets (nominal + seeded timings). Prints per-floor figures and a summary.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import time
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from planner.floors.floorplan import Floor, floor_from_rings
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.verifier import verify_plan

ROOT = Path(__file__).resolve().parent.parent
HOUSES = ROOT.parent / "shared" / "floorplans" / "houseexpo"
GENERATED = ROOT.parent / "shared" / "floorplans" / "generated"
WAREHOUSES = [GENERATED / "warehouse-1-01.json", GENERATED / "warehouse-1-03.json"]
OFFSET_M = 0.3


def load(path: Path) -> Floor:
    data = json.loads(path.read_text())
    return floor_from_rings(data.get("outer_simplified") or data["outer"], data.get("holes", []), name=path.stem)


def vertex_offsets(poly: Polygon, offset_m: float = OFFSET_M) -> list[tuple[float, float]]:
    """Each outer vertex moved offset_m into the polygon along its bisector, where inside."""
    ring = np.asarray(poly.exterior.coords)[:-1]
    prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    a = (prev - ring) / np.linalg.norm(prev - ring, axis=1)[:, None]
    b = (nxt - ring) / np.linalg.norm(nxt - ring, axis=1)[:, None]
    bis = a + b
    norm = np.linalg.norm(bis, axis=1)
    bis = np.where(norm[:, None] > 1e-9, bis / np.maximum(norm, 1e-9)[:, None], np.column_stack((-a[:, 1], a[:, 0])))
    out = []
    for p, d in zip(ring, bis):
        for sign in (1, -1):
            q = p + sign * offset_m * d
            if poly.buffer(-0.05).contains(Point(q)):
                out.append((float(q[0]), float(q[1])))
                break
    return out


def tour(poly: Polygon, points: list[tuple[float, float]], stops: int = 8) -> list[tuple[float, float]]:
    """Greedy: from the first point, the nearest point joined by a segment inside the polygon."""
    path, left = [points[0]], points[1:]
    while left and len(path) < stops:
        here = path[-1]
        reach = [p for p in left if poly.covers(LineString([here, p]))]
        if not reach:
            break
        nxt = min(reach, key=lambda p: (p[0] - here[0]) ** 2 + (p[1] - here[1]) ** 2)
        path.append(nxt)
        left.remove(nxt)
    return path


def make_plan(floor: Floor, paths: list[list[tuple[float, float]]]) -> Plan:
    drones = tuple(DronePlan(f"d{i + 1}", tuple(Waypoint(x, y) for x, y in p)) for i, p in enumerate(paths))
    return Plan(environment=floor, drones=drones)


def timed(p: Plan, seeds: tuple[int, ...]):
    start = time.perf_counter()
    report = verify_plan(p, seeds=seeds)
    return report, time.perf_counter() - start


def summary(label: str, values: list[float]) -> str:
    v = sorted(values)
    p95 = v[min(len(v) - 1, int(0.95 * len(v)))]
    return f"{label}: n={len(v)} median {statistics.median(v):.3f} s, p95 {p95:.3f} s, max {v[-1]:.3f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=Path, default=HOUSES)
    ap.add_argument("--warehouse", type=Path, nargs="*", default=WAREHOUSES)
    ap.add_argument("--limit", type=int, default=None, help="first N HouseExpo floors only")
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    seeds = tuple(range(args.seeds))

    static_t, tour_t, skipped = [], [], 0
    files = sorted(args.houses.glob("*.json"))[: args.limit]
    print("floor  area_m2  cells  cell_m  static_s  cleared  tour_m  tour_s  samples")
    for f in files:
        floor = load(f)
        poly = Polygon(floor.outer, floor.holes)
        points = vertex_offsets(poly) if poly.is_valid else []
        if not points:
            skipped += 1
            continue
        static, dt_static = timed(make_plan(floor, [[points[0]]]), seeds)
        path = tour(poly, points)
        moving, dt_tour = timed(make_plan(floor, [path]), seeds)
        static_t.append(dt_static)
        tour_t.append(dt_tour)
        length = sum(shapely.distance(Point(a), Point(b)) for a, b in itertools.pairwise(path))
        print(
            f"{f.stem[:8]} {poly.area:7.1f} {static.cells:6d} {static.cell_m:6.3f} {dt_static:8.3f} "
            f"{static.cleared!s:>7} {length:7.1f} {dt_tour:7.3f} {moving.timings[0].samples:7d}"
        )
    print(summary("HouseExpo, 1 static drone", static_t))
    print(summary("HouseExpo, 1 drone touring up to 8 vertex offsets", tour_t))
    if skipped:
        print(f"skipped {skipped} floors (invalid polygon or no offset point)")

    for path in args.warehouse:
        warehouse(path, seeds)


def warehouse(path: Path, seeds: tuple[int, ...]) -> None:
    floor = load(path)
    poly = Polygon(floor.outer, floor.holes)
    corners = vertex_offsets(poly, 0.5)
    for drones in (2, 3):
        report, dt = timed(make_plan(floor, [[c] for c in corners[:drones]]), seeds)
        print(
            f"{path.name}: {poly.area:.0f} m2, {report.cells} cells of {report.cell_m} m, "
            f"{drones} static drones: {dt:.3f} s, cleared {report.cleared}"
        )
    # Three drones, each touring 3 corner offsets from its own starting corner.
    k = max(1, len(corners) // 3)
    paths = [tour(poly, corners[i * k :] + corners[: i * k], stops=3) for i in range(3)]
    report, dt = timed(make_plan(floor, paths), seeds)
    samples = sum(t.samples for t in report.timings)
    length = sum(LineString(p).length for p in paths if len(p) > 1)
    print(
        f"{path.name}: 3 drones flying {length:.0f} m in all, {len(report.timings)} timings, "
        f"{samples} samples: {dt:.3f} s, cleared {report.cleared}"
    )


if __name__ == "__main__":
    main()
