"""OpenStreetMap XML with Simple Indoor Tagging, read into a `Building` in local metres.

Closed ways tagged `indoor=room|corridor|area` are units (corridor and area: walkways; rooms with
`stairs=*` stairs, with `highway=elevator` elevators, as are `highway=elevator` ways without
`indoor`; toilets restrooms, `.male`/`.female`/`.unisex` as IMDF has them), `indoor=wall` ways
are walls, `indoor=level` ways name the levels. An element's levels are its `level=` ("1;2", "0-3") and `repeat_on=`, or
`min_level`..`max_level`. Door nodes (`door=*`) on a unit's way are openings. One unit on several
levels with a connector category is a connector between them. Nodes may be given apart or inline
in the ways' `nd` (Overpass `out geom`).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.ops import substring

from planner.errors import FloorPlanError, VenueError
from planner.floors.building import (
    CONNECTOR_CATEGORIES,
    LEVEL_HEIGHT_M,
    WALL_M,
    Building,
    Connector,
    Level,
    Opening,
    Unit,
    VenueFormat,
    stacked_connectors,
)
from planner.floors.doors import DOOR_M
from planner.floors.geodesy import GeoOrigin, LocalFrame

_RANGE = re.compile(r"^(-?\d+)\s*-\s*(-?\d+)$")


def is_osm(path: Path) -> bool:
    """An .osm/.xml file, or a folder of them."""
    if path.is_dir():
        return any(p.suffix.lower() in (".osm", ".xml") for p in path.iterdir())
    return path.suffix.lower() in (".osm", ".xml")


def parse_levels(text: str, where: str) -> tuple[int, ...]:
    """`level=` values: "1", "1;2", "0-3", "-2--1"; whole numbers only."""
    out: list[int] = []
    for part in text.split(";"):
        part = part.strip()
        m = _RANGE.match(part)
        try:
            if m:
                lo, hi = int(m.group(1)), int(m.group(2))
                out += range(min(lo, hi), max(lo, hi) + 1)
            else:
                out.append(int(part))
        except ValueError:
            raise VenueError(f"{where}: level {text!r} is not a list of whole numbers") from None
    return tuple(sorted(set(out)))


def read_osm(path: str | Path, *, origin: GeoOrigin | None = None) -> Building:
    """The indoor-tagged elements of the OSM XML file at `path` (or of every .osm/.xml in a folder)."""
    path = Path(path)
    source = str(path)
    files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".osm", ".xml")) if path.is_dir() else [path]
    nodes: dict[str, tuple[float, float]] = {}
    node_tags: dict[str, dict[str, str]] = {}
    ways: dict[str, tuple[list[str], dict[str, str]]] = {}
    for f in files:
        try:
            root = ET.parse(f).getroot()
        except ET.ParseError as exc:
            raise VenueError(f"{f}: not OSM XML: {exc}") from None
        except OSError as exc:
            raise FloorPlanError(f"{f}: cannot read: {exc.strerror or exc}") from None
        for el in root.iter("node"):
            _add_node(nodes, el.get("id", ""), el, f)
            node_tags[el.get("id", "")] = _tags(el)
        for el in root.iter("way"):
            refs = []
            for nd in el.iter("nd"):
                ref = nd.get("ref", "")
                if nd.get("lat") is not None and ref not in nodes:
                    _add_node(nodes, ref, nd, f)
                refs.append(ref)
            ways[f"way/{el.get('id')}"] = (refs, _tags(el))
    indoor = {
        wid: (refs, tags)
        for wid, (refs, tags) in ways.items()
        if tags.get("indoor") or tags.get("highway") == "elevator"
    }
    if not indoor:
        raise VenueError(f"{source}: no indoor=* ways (Simple Indoor Tagging)")
    lonlat = np.array([nodes[r] for refs, _ in indoor.values() for r in refs if r in nodes])
    if origin is None:
        origin = GeoOrigin(lat_deg=float(lonlat[:, 1].mean()), lon_deg=float(lonlat[:, 0].mean()))
    frame = LocalFrame(origin)

    def ring(wid: str, refs: list[str]) -> list[tuple[float, float]]:
        missing = [r for r in refs if r not in nodes]
        if missing:
            raise VenueError(f"{source}: {wid}: node {missing[0]} not in the data")
        pts = np.array([nodes[r] for r in refs])
        x, y = frame.to_local(pts[:, 0], pts[:, 1])
        return list(zip(np.asarray(x).tolist(), np.asarray(y).tolist()))

    names: dict[int, str] = {}
    units: dict[int, list[Unit]] = {}
    walls: dict[int, list[Polygon]] = {}
    openings: dict[int, list[Opening]] = {}
    connectors: list[Connector] = []
    for wid, (refs, tags) in indoor.items():
        kind = tags.get("indoor", "room")
        levels = _levels(tags, wid)
        if kind not in ("room", "corridor", "area", "wall", "level", "yes"):
            continue
        if not levels:
            raise VenueError(f"{source}: {wid}: indoor={kind} on no level (no level= tag)")
        pts = ring(wid, refs)
        closed = len(refs) >= 4 and refs[0] == refs[-1]
        if kind == "level":
            for o in levels:
                names.setdefault(o, tags.get("name") or str(o))
            continue
        if kind == "wall":
            wall = Polygon(pts) if closed else LineString(pts).buffer(WALL_M / 2, cap_style="flat")
            for o in levels:
                walls.setdefault(o, []).append(wall)
            continue
        if not closed:
            raise VenueError(f"{source}: {wid}: indoor={kind} is not a closed way")
        poly = Polygon(pts)
        poly = poly if poly.is_valid else shapely.make_valid(poly)
        parts = [g for g in getattr(poly, "geoms", [poly]) if isinstance(g, Polygon) and g.area > 0]
        category = _category(kind, tags)
        for o in levels:
            units.setdefault(o, []).extend(Unit(wid, category, str(o), p, tags.get("name")) for p in parts)
        if category in CONNECTOR_CATEGORIES and len(levels) >= 2 and parts:
            connectors.append(
                Connector(wid, category, tuple(str(o) for o in levels), (wid,) * len(levels), (parts[0],) * len(levels))
            )
        boundary = LineString(pts)
        for r in refs[:-1]:
            ntags = node_tags.get(r, {})
            if "door" not in ntags and "entrance" not in ntags:
                continue
            s = boundary.project(shapely.Point(frame.to_local(*nodes[r])))
            line = substring(boundary, max(0.0, s - DOOR_M / 2), min(boundary.length, s + DOOR_M / 2))
            on = _levels(ntags, f"node/{r}") or levels
            for o in on:
                if o in levels:
                    openings.setdefault(o, []).append(Opening(f"node/{r}", str(o), line))
    for o in names:
        if o not in units:
            raise VenueError(f"{source}: level {o} ({names[o]}): no units")
    built = tuple(
        Level(
            str(o),
            o,
            names.get(o, str(o)),
            o * LEVEL_HEIGHT_M,
            tuple(units[o]),
            _unique(openings.get(o, [])),
            walls=tuple(walls.get(o, [])),
        )
        for o in sorted(units)
    )
    return Building(path.stem, source, built, tuple(connectors) + stacked_connectors(built), origin)


def _add_node(nodes: dict[str, tuple[float, float]], ref: str, el: ET.Element, source: Path) -> None:
    """The node's lon/lat, refused unless both are numbers in range (a node without them is left out)."""
    if el.get("lat") is None or el.get("lon") is None:
        return
    try:
        lon, lat = float(el.get("lon", "")), float(el.get("lat", ""))
    except ValueError:
        raise VenueError(f"{source}: node/{ref}: lat/lon are not numbers") from None
    if not (-180 <= lon <= 180 and -90 <= lat <= 90):
        raise VenueError(f"{source}: node/{ref}: ({lon:g}, {lat:g}) is not lon/lat")
    nodes[ref] = (lon, lat)


