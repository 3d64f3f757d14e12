"""Floor plans: the free space a search runs in, loaded from the user's file."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.floors.checks import RawFloor, RawRing, validate
from planner.floors.formats import FORMATS, FloorFormat, read_floor_document
from planner.floors.geodesy import GeoOrigin
from planner.points import Point

Ring = tuple[Point, ...]

SIMPLIFY_M = 0.03
"""Default simplification tolerance: flattens 1 cm raster staircases, keeps real corners."""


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


def floor_from_raw(
    raw: RawFloor, *, origin: GeoOrigin | None = None, name: str = "floor", simplify_m: float = SIMPLIFY_M
) -> Floor:
    """Validate and clean raw rings, simplify within `simplify_m` (0: not at all), re-validate."""
    outer, holes = validate(raw)
    if simplify_m > 0:
        poly = Polygon(outer, holes).simplify(simplify_m, preserve_topology=True)
        outer, holes = validate(
            RawFloor(
                raw.source,
                RawRing(f"{raw.outer.label} simplified by {simplify_m:g} m", tuple(poly.exterior.coords)),
                tuple(
                    RawRing(f"{h.label} simplified by {simplify_m:g} m", tuple(r.coords))
                    for h, r in zip(raw.holes, poly.interiors)
                ),
                scale=raw.scale,
                frame=raw.frame,
            )
        )
    return floor_from_rings(outer, holes, origin=origin, name=name)


def checked_floor(
    outer, holes=(), *, origin: GeoOrigin | None = None, name: str = "floor", simplify_m: float = 0.0
) -> Floor:
    """A validated, cleaned Floor from rings given in code (metres); FloorPlanError names `name`."""
    raw = RawFloor(
        name,
        RawRing("outer", tuple((float(x), float(y)) for x, y in outer)),
        tuple(RawRing(f"holes[{k}]", tuple((float(x), float(y)) for x, y in h)) for k, h in enumerate(holes)),
    )
    return floor_from_raw(raw, origin=origin, name=name, simplify_m=simplify_m)


def load_floor(
    path: str | Path,
    *,
    origin: GeoOrigin | None = None,
    simplify_m: float = SIMPLIFY_M,
    formats: Sequence[FloorFormat] = FORMATS,
) -> Floor:
    """Load, validate and clean a floor plan file: local JSON (m/cm/mm), GeoJSON or WKT (the
    first of `formats` that claims it).

    GeoJSON is projected around `origin` (default: the floor's centroid), recorded in
    `Floor.origin`; for local files `origin` is only recorded. Bad input raises FloorPlanError
    with one line naming file, ring and vertex.
    """
    raw, origin = read_floor_document(path, origin=origin, formats=formats)
    return floor_from_raw(raw, origin=origin, name=Path(path).stem, simplify_m=simplify_m)


def reflex_mask(ring: np.ndarray) -> np.ndarray:
    """Which vertices of `ring` (n x 2, not closed, its region on the left: an outer ring
    counter-clockwise, a hole clockwise) are reflex: the ring turns right there."""
    a = ring - np.roll(ring, 1, axis=0)
    b = np.roll(ring, -1, axis=0) - ring
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] < 0


def reflex_vertices(floor: Floor) -> tuple[Point, ...]:
    """Vertices where the free space's interior angle exceeds pi (outer and hole rings)."""
    out: list[Point] = []
    for ring in (floor.outer, *floor.holes):
        out += [ring[i] for i in np.flatnonzero(reflex_mask(np.array(ring)))]
    return tuple(out)
