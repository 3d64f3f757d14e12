"""Local JSON in metres: `{"units": "m", "outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}`
(units "m", "cm" or "mm"; "m" when absent; other keys ignored). It claims every file no other
format does, so that its messages say what a floor should look like."""

from __future__ import annotations

from planner.errors import FloorPlanError
from planner.floors.checks import RawFloor, RawRing, check_span, check_values
from planner.floors.formats.document import (
    MAX_LOCAL_SPAN_M,
    MIN_SPAN_M,
    Document,
    FloorFormat,
    short,
    small_hint,
    vertex_list,
)
from planner.floors.geodesy import GeoOrigin

UNITS_PER_M = {"m": 1.0, "cm": 100.0, "mm": 1000.0}

_LOCAL_SCHEMA = '{"units": "m", "outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}'


def parse_local(data, source: str) -> RawFloor:
    """Local JSON in metres (or cm/mm, converted)."""
    if not isinstance(data, dict):
        raise FloorPlanError(f"{source}: expected a JSON object {_LOCAL_SCHEMA}, got {type(data).__name__}")
    if "outer" not in data:
        raise FloorPlanError(f"{source}: 'outer' missing: expected {_LOCAL_SCHEMA} or GeoJSON")
    units = data.get("units", "m")
    if not isinstance(units, str) or units not in UNITS_PER_M:
        raise FloorPlanError(f'{source}: units {short(units)} not supported (use "m", "cm" or "mm")')
    scale = UNITS_PER_M[units]
    holes = data.get("holes", [])
    if not isinstance(holes, list):
        raise FloorPlanError(f"{source}: holes: expected a list of rings, got {short(holes)}")
    rings = [RawRing("outer", vertex_list(data["outer"], "outer", source))]
    rings += [RawRing(f"holes[{k}]", vertex_list(h, f"holes[{k}]", source)) for k, h in enumerate(holes)]
    raw = RawFloor(source, rings[0], tuple(rings[1:]), scale=scale)
    check_values(raw)
    raw = RawFloor(source, *_scaled(rings, 1.0 / scale), scale=scale)
    check_span(
        raw,
        max_span_m=MAX_LOCAL_SPAN_M,
        min_span_m=MIN_SPAN_M,
        hint_large=f'coordinates plainly not {units} (set "units")',
        hint_small=small_hint(raw),
    )
    return raw


def _scaled(rings: list[RawRing], factor: float) -> tuple[RawRing, tuple[RawRing, ...]]:
    out = [RawRing(r.label, tuple((x * factor, y * factor) for x, y in r.points)) for r in rings]
    return out[0], tuple(out[1:])


def _parse(document: Document, origin: GeoOrigin | None) -> tuple[RawFloor, GeoOrigin | None]:
    return parse_local(document.json, document.source), origin


LOCAL_JSON = FloorFormat("local JSON", lambda document: True, _parse)