def _tags(el: ET.Element) -> dict[str, str]:
    return {t.get("k", ""): t.get("v", "") for t in el.iter("tag")}


def _levels(tags: dict[str, str], where: str) -> tuple[int, ...]:
    out: set[int] = set()
    for key in ("level", "repeat_on"):
        if tags.get(key):
            out.update(parse_levels(tags[key], f"{where} {key}="))
    if not out and tags.get("min_level") and tags.get("max_level"):
        lo, hi = parse_levels(tags["min_level"], where), parse_levels(tags["max_level"], where)
        out.update(range(min(lo), max(hi) + 1))
    return tuple(sorted(out))


def _category(kind: str, tags: dict[str, str]) -> str:
    if tags.get("stairs") not in (None, "no") or tags.get("room") == "stairs":
        return "stairs"
    if tags.get("highway") == "elevator" or tags.get("room") == "elevator":
        return "elevator"
    if tags.get("amenity") == "toilets" or tags.get("room") == "toilets":
        sex = [k for k in ("unisex", "male", "female") if tags.get(k) == "yes"]
        return f"restroom.{sex[0]}" if sex else "restroom"
    return "walkway" if kind in ("corridor", "area") else "room"


def _unique(openings: Iterable[Opening]) -> tuple[Opening, ...]:
    seen: dict[str, Opening] = {}
    for o in openings:
        seen.setdefault(o.id, o)
    return tuple(seen.values())


OSM_INDOOR = VenueFormat("OSM indoor", is_osm, read_osm)
