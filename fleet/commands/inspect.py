"""`fleet inspect FLOOR`: validate a floor plan and summarise it, with the doors the clearance closes;
for a building (IMDF folder or zip, OSM indoor XML) its levels, units by category, openings and
connectors."""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

from fleet.commands.arguments import note_floor_units, number, origin_option
from fleet.commands.venue_options import add_venue_arguments, opened_building
from planner.floors.building import Building, level_floor
from planner.floors.floorplan import SIMPLIFY_M, Floor, load_floor, reflex_vertices
from planner.floors.flyable import CLEARANCE_M, FlyableSpace, flyable_space
from planner.floors.venues import is_venue, read_building

_METRES = number("number of metres", positive=False)


DESCRIPTION = (
    "Load FLOOR (local JSON in m/cm/mm, GeoJSON or WKT), clean and validate it, and print "
    "vertices, reflex vertices, holes, area, bounding box, origin and the doors closed by the "
    "drone clearance. A building (IMDF folder or zip, OSM indoor .osm/.xml or a folder of them): "
    "its levels, units by category, openings and connectors. Bad input: one line naming file, "
    "ring and vertex (or feature id); exit status 2."
)


def arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("floor", metavar="FLOOR", help="floor plan file, IMDF folder or zip, or OSM XML")
    add_venue_arguments(p, level=False)
    p.add_argument(
        "--levels-out",
        metavar="DIR",
        help="building: write each level's floor to DIR/level-ORDINAL.json (local JSON, metres)",
    )
    p.add_argument(
        "--clearance",
        type=_METRES,
        default=CLEARANCE_M,
        metavar="M",
        help=f"drone radius: the free space is eroded by it (default {CLEARANCE_M})",
    )
    p.add_argument(
        "--simplify",
        type=_METRES,
        default=SIMPLIFY_M,
        metavar="M",
        help=f"simplification tolerance, 0 for none (default {SIMPLIFY_M})",
    )
    p.add_argument(
        "--origin",
        metavar="LAT,LON[,ALT]",
        help="WGS84 origin of the local frame (GeoJSON default: the floor's centroid)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")


def summary(floor: Floor, unsimplified: Floor, space: FlyableSpace, simplify_m: float) -> dict:
    """The facts `fleet inspect` prints, as plain data."""
    x0, y0, x1, y1 = floor.polygon.bounds
    return {
        "name": floor.name,
        "vertices": len(floor.outer) + sum(len(h) for h in floor.holes),
        "vertices_unsimplified": len(unsimplified.outer) + sum(len(h) for h in unsimplified.holes),
        "reflex": len(reflex_vertices(floor)),
        "reflex_unsimplified": len(reflex_vertices(unsimplified)),
        "simplify_m": simplify_m,
        "holes": len(floor.holes),
        "area_m2": floor.polygon.area,
        "bbox_m": [x0, y0, x1, y1],
        "origin": floor.origin.to_json() if floor.origin else None,
        "clearance_m": space.clearance_m,
        "flyable_m2": space.geometry.area,
        "flyable_components": len(space.components),
        "closed": list(space.report()),
    }


def run(args: argparse.Namespace) -> int:
    origin = origin_option(args.origin)
    if is_venue(args.floor):
        return run_building(args, read_building(args.floor, origin=origin, simplify_m=args.simplify))
    floor = load_floor(args.floor, origin=origin, simplify_m=args.simplify)
    unsimplified = load_floor(args.floor, origin=origin, simplify_m=0.0) if args.simplify else floor
    note_floor_units(args.floor)
    s = summary(floor, unsimplified, flyable_space(floor, args.clearance), args.simplify)
    if args.json:
        print(json.dumps(s))
        return 0
    x0, y0, x1, y1 = s["bbox_m"]
    o = s["origin"]
    print(f"floor      {args.floor} ({s['name']}): valid")
    print(f"vertices   {s['vertices']} ({s['vertices_unsimplified']} before --simplify {args.simplify:g} m)")
    print(f"reflex     {s['reflex']} ({s['reflex_unsimplified']} before --simplify)")
    print(f"holes      {s['holes']}")
    print(f"area       {s['area_m2']:.2f} m2")
    print(f"bbox       x {x0:.2f} .. {x1:.2f}, y {y0:.2f} .. {y1:.2f} m ({x1 - x0:.2f} x {y1 - y0:.2f} m)")
    where = f"lat {o['lat']:.7f}, lon {o['lon']:.7f}, alt {o['alt']:g} m" if o else "none (local metres)"
    print(f"origin     {where}")
    print(
        f"flyable    {s['flyable_m2']:.2f} m2 in {s['flyable_components']} part(s) at clearance {s['clearance_m']:g} m"
    )
    print(f"closed     {'none' if not s['closed'] else len(s['closed'])}")
    for line in s["closed"]:
        print(f"  {line}")
    return 0


