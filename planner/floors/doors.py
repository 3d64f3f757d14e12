"""Doors for data that has none: one in each wall a walkway shares with another walkable unit."""

from __future__ import annotations

import dataclasses

import shapely
from shapely.geometry import LineString
from shapely.ops import linemerge, substring

from planner.floors.building import GAP_M, Building, Level, Opening

DOOR_M = 0.9
"""Width of an inferred door."""

WALKWAY = "walkway"


def infer_doors(building: Building, *, door_m: float = DOOR_M, gap_m: float = GAP_M) -> Building:
    """The building with `infer_level_doors` added to every level drawn from units."""
    levels = tuple(
        lv
        if lv.floor is not None
        else dataclasses.replace(lv, openings=lv.openings + infer_level_doors(lv, door_m=door_m, gap_m=gap_m))
        for lv in building.levels
    )
    return dataclasses.replace(building, levels=levels)


def infer_level_doors(level: Level, *, door_m: float = DOOR_M, gap_m: float = GAP_M) -> tuple[Opening, ...]:
    """A `door_m` door in the middle of the longest stretch of boundary each walkway shares (within
    `gap_m`) with a room or another walkway, on the room's side; none where that stretch, less the
    `gap_m` it may run round each corner, is shorter than the door."""
    units = [u for u in level.units if u.walkable]
    tree = shapely.STRtree([u.polygon for u in units])
    out: list[Opening] = []
    for i, w in enumerate(units):
        if w.category != WALKWAY:
            continue
        near = w.polygon.buffer(gap_m)
        for k in sorted(int(k) for k in tree.query(near, predicate="intersects")):
            u = units[k]
            if k == i or (u.category == WALKWAY and k < i):
                continue
            shared = u.polygon.boundary.intersection(near)
            merged = linemerge(_lines(shared)) if not shared.is_empty else shared
            pieces = [g for g in getattr(merged, "geoms", [merged]) if isinstance(g, LineString) and g.length > 0]
            if not pieces:
                continue
            wall = max(pieces, key=lambda g: g.length)
            if wall.length - 2 * gap_m < door_m:  # the stretch runs up to `gap_m` round each corner
                continue
            mid = wall.length / 2
            line = substring(wall, mid - door_m / 2, mid + door_m / 2)
            out.append(Opening(f"door:{w.id}|{u.id}", level.id, line, inferred=True))
    return tuple(out)


def _lines(geom) -> list[LineString]:
    parts = getattr(geom, "geoms", [geom])
    out: list[LineString] = []
    for g in parts:
        if isinstance(g, LineString):
            out.append(g)
        elif hasattr(g, "geoms"):
            out += _lines(g)
    return out
