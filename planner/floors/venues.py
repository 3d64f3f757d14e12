"""Any building source by its path, through `VENUES`: an IMDF folder or zip (`imdf`), OSM
indoor XML (`osm_indoor`); else a floor plan file (local JSON, GeoJSON, WKT: `formats`) as a
building of one level. A new source is a module with a `VenueFormat` and a line in `VENUES`."""

from __future__ import annotations

from pathlib import Path

from planner.floors.building import Building, VenueFormat, one_level_building
from planner.floors.floorplan import SIMPLIFY_M, load_floor
from planner.floors.geodesy import GeoOrigin
from planner.floors.imdf import IMDF
from planner.floors.osm_indoor import OSM_INDOOR

VENUES: tuple[VenueFormat, ...] = (IMDF, OSM_INDOOR)


def is_venue(path: str | Path) -> bool:
    """Whether `path` holds a multi-level source (one of `VENUES`), not a floor plan file."""
    return any(v.claims(Path(path)) for v in VENUES)


def read_building(path: str | Path, *, origin: GeoOrigin | None = None, simplify_m: float = SIMPLIFY_M) -> Building:
    """The building at `path` (by the first of `VENUES` that claims it); bad input raises
    FloorPlanError (VenueError) in one line."""
    p = Path(path)
    for venue in VENUES:
        if venue.claims(p):
            return venue.read(p, origin=origin)
    return one_level_building(load_floor(p, origin=origin, simplify_m=simplify_m), str(p))
