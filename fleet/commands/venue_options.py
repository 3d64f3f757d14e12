"""The options that read a building (IMDF, OSM indoor) where a floor is expected: `--level`,
`--doors infer`, `--door-width`."""

from __future__ import annotations

import argparse
import sys

from fleet.commands.arguments import number
from planner.errors import VenueError
from planner.floors.building import Building, level_floor
from planner.floors.doors import DOOR_M, infer_doors
from planner.floors.floorplan import Floor
from planner.floors.geodesy import GeoOrigin
from planner.floors.venues import read_building

_WIDTH = number("number of metres")


def add_venue_arguments(p: argparse.ArgumentParser, *, level: bool) -> None:
    """--doors infer and --door-width W; with `level`, --level ORDINAL too."""
    p.add_argument(
        "--doors",
        choices=["infer"],
        help="building data without openings: put a door in each wall a walkway shares with a room or another walkway",
    )
    p.add_argument(
        "--door-width",
        type=_WIDTH,
        default=DOOR_M,
        metavar="W",
        help=f"width of an inferred door in metres (default {DOOR_M})",
    )
    if level:
        p.add_argument("--level", type=int, metavar="ORDINAL", help="a building: the level to use (its ordinal)")


def opened_building(args: argparse.Namespace, building: Building) -> tuple[Building, dict[str, int] | None]:
    """The building with `--doors infer` applied, and the doors made by level id (None: not asked);
    data without openings and without the option is refused in one line."""
    if args.doors == "infer":
        opened = infer_doors(building, door_m=args.door_width)
        return opened, {lv.id: len(new.openings) - len(lv.openings) for lv, new in zip(building.levels, opened.levels)}
    if building.needs_openings:
        raise VenueError(f"{building.source}: the data has no openings (doors): give --doors infer to put them in")
    return building, None


def level_floor_of(args: argparse.Namespace, path: str, *, origin: GeoOrigin | None, simplify_m: float) -> Floor:
    """The Floor of `--level` of the building at `path`, saying on stderr what it made and left out."""
    building, made = opened_building(args, read_building(path, origin=origin, simplify_m=simplify_m))
    return chosen_level_floor(args, building, made, simplify_m=simplify_m)


def chosen_level_floor(
    args: argparse.Namespace, building: Building, made: dict[str, int] | None, *, simplify_m: float
) -> Floor:
    """The Floor of `--level` (of the one level there is, without it), saying what it made and left out."""
    path = building.source
    ordinals = [lv.ordinal for lv in building.levels]
    if args.level is None and len(ordinals) > 1:
        raise VenueError(f"{path}: {len(ordinals)} levels: choose one with --level ({', '.join(map(str, ordinals))})")
    chosen = [lv for lv in building.levels if args.level is None or lv.ordinal == args.level]
    if not chosen:
        raise VenueError(f"{path}: no level {args.level} (levels {', '.join(map(str, ordinals))})")
    level = chosen[0]
    lf = level_floor(building, level, simplify_m=simplify_m)
    if made is not None:
        print(f"note: level {level.ordinal}: {made[level.id]} doors inferred", file=sys.stderr)
    if lf.unreached:
        print(
            f"note: level {level.ordinal}: {len(lf.unreached)} units left out (no door into the floor)", file=sys.stderr
        )
    return lf.floor
