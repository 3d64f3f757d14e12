"""RFC 7946 GeoJSON (WGS84 lon/lat): Polygon, MultiPolygon of one part, Feature, or a
FeatureCollection with one polygon feature, projected to east-north metres around an origin."""

from __future__ import annotations

import json

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.errors import FloorPlanError
from planner.floors.checks import RawFloor, RawRing, check_span, check_values
from planner.floors.formats.document import MIN_SPAN_M, Document, FloorFormat, short, vertex_list
from planner.floors.geodesy import GeoOrigin, LocalFrame

MAX_GEO_SPAN_M = 5_000.0
"""A GeoJSON floor (or its distance from the origin) beyond this is not one building's lon/lat."""


def parse_geojson(data: dict, source: str, *, origin: GeoOrigin | None = None) -> tuple[RawFloor, GeoOrigin]:
    """RFC 7946 GeoJSON projected to east-north metres around `origin` (default: the centroid)."""
    path, geometry = _polygon_geometry(data, source)
    gtype = geometry.get("type")
    coords = geometry.get("coordinates")
    if gtype == "MultiPolygon":
        where = f"{source}: {path}" if path else source
        if not isinstance(coords, list) or not coords:
            raise FloorPlanError(f"{where}: MultiPolygon without polygons")
        if len(coords) > 1:
            raise FloorPlanError(
                f"{where}: MultiPolygon of {len(coords)} parts: the floor must be one connected "
                "area (several disconnected parts)"
            )
        coords, path = coords[0], f"{path}.coordinates[0]" if path else "coordinates[0]"
    else:
        path = f"{path}.coordinates" if path else "coordinates"
    if not isinstance(coords, list) or not coords:
        raise FloorPlanError(f"{source}: {path}: expected a list of rings [[[lon, lat], ...], ...]")
    rings = [
        RawRing(
            f"{path}[{k}]" + (" (outer ring)" if k == 0 else " (hole)"),
            vertex_list(r, f"{path}[{k}]", source, dims=(2, 3)),
        )
        for k, r in enumerate(coords)
    ]
    geo = RawFloor(source, rings[0], tuple(rings[1:]))
    check_values(geo)
    for ring in rings:
        for i, (lon, lat) in enumerate(ring.points):
            if not (-180 <= lon <= 180 and -90 <= lat <= 90):
                raise FloorPlanError(
                    f"{source}: {ring.label}, vertex {i}: ({lon:.6g}, {lat:.6g}) is not lon/lat "
                    "(GeoJSON is WGS84 [lon, lat]; local metres go in a local JSON floor)"
                )
    if origin is None:
        c = Polygon(rings[0].points).centroid
        lon0, lat0, lon1, lat1 = shapely.MultiPoint(rings[0].points).bounds
        if c.is_empty or not (lon0 <= c.x <= lon1 and lat0 <= c.y <= lat1):
            # a ring of (nearly) zero area, e.g. crossing itself: its centroid can be anywhere
            c = shapely.Point((lon0 + lon1) / 2, (lat0 + lat1) / 2)
        origin = GeoOrigin(lat_deg=float(c.y), lon_deg=float(c.x))
    frame = LocalFrame(origin)
    local = []
    for ring in rings:
        lonlat = np.array(ring.points)
        x, y = frame.to_local(lonlat[:, 0], lonlat[:, 1])
        local.append(RawRing(ring.label, tuple(zip(np.asarray(x, float).tolist(), np.asarray(y, float).tolist()))))
    raw = RawFloor(source, local[0], tuple(local[1:]), frame=frame)
    check_span(
        raw,
        max_span_m=MAX_GEO_SPAN_M,
        min_span_m=MIN_SPAN_M,
        hint_large="plainly not the lon/lat of one building (metres written as degrees?)",
        hint_small="too small for a floor a drone flies in",
    )
    dist = Polygon(raw.outer.points).distance(shapely.Point(0.0, 0.0))
    if dist > MAX_GEO_SPAN_M:
        raise FloorPlanError(
            f"{source}: the floor is {dist / 1000:.3g} km from the origin "
            f"({origin.lat_deg:.6f}, {origin.lon_deg:.6f}): give an origin at the building"
        )
    return raw, origin


def _polygon_geometry(data: dict, source: str) -> tuple[str, dict]:
    """The one polygon geometry in a GeoJSON object, and its path in the document."""
    crs = data.get("crs")
    if crs is not None:
        name = json.dumps(crs)
        if "CRS84" not in name and "4326" not in name:
            raise FloorPlanError(f"{source}: crs {short(crs)} not supported: GeoJSON must be WGS84 lon/lat")
    kind = data.get("type")
    if kind == "FeatureCollection":
        features = data.get("features")
        if not isinstance(features, list):
            raise FloorPlanError(f"{source}: FeatureCollection without a 'features' list")
        polys = [
            k
            for k, f in enumerate(features)
            if isinstance(f, dict)
            and isinstance(f.get("geometry"), dict)
            and f["geometry"].get("type") in ("Polygon", "MultiPolygon")
        ]
        if not polys:
            raise FloorPlanError(f"{source}: FeatureCollection has no Polygon or MultiPolygon feature")
        if len(polys) > 1:
            raise FloorPlanError(
                f"{source}: features {polys[0]} and {polys[1]} are both polygons: the floor must be one "
                "connected area (several disconnected parts; merge them into one Polygon)"
            )
        return f"features[{polys[0]}].geometry", features[polys[0]]["geometry"]
    if kind == "Feature":
        geometry = data.get("geometry")
        if not isinstance(geometry, dict) or geometry.get("type") not in ("Polygon", "MultiPolygon"):
            got = geometry.get("type") if isinstance(geometry, dict) else short(geometry)
            raise FloorPlanError(f"{source}: geometry: expected a Polygon or MultiPolygon, got {got}")
        return "geometry", geometry
    if kind in ("Polygon", "MultiPolygon"):
        return "", data
    raise FloorPlanError(
        f"{source}: GeoJSON type {short(kind)} not supported "
        "(expected Polygon, MultiPolygon, Feature or FeatureCollection)"
    )


def _claims(document: Document) -> bool:
    data = document.json
    return isinstance(data, dict) and "type" in data and "outer" not in data


def _parse(document: Document, origin: GeoOrigin | None) -> tuple[RawFloor, GeoOrigin | None]:
    return parse_geojson(document.json, document.source, origin=origin)


GEOJSON = FloorFormat("GeoJSON", _claims, _parse)