def building_summary(building: Building, made: dict[str, int] | None, *, simplify_m: float) -> dict:
    """The facts `fleet inspect` prints for a building, as plain data; `made`: doors inferred by level."""
    levels = []
    for lv in building.levels:
        lf = level_floor(building, lv, simplify_m=simplify_m)
        levels.append(
            {
                "id": lv.id,
                "ordinal": lv.ordinal,
                "name": lv.name,
                "elevation_m": lv.elevation_m,
                "units": _by_category({(u.id, u.category) for u in lv.units}),
                "openings": sum(not o.inferred for o in lv.openings),
                "doors_inferred": (made or {}).get(lv.id, 0),
                "fixtures": len(lv.fixtures),
                "floor_m2": lf.floor.polygon.area,
                "floor_holes": len(lf.floor.holes),
                "units_unreached": list(lf.unreached),
            }
        )
    return {
        "building": building.name,
        "source": building.source,
        "origin": building.origin.to_json() if building.origin else None,
        "levels": levels,
        "units": _by_category({(u.level_id + "/" + u.id, u.category) for lv in building.levels for u in lv.units}),
        "openings": sum(lv["openings"] for lv in levels),
        "doors_inferred": None if made is None else sum(made.values()),
        "connectors": [
            {
                "id": c.id,
                "category": c.category,
                "levels": [building.level(i).name for i in c.level_ids],
                "units": list(c.unit_ids),
                "inferred": c.inferred,
            }
            for c in building.connectors
        ],
    }


def _by_category(units: set[tuple[str, str]]) -> dict[str, int]:
    """Unit counts by category (a unit in several parts counted once), most first."""
    return dict(sorted(Counter(c for _, c in units).items(), key=lambda kv: (-kv[1], kv[0])))


def run_building(args: argparse.Namespace, building: Building) -> int:
    building, made = opened_building(args, building)
    s = building_summary(building, made, simplify_m=args.simplify)
    if args.levels_out:
        out = Path(args.levels_out)
        out.mkdir(parents=True, exist_ok=True)
        for lv in building.levels:
            floor = level_floor(building, lv, simplify_m=args.simplify).floor
            (out / f"level-{lv.ordinal}.json").write_text(json.dumps({"units": "m", **floor.to_json()}))
    if args.json:
        print(json.dumps(s))
        return 0
    print(f"building   {s['source']} ({s['building']}): {len(s['levels'])} level(s)")
    for lv in s["levels"]:
        units = ", ".join(f"{k} {v}" for k, v in lv["units"].items())
        doors = f" + {lv['doors_inferred']} inferred" if made is not None else ""
        print(
            f"level      {lv['ordinal']} {lv['name']!r} at {lv['elevation_m']:g} m: {sum(lv['units'].values())} units "
            f"({units}); openings {lv['openings']}{doors}; floor {lv['floor_m2']:.1f} m2, {lv['floor_holes']} holes, "
            f"{len(lv['units_unreached'])} units left out"
        )
    print(f"units      {', '.join(f'{k} {v}' for k, v in s['units'].items())}")
    inferred = "" if made is None else f"; {s['doors_inferred']} doors inferred ({args.door_width:g} m wide)"
    print(f"openings   {s['openings']} in the data{inferred}")
    by_kind = Counter(c["category"] for c in s["connectors"])
    print(f"connectors {len(s['connectors'])} ({', '.join(f'{k} {v}' for k, v in by_kind.items()) or 'none'})")
    for c in s["connectors"]:
        how = ", from stacked footprints" if c["inferred"] else ""
        print(f"  {c['category']} {c['id']}: levels {' - '.join(c['levels'])}{how}")
    return 0
