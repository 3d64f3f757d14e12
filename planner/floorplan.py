"""Floor plans: the free space a search runs in, loaded from the user's file."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import shapely
from shapely.geometry import Polygon

from missions.geodesy import GeoOrigin
from planner.errors import FloorPlanError

Point = tuple[float, float]
Ring = tuple[Point, ...]


@dataclass(frozen=True)
class Floor:
    """Free space in local metres: outer ring counter-clockwise, holes clockwise, not closed."""

    outer: Ring
    holes: tuple[Ring, ...] = ()
    origin: GeoOrigin | None = None
    name: str = "floor"

    @cached_property
    def polygon(self) -> Polygon:
        return Polygon(self.outer, self.holes)

    def to_json(self) -> dict:
        return {
            "outer": [list(p) for p in self.outer],
            "holes": [[list(p) for p in h] for h in self.holes],
        }


def floor_from_rings(outer, holes=(), *, origin=None, name="floor") -> Floor:
    """A Floor from raw rings, oriented (outer CCW, holes CW); no other cleaning."""
    poly = shapely.geometry.polygon.orient(Polygon(outer, holes), sign=1.0)
    return Floor(
        outer=tuple((float(x), float(y)) for x, y in poly.exterior.coords[:-1]),
        holes=tuple(tuple((float(x), float(y)) for x, y in r.coords[:-1]) for r in poly.interiors),
        origin=origin,
        name=name,
    )


def load_floor(path: str | Path, *, origin: GeoOrigin | None = None, simplify_m: float = 0.03) -> Floor:
    """Load a floor plan file (local JSON metres)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise FloorPlanError(f"{path}: cannot read floor plan: {exc}") from None
    return floor_from_rings(data["outer"], data.get("holes", []), origin=origin, name=path.stem)
