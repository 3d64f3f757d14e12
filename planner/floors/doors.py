"""Doors for data that has none: one in each wall a walkway shares with another walkable unit."""

from __future__ import annotations

import dataclasses

import shapely
from shapely.geometry import LineString, Polygon
from shapely.ops import substring

from planner.floors.building import GAP_M, Building, Level, Opening

DOOR_M = 0.9
"""Width of an inferred door."""

WALKWAY = "walkway"

STRAIGHT_M = 0.05
"""Edges that bend less than this are one straight wall (drawn data puts vertices along walls)."""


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
    `gap_m`) with a room or another walkway, on the room's side (a straight stretch: none round a
    corner); none where that stretch is shorter than the door."""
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
            pieces = _straight_pieces(u.polygon, near)
            if not pieces:
                continue
            wall = max(pieces, key=lambda g: g.length)
            if wall.length < door_m:
                continue
            mid = wall.length / 2
            line = substring(wall, mid - door_m / 2, mid + door_m / 2)
            out.append(Opening(f"door:{w.id}|{u.id}", level.id, line, inferred=True))
    return tuple(out)


def _straight_pieces(polygon: Polygon, near) -> list[LineString]:
    """The stretches of the polygon's edges inside `near`, collinear edges joined first."""
    plain = polygon.simplify(STRAIGHT_M, preserve_topology=True)
    out: list[LineString] = []
    for ring in (plain.exterior, *plain.interiors):
        coords = list(ring.coords)
        for a, b in zip(coords, coords[1:]):
            inside = LineString([a, b]).intersection(near)
            out += [g for g in getattr(inside, "geoms", [inside]) if isinstance(g, LineString) and g.length > 0]
    return out
