"""`fleet inspect FLOOR`: validate a floor plan and summarise it, with the doors the clearance closes."""

from __future__ import annotations

import argparse
import json

from fleet.commands.arguments import note_floor_units, number, origin_option
from planner.floors.floorplan import SIMPLIFY_M, Floor, load_floor, reflex_vertices
from planner.floors.flyable import CLEARANCE_M, FlyableSpace, flyable_space

_METRES = number("number of metres", positive=False)


def register(subparsers, help_text: str) -> None:
    p = subparsers.add_parser(
        "inspect",
        help=help_text,
        description="Load FLOOR (local JSON in m/cm/mm, GeoJSON or WKT), clean and validate it, and print "
        "vertices, reflex vertices, holes, area, bounding box, origin and the doors closed by the "
        "drone clearance. Bad input: one line naming file, ring and vertex; exit status 2.",
    )
    p.add_argument("floor", metavar="FLOOR", help="floor plan file")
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
    p.set_defaults(run=run)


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
