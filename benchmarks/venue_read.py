"""Reading real buildings: levels, units, openings (inferred where the data has none), connectors,
read time, and each level's floor as a Floor (area, holes, units left out, doors the clearance closes).

With the IMDF venue and its OSM source (e.g. danielrotaermel/osmtoimdf, ODbL: `IMDFData/` and
`overpass-queries/osm-data/{level,unit}.xml` copied into one folder) it also says whether both give
the same levels and units.

    python benchmarks/venue_read.py IMDF_DIR_OR_ZIP [--osm OSM_FILE_OR_DIR] [--door-width 0.9]
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

from planner.floors.building import Building, level_floor
from planner.floors.doors import DOOR_M, infer_doors
from planner.floors.flyable import flyable_space
from planner.floors.venues import read_building


def units_by_level(b: Building) -> list[tuple[int, Counter]]:
    return [(lv.ordinal, Counter(c for _, c in {(u.id, u.category) for u in lv.units})) for lv in b.levels]


def report(path: str, door_m: float) -> Building:
    t0 = time.perf_counter()
    b = read_building(path)
    read_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    opened = infer_doors(b, door_m=door_m) if b.needs_openings else b
    doors_s = time.perf_counter() - t0
    units = sum(sum(c.values()) for _, c in units_by_level(b))
    print(f"{path}: {len(b.levels)} levels, {units} units, {len(b.connectors)} connectors, read {read_s:.2f} s")
    print(f"  openings in the data {sum(len(lv.openings) for lv in b.levels)}; inferred in {doors_s:.2f} s:")
    for lv, new in zip(b.levels, opened.levels):
        t0 = time.perf_counter()
        lf = level_floor(opened, new)
        space = flyable_space(lf.floor)
        floor_s = time.perf_counter() - t0
        print(
            f"  level {lv.ordinal}: {len(new.openings) - len(lv.openings)} doors, floor {lf.floor.polygon.area:.0f} m2 "
            f"{len(lf.floor.holes)} holes {len(lf.floor.outer) + sum(map(len, lf.floor.holes))} vertices, "
            f"{len(lf.unreached)} of {len(lv.units)} units left out, {len(space.report())} doors closed at "
            f"{space.clearance_m:g} m, {floor_s:.2f} s"
        )
    return b


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("venue")
    ap.add_argument("--osm")
    ap.add_argument("--door-width", type=float, default=DOOR_M)
    args = ap.parse_args()
    a = report(args.venue, args.door_width)
    if args.osm:
        b = report(args.osm, args.door_width)
        same = units_by_level(a) == units_by_level(b)
        print(f"same levels and units by category: {same}")


if __name__ == "__main__":
    main()
