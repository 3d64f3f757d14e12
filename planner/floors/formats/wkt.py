"""WKT `POLYGON` / `MULTIPOLYGON` of one part, in local metres."""

from __future__ import annotations

import shapely
import shapely.wkt
from shapely.geometry import MultiPolygon, Polygon

from planner.errors import FloorPlanError
from planner.floors.checks import RawFloor, RawRing, check_span, check_values
from planner.floors.formats.document import MAX_LOCAL_SPAN_M, MIN_SPAN_M, Document, FloorFormat, small_hint
from planner.floors.geodesy import GeoOrigin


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
        hint_small=small_hint(raw),
    )
    return raw


def _claims(document: Document) -> bool:
    head = document.text.lstrip()[:16].upper()
    return document.path.suffix.lower() == ".wkt" or head.startswith(("POLYGON", "MULTIPOLYGON"))


def _parse(document: Document, origin: GeoOrigin | None) -> tuple[RawFloor, GeoOrigin | None]:
    return parse_wkt(document.text, document.source), origin


WKT = FloorFormat("WKT", _claims, _parse)
