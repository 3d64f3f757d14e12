"""The geometry a large level's plan starts with, timed (CPU seconds): views (nominal and within a
position error) from random flyable points, the room structures (critical points and G_v), and
the guards the stair and lift landings need. A venue (IMDF, OSM XML) is read with inferred doors
(`--doors infer`) and what lies behind passages no drone passes left out (`--leave-out-closed`).

    python benchmarks/level_geometry.py VENUE_OR_FLOOR [--level NAME ...] [--views N] [--error M]
        [--no-structures] [--no-landings]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import shapely

from planner.composed.structures import room_structures
from planner.floors.building import level_floor
from planner.floors.doors import infer_doors
from planner.floors.floorplan import Floor, load_floor
from planner.floors.flyable import flyable_space, without_closed_parts
from planner.floors.venues import is_venue, read_building
from planner.levels.search import landing_guards, portals_of
from planner.planning import PlanOptions
from planner.search.space import Space


def _points(fly, n: int, seed: int = 1) -> list[tuple[float, float]]:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = fly.bounds
    out: list[tuple[float, float]] = []
    while len(out) < n:
        p = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
        if fly.contains(shapely.Point(p)):
            out.append(p)
    return out


def _cpu(fn):
    t0 = time.process_time()
    out = fn()
    return out, time.process_time() - t0


def level(name: str, floor: Floor, landings, args) -> None:
    fly = flyable_space(floor, 0.3).reachable
    pts = _points(fly, args.views)
    nominal, robust = Space(floor.polygon), Space(floor.polygon, None, args.error)
    _, t_nom = _cpu(lambda: [nominal.view(p) for p in pts])
    _, t_rob = _cpu(lambda: [robust.view(p) for p in pts])
    line = (
        f"{name}: {floor.polygon.area:.0f} m2, {len(floor.polygon.exterior.coords) - 1} outer vertices, "
        f"{len(floor.polygon.interiors)} holes; {args.views} views {t_nom / args.views * 1e3:.1f} ms each, "
        f"at M = {args.error:g} {t_rob / args.views * 1e3:.1f} ms each"
    )
    if not args.no_structures:
        fs, t = _cpu(lambda: room_structures(floor, 0.3, position_error_m=args.error))
        line += f"; room structures {t:.1f} s" + (
            "" if fs is None else f" ({len(fs.cps)} CP, {fs.gv.number_of_edges()} G_v edges)"
        )
    if landings and not args.no_landings:
        posts, t = _cpu(lambda: landing_guards(floor, landings, PlanOptions(position_error_m=args.error)))
        line += f"; {len(landings)} landings -> {len(posts)} guard posts in {t:.1f} s"
    print(line, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("floor")
    ap.add_argument("--level", action="append", help="only these levels (their names)")
    ap.add_argument("--views", type=int, default=30)
    ap.add_argument("--error", type=float, default=0.3, help="position error M for the robust views")
    ap.add_argument("--no-structures", action="store_true")
    ap.add_argument("--no-landings", action="store_true")
    args = ap.parse_args()
    if not is_venue(args.floor):
        level(args.floor, load_floor(args.floor), [], args)
        return
    building = infer_doors(read_building(args.floor))
    floors = {lv.id: without_closed_parts(level_floor(building, lv).floor, 0.3)[0] for lv in building.levels}
    portals = portals_of(building, floors)
    for lv in building.levels:
        if args.level and lv.name not in args.level:
            continue
        landings = [a.footprint for p in portals for a in p.landings if a.level == lv.id]
        level(f"level {lv.name}", floors[lv.id], landings, args)


if __name__ == "__main__":
    main()
