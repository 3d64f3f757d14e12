"""Floor plan file formats, parsed into `RawFloor` rings in local metres.

* local JSON: `{"units": "m", "outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}`
  (units "m", "cm" or "mm"; "m" when absent; other keys ignored);
* RFC 7946 GeoJSON (WGS84 lon/lat): Polygon, MultiPolygon of one part, Feature, or a
  FeatureCollection with one polygon feature, projected to east-north metres around an origin;
* WKT `POLYGON` / `MULTIPOLYGON` of one part, in local metres.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import shapely
import shapely.wkt
from shapely.geometry import MultiPolygon, Polygon

from planner.errors import FloorPlanError
from planner.floors import json_text
from planner.floors.checks import RawFloor, RawRing, check_span, check_values
from planner.floors.geodesy import GeoOrigin, LocalFrame

UNITS_PER_M = {"m": 1.0, "cm": 100.0, "mm": 1000.0}

MAX_LOCAL_SPAN_M = 10_000.0
"""A local floor larger than this is not in metres."""

MIN_SPAN_M = 0.5
"""A floor smaller than this either side is not in metres (or is no room a drone fits in)."""

MAX_GEO_SPAN_M = 5_000.0
"""A GeoJSON floor (or its distance from the origin) beyond this is not one building's lon/lat."""

_LOCAL_SCHEMA = '{"units": "m", "outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}'


def read_floor_document(path: str | Path, *, origin: GeoOrigin | None = None) -> tuple[RawFloor, GeoOrigin | None]:
    """Parse the file at `path` (format detected from content) into raw rings and its origin."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise FloorPlanError(f"{source}: cannot read floor plan: not UTF-8 text") from None
    except OSError as exc:
        raise FloorPlanError(f"{source}: cannot read floor plan: {exc.strerror or exc}") from None
    head = text.lstrip()[:16].upper()
    if path.suffix.lower() == ".wkt" or head.startswith(("POLYGON", "MULTIPOLYGON")):
        return parse_wkt(text, source), origin
    try:
        data = json_text.loads(text)
    except json.JSONDecodeError as exc:
        raise FloorPlanError(f"{source}: not JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    if isinstance(data, dict) and "type" in data and "outer" not in data:
        return parse_geojson(data, source, origin=origin)
    return parse_local(data, source), origin


def _coords(value, label: str, source: str, *, dims: tuple[int, ...] = (2,)) -> tuple[tuple[float, float], ...]:
    """A ring's [[x, y], ...] as floats; extra dimensions (GeoJSON altitude) are dropped."""
    if not isinstance(value, list):
        raise FloorPlanError(f"{source}: {label}: expected a list of [x, y] vertices, got {_short(value)}")
    out = []
    for i, v in enumerate(value):
        if not (
            isinstance(v, list)
            and len(v) in dims
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)
        ):
            want = "[x, y]" if dims == (2,) else "[lon, lat] (or [lon, lat, alt])"
            raise FloorPlanError(f"{source}: {label}, vertex {i}: expected {want} numbers, got {_short(v)}")
        out.append((float(v[0]), float(v[1])))
    return tuple(out)


def _short(value) -> str:
    text = json.dumps(value) if not isinstance(value, float) or math.isfinite(value) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def parse_local(data, source: str) -> RawFloor:
    """Local JSON in metres (or cm/mm, converted)."""
    if not isinstance(data, dict):
        raise FloorPlanError(f"{source}: expected a JSON object {_LOCAL_SCHEMA}, got {type(data).__name__}")
    if "outer" not in data:
        raise FloorPlanError(f"{source}: 'outer' missing: expected {_LOCAL_SCHEMA} or GeoJSON")
    units = data.get("units", "m")
    if not isinstance(units, str) or units not in UNITS_PER_M:
        raise FloorPlanError(f'{source}: units {_short(units)} not supported (use "m", "cm" or "mm")')
    scale = UNITS_PER_M[units]
    holes = data.get("holes", [])
    if not isinstance(holes, list):
        raise FloorPlanError(f"{source}: holes: expected a list of rings, got {_short(holes)}")
    rings = [RawRing("outer", _coords(data["outer"], "outer", source))]
    rings += [RawRing(f"holes[{k}]", _coords(h, f"holes[{k}]", source)) for k, h in enumerate(holes)]
    raw = RawFloor(source, rings[0], tuple(rings[1:]), scale=scale)
    check_values(raw)
    raw = RawFloor(source, *_scaled(rings, 1.0 / scale), scale=scale)
    check_span(
        raw,
        max_span_m=MAX_LOCAL_SPAN_M,
        min_span_m=MIN_SPAN_M,
        hint_large=f'coordinates plainly not {units} (set "units")',
        hint_small=_small_hint(raw),
    )
    return raw


def _scaled(rings: list[RawRing], factor: float) -> tuple[RawRing, tuple[RawRing, ...]]:
    out = [RawRing(r.label, tuple((x * factor, y * factor) for x, y in r.points)) for r in rings]
    return out[0], tuple(out[1:])


def _small_hint(raw: RawFloor) -> str:
    pts = np.array(raw.outer.points)
    if (np.abs(pts[:, 0]) <= 180).all() and (np.abs(pts[:, 1]) <= 90).all() and np.abs(pts).max() > 1:
        return "these look like lon/lat degrees, not metres (save the floor as GeoJSON)"
    return "coordinates plainly not metres (or no room a drone fits in)"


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
            f"{path}[{k}]" + (" (outer ring)" if k == 0 else " (hole)"), _coords(r, f"{path}[{k}]", source, dims=(2, 3))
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
            raise FloorPlanError(f"{source}: crs {_short(crs)} not supported: GeoJSON must be WGS84 lon/lat")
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
            got = geometry.get("type") if isinstance(geometry, dict) else _short(geometry)
            raise FloorPlanError(f"{source}: geometry: expected a Polygon or MultiPolygon, got {got}")
        return "geometry", geometry
    if kind in ("Polygon", "MultiPolygon"):
        return "", data
    raise FloorPlanError(
        f"{source}: GeoJSON type {_short(kind)} not supported "
        "(expected Polygon, MultiPolygon, Feature or FeatureCollection)"
    )


def parse_wkt(text: str, source: str) -> RawFloor:
    """WKT POLYGON (or MULTIPOLYGON of one part) in local metres."""
    try:
        geom = shapely.wkt.loads(text)
    except shapely.errors.ShapelyError as exc:
        raise FloorPlanError(f"{source}: not WKT: {str(exc).splitlines()[0]}") from None
    if isinstance(geom, MultiPolygon):
        if len(geom.geoms) != 1:
            raise FloorPlanError(
                f"{source}: MULTIPOLYGON of {len(geom.geoms)} parts: the floor must be one connected area "
                "(several disconnected parts)"
            )
        geom = geom.geoms[0]
    if not isinstance(geom, Polygon) or geom.is_empty:
        raise FloorPlanError(f"{source}: WKT {geom.geom_type.upper()} not supported (expected POLYGON)")
    rings = [
        RawRing(f"ring {k} " + ("(outer)" if k == 0 else "(hole)"), tuple((x, y) for x, y, *_ in r.coords))
        for k, r in enumerate([geom.exterior, *geom.interiors])
    ]
    raw = RawFloor(source, rings[0], tuple(rings[1:]))
    check_values(raw)
    check_span(
        raw,
        max_span_m=MAX_LOCAL_SPAN_M,
        min_span_m=MIN_SPAN_M,
        hint_large="coordinates plainly not metres",
        hint_small=_small_hint(raw),
    )
    return raw
