"""IMDF venues (OGC 20-094): RFC 7946 GeoJSON in WGS84, one file per feature type, in a folder or
a zip holding `manifest.json`; read into a `Building` in local metres around an origin (default:
the centre of the levels). Inconsistent data raises `VenueError` naming the feature id."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, shape

from planner.errors import FloorPlanError, VenueError
from planner.floors import json_text
from planner.floors.building import (
    CONNECTOR_CATEGORIES,
    GAP_M,
    LEVEL_HEIGHT_M,
    Building,
    Connector,
    Level,
    Opening,
    Unit,
    VenueFormat,
    stacked_connectors,
)
from planner.floors.formats.geojson import MAX_GEO_SPAN_M
from planner.floors.geodesy import GeoOrigin, LocalFrame

FEATURE_TYPES = ("venue", "building", "footprint", "level", "unit", "opening", "fixture", "relationship")


def is_imdf(path: Path) -> bool:
    """A zip, or a folder holding a manifest or a level file."""
    if path.is_dir():
        return any((path / f"{n}.{e}").exists() for n in ("manifest", "level") for e in ("json", "geojson"))
    return path.suffix.lower() == ".zip"


def read_imdf(path: str | Path, *, origin: GeoOrigin | None = None) -> Building:
    """The venue at `path` (folder or zip) as a Building."""
    path = Path(path)
    source = str(path)
    docs = _documents(path, source)
    levels_raw = docs.get("level", [])
    if not levels_raw:
        raise VenueError(f"{source}: no level features (level.geojson)")
    if origin is None:
        c = shapely.unary_union([_geometry(f, source) for f in levels_raw]).centroid
        origin = GeoOrigin(lat_deg=float(c.y), lon_deg=float(c.x))
    frame = LocalFrame(origin)

    def local(feature: dict):
        geom = _geometry(feature, source)
        lon0, lat0, lon1, lat1 = geom.bounds
        if not (-180 <= lon0 <= lon1 <= 180 and -90 <= lat0 <= lat1 <= 90):
            raise VenueError(f"{source}: {_name(feature)}: coordinates are not lon/lat (IMDF is WGS84)")
        out = shapely.transform(geom, lambda xy: np.column_stack(frame.to_local(xy[:, 0], xy[:, 1])))
        if out.distance(shapely.Point(0, 0)) > MAX_GEO_SPAN_M:
            raise VenueError(
                f"{source}: {_name(feature)}: {out.distance(shapely.Point(0, 0)) / 1000:.3g} km from the origin"
            )
        return out

    by_key: dict[tuple[str, int], str] = {}
    level_meta: dict[str, tuple[int, str]] = {}
    for f in levels_raw:
        fid, props = _id(f, source), f.get("properties") or {}
        ordinal = props.get("ordinal")
        if not isinstance(ordinal, int) or isinstance(ordinal, bool):
            raise VenueError(f"{source}: level {fid}: ordinal {ordinal!r} is not a whole number")
        for bid in props.get("building_ids") or [""]:
            other = by_key.setdefault((bid, ordinal), fid)
            if other != fid:
                raise VenueError(
                    f"{source}: level {fid}: ordinal {ordinal} given twice for building {bid or '(none)'} "
                    f"(also level {other})"
                )
        level_meta[fid] = (ordinal, _label(props.get("short_name")) or _label(props.get("name")) or str(ordinal))

    units: dict[str, list[Unit]] = {lid: [] for lid in level_meta}
    for f in docs.get("unit", []):
        fid, props = _id(f, source), f.get("properties") or {}
        lid = props.get("level_id")
        if lid not in units:
            raise VenueError(f"{source}: unit {fid}: on no level (level_id {lid!r} is no level)")
        for poly in _polygon_parts(local(f)):
            units[lid].append(
                Unit(fid, str(props.get("category") or "unspecified"), lid, poly, _label(props.get("name")))
            )
    for lid, us in units.items():
        if not us:
            raise VenueError(f"{source}: level {lid} ({level_meta[lid][1]}): no units")

    openings: dict[str, list[Opening]] = {lid: [] for lid in level_meta}
    for f in docs.get("opening", []):
        fid, props = _id(f, source), f.get("properties") or {}
        lid = props.get("level_id")
        if lid not in openings:
            raise VenueError(f"{source}: opening {fid}: on no level (level_id {lid!r} is no level)")
        line = local(f)
        if not isinstance(line, LineString):
            raise VenueError(f"{source}: opening {fid}: expected a LineString, got {line.geom_type}")
        if not any(u.polygon.boundary.distance(line) <= GAP_M for u in units[lid]):
            raise VenueError(f"{source}: opening {fid}: not on the boundary of any unit of level {lid}")
        openings[lid].append(Opening(fid, lid, line))

    fixtures: dict[str, list[Polygon]] = {lid: [] for lid in level_meta}
    for f in docs.get("fixture", []):
        fid, props = _id(f, source), f.get("properties") or {}
        lid = props.get("level_id")
        if lid not in fixtures:
            raise VenueError(f"{source}: fixture {fid}: on no level (level_id {lid!r} is no level)")
        fixtures[lid] += _polygon_parts(local(f))

    levels = tuple(
        sorted(
            (
                Level(
                    lid,
                    ordinal,
                    name,
                    ordinal * LEVEL_HEIGHT_M,
                    tuple(units[lid]),
                    tuple(openings[lid]),
                    tuple(fixtures[lid]),
                )
                for lid, (ordinal, name) in level_meta.items()
            ),
            key=lambda lv: (lv.ordinal, lv.id),
        )
    )
    connectors = _relationship_connectors(docs, levels, source) or stacked_connectors(levels)
    venue = docs.get("venue", [])
    name = (_label((venue[0].get("properties") or {}).get("name")) if venue else None) or path.stem
    return Building(name, source, levels, connectors, origin)


def _relationship_connectors(
    docs: dict[str, list[dict]], levels: tuple[Level, ...], source: str
) -> tuple[Connector, ...]:
    known = {_id(f, source) for kind in FEATURE_TYPES for f in docs.get(kind, [])}
    unit_at = {u.id: u for lv in levels for u in lv.units}
    out: list[Connector] = []
    for f in docs.get("relationship", []):
        fid, props = _id(f, source), f.get("properties") or {}
        ends = [props.get("origin"), *(props.get("intermediary") or []), props.get("destination")]
        ids = [e.get("id") if isinstance(e, dict) else None for e in ends]
        missing = [str(i) for i in ids if i not in known]
        if missing:
            raise VenueError(f"{source}: relationship {fid}: names missing feature(s) {', '.join(missing)}")
        category = str(props.get("category"))
        us = [unit_at[i] for i in ids if i in unit_at]
        if category in CONNECTOR_CATEGORIES and len({u.level_id for u in us}) >= 2:
            out.append(
                Connector(
                    fid, category, tuple(u.level_id for u in us), tuple(u.id for u in us), tuple(u.polygon for u in us)
                )
            )
    return tuple(out)


def _documents(path: Path, source: str) -> dict[str, list[dict]]:
    """Feature lists by feature type, from the folder or zip at `path`."""
    texts: dict[str, str] = {}
    try:
        if path.is_dir():
            for kind in FEATURE_TYPES:
                for ext in ("geojson", "json"):
                    if (path / f"{kind}.{ext}").exists():
                        texts[kind] = (path / f"{kind}.{ext}").read_text(encoding="utf-8")
                        break
        else:
            with zipfile.ZipFile(path) as z:
                names = {Path(n).name: n for n in z.namelist()}
                if "manifest.json" not in names:
                    raise VenueError(f"{source}: the zip holds no IMDF manifest.json")
                for kind in FEATURE_TYPES:
                    for ext in ("geojson", "json"):
                        if f"{kind}.{ext}" in names:
                            texts[kind] = z.read(names[f"{kind}.{ext}"]).decode("utf-8")
                            break
    except zipfile.BadZipFile:
        raise VenueError(f"{source}: not a zip file") from None
    except UnicodeDecodeError:
        raise VenueError(f"{source}: not UTF-8 text") from None
    except OSError as exc:
        raise FloorPlanError(f"{source}: cannot read venue: {exc.strerror or exc}") from None
    out: dict[str, list[dict]] = {}
    for kind, text in texts.items():
        try:
            data = json_text.loads(text)
        except json.JSONDecodeError as exc:
            raise VenueError(f"{source}: {kind}: not JSON: {exc.msg} at line {exc.lineno}") from None
        features = data.get("features") if isinstance(data, dict) else None
        if not isinstance(features, list) or not all(isinstance(f, dict) for f in features):
            raise VenueError(f"{source}: {kind}: expected a GeoJSON FeatureCollection")
        out[kind] = features
    return out


def _id(feature: dict, source: str) -> str:
    fid = feature.get("id")
    if not isinstance(fid, (str, int)) or isinstance(fid, bool):
        raise VenueError(f"{source}: a feature without an id: {json.dumps(feature)[:60]}...")
    return str(fid)


def _name(feature: dict) -> str:
    return f"{feature.get('feature_type') or 'feature'} {feature.get('id')}"


def _geometry(feature: dict, source: str):
    try:
        geom = shape(feature["geometry"])
    except (KeyError, TypeError, ValueError, AttributeError, shapely.errors.ShapelyError):
        raise VenueError(f"{source}: {_name(feature)}: no valid GeoJSON geometry") from None
    if geom.is_empty:
        raise VenueError(f"{source}: {_name(feature)}: empty geometry")
    return geom


def _polygon_parts(geom) -> list[Polygon]:
    """The polygons of a (Multi)Polygon, repaired where drawn crossing itself."""
    fixed = geom if geom.is_valid else shapely.make_valid(geom)
    return [g for g in getattr(fixed, "geoms", [fixed]) if isinstance(g, Polygon) and g.area > 0]


def _label(value) -> str | None:
    """An IMDF label ({"en": "..."}) or a plain string, as one string."""
    if isinstance(value, dict):
        return next((str(v) for v in value.values() if v), None)
    return str(value) if value else None


IMDF = VenueFormat("IMDF", is_imdf, read_imdf)
