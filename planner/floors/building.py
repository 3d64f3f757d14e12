"""Buildings of several levels: each level's units, openings and fixtures, and the connectors
(stairs, elevators) that join levels where their footprints are. All geometry in local metres.

`level_floor` turns a level into the `Floor` a search runs in: the walkable units, each shrunk by
half a wall, merged, with a gap cut through the wall at every opening and the fixtures (optionally)
taken out as occluders.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import shapely
from shapely.geometry import LineString, Polygon

from planner.errors import VenueError
from planner.floors.floorplan import SIMPLIFY_M, Floor, checked_floor
from planner.floors.geodesy import GeoOrigin

WALL_M = 0.2
"""Wall thickness between two units that share a boundary."""

GAP_M = 0.3
"""Two units closer than this share a wall (drawn data leaves gaps between neighbours)."""

LEVEL_HEIGHT_M = 3.5
"""Storey height: a level's elevation is its ordinal times this when the data gives none."""

NOT_WALKABLE = frozenset({"structure", "shaft", "opentobelow", "column", "void", "wall"})
"""Unit categories that are no free space."""

CONNECTOR_CATEGORIES = ("stairs", "elevator", "escalator", "ramp")


@dataclass(frozen=True)
class Unit:
    """One unit (room, walkway, stairs, ...) of one level."""

    id: str
    category: str
    level_id: str
    polygon: Polygon
    name: str | None = None

    @property
    def walkable(self) -> bool:
        return self.category not in NOT_WALKABLE


@dataclass(frozen=True)
class Opening:
    """A door or passage: a line along a unit boundary; `inferred` when we put it there."""

    id: str
    level_id: str
    line: LineString
    inferred: bool = False


@dataclass(frozen=True)
class Connector:
    """Stairs, an elevator, ...: joins `level_ids` (two or more), with its footprint on each."""

    id: str
    category: str
    level_ids: tuple[str, ...]
    unit_ids: tuple[str, ...]
    footprints: tuple[Polygon, ...]
    inferred: bool = False
    """Found from footprints stacked on neighbouring levels, not given by the data."""


@dataclass(frozen=True)
class Level:
    """One storey: `floor` is set when read from a one-level floor file (then used as is)."""

    id: str
    ordinal: int
    name: str
    elevation_m: float
    units: tuple[Unit, ...]
    openings: tuple[Opening, ...] = ()
    fixtures: tuple[Polygon, ...] = ()
    walls: tuple[Polygon, ...] = ()
    floor: Floor | None = None


@dataclass(frozen=True)
class Building:
    """Levels in ordinal order and the connectors between them."""

    name: str
    source: str
    levels: tuple[Level, ...]
    connectors: tuple[Connector, ...] = ()
    origin: GeoOrigin | None = None

    @property
    def needs_openings(self) -> bool:
        """Drawn from units but without a single opening: every room would be walled in."""
        drawn = [lv for lv in self.levels if lv.floor is None]
        return bool(drawn) and not any(lv.openings for lv in drawn)

    def level(self, level_id: str) -> Level:
        return next(lv for lv in self.levels if lv.id == level_id)


@dataclass(frozen=True)
class VenueFormat:
    """A source of buildings of levels (`planner.floors.venues.VENUES`): `claims(path)`
    whether it reads the file or folder, `read(path, origin=...)` the building there."""

    name: str
    claims: Callable[[Path], bool]
    read: Callable[..., Building]


@dataclass(frozen=True)
class LevelFloor:
    """A level's free space, and the walkable units left out of it (no door into its largest part)."""

    floor: Floor
    unreached: tuple[str, ...]


def one_level_building(floor: Floor, source: str) -> Building:
    """A floor plan file as a building of one level."""
    unit = Unit(floor.name, "walkway", "0", floor.polygon)
    level = Level("0", 0, floor.name, 0.0, (unit,), floor=floor)
    return Building(floor.name, source, (level,), origin=floor.origin)


def level_floor(
    building: Building,
    level: Level,
    *,
    wall_m: float = WALL_M,
    fixtures: bool = True,
    simplify_m: float = SIMPLIFY_M,
) -> LevelFloor:
    """The level's free space as a valid Floor: its largest connected part (walkable units shrunk
    by `wall_m / 2` and merged, opened at the openings, less walls and, with `fixtures`, fixtures)."""
    if level.floor is not None:
        return LevelFloor(level.floor, ())
    units = [u for u in level.units if u.walkable]
    shrunk = [u.polygon.buffer(-wall_m / 2, join_style="mitre") for u in units]
    doors = [o.line.buffer(wall_m / 2 + GAP_M, cap_style="flat") for o in level.openings]
    space = shapely.unary_union([*shrunk, *doors])
    blocked = [*level.walls, *(level.fixtures if fixtures else ())]
    if blocked:
        space = space.difference(shapely.unary_union(blocked))
    parts = sorted(_polygons(space), key=lambda p: p.area, reverse=True)
    if not parts:
        raise VenueError(f"{building.source}: level {level.id} ({level.name}): no free space left of its units")
    keep = parts[0]
    unreached = tuple(dict.fromkeys(u.id for u, s in zip(units, shrunk) if s.is_empty or not keep.intersects(s)))
    floor = checked_floor(
        keep.exterior.coords[:-1],
        [r.coords[:-1] for r in keep.interiors],
        origin=building.origin,
        name=f"{building.name} level {level.name}",
        simplify_m=simplify_m,
    )
    return LevelFloor(floor, unreached)


def _polygons(geom) -> list[Polygon]:
    return [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, Polygon) and not g.is_empty]


def stacked_connectors(levels: tuple[Level, ...], *, overlap: float = 0.3) -> tuple[Connector, ...]:
    """Connectors where units of one connector category lie over each other on neighbouring levels
    (sharing at least `overlap` of the smaller footprint), other than one unit on both."""
    out: list[Connector] = []
    ordered = sorted(levels, key=lambda lv: lv.ordinal)
    for low, high in zip(ordered, ordered[1:]):
        if high.ordinal != low.ordinal + 1:
            continue
        for category in CONNECTOR_CATEGORIES:
            a = [u for u in low.units if u.category == category]
            b = [u for u in high.units if u.category == category]
            if not a or not b:
                continue
            tree = shapely.STRtree([u.polygon for u in b])
            for ua in a:
                for k in tree.query(ua.polygon, predicate="intersects"):
                    ub = b[int(k)]
                    if ub.id == ua.id:
                        continue  # one feature on both levels: a connector of its own already
                    shared = ua.polygon.intersection(ub.polygon).area
                    if shared >= overlap * min(ua.polygon.area, ub.polygon.area):
                        out.append(
                            Connector(
                                f"{ua.id}~{ub.id}",
                                category,
                                (low.id, high.id),
                                (ua.id, ub.id),
                                (ua.polygon, ub.polygon),
                                inferred=True,
                            )
                        )
    return tuple(out)
