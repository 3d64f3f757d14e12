"""Any building source by its path: an IMDF folder or zip, OSM indoor XML, or a floor plan file
(local JSON, GeoJSON, WKT) as a building of one level."""

from __future__ import annotations

from pathlib import Path

from planner.floors.building import Building, one_level_building
from planner.floors.floorplan import SIMPLIFY_M, load_floor
from planner.floors.geodesy import GeoOrigin
from planner.floors.imdf import is_imdf, read_imdf
from planner.floors.osm_indoor import is_osm, read_osm


def is_venue(path: str | Path) -> bool:
    """Whether `path` holds a multi-level source (IMDF or OSM indoor), not a floor plan file."""
    p = Path(path)
    return is_imdf(p) or is_osm(p)


def read_building(path: str | Path, *, origin: GeoOrigin | None = None, simplify_m: float = SIMPLIFY_M) -> Building:
    """The building at `path`; bad input raises FloorPlanError (VenueError) in one line."""
    p = Path(path)
    if is_imdf(p):
        return read_imdf(p, origin=origin)
    if is_osm(p):
        return read_osm(p, origin=origin)
    return one_level_building(load_floor(p, origin=origin, simplify_m=simplify_m), str(p))
