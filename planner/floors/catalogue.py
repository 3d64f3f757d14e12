"""Standard floors for tests across the project, and raw degenerate inputs for the error tests.

Floors are in metres with corridors at least 1 m wide. `STANDARD_FLOORS` maps a name to each
builder (default arguments); `BAD_INPUTS` are file contents that `load_floor` must reject with
a one-line FloorPlanError, `CLEANABLE_INPUTS` contents it must clean into a valid floor.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from shapely import box, unary_union
from shapely.geometry import Polygon

from planner.floors.floorplan import Floor, checked_floor


def _union(name: str, *parts: Polygon, holes: tuple[Polygon, ...] = ()) -> Floor:
    """The floor covered by `parts` (which must overlap into one area), minus `holes`."""
    area = unary_union(parts)
    if area.geom_type != "Polygon" or area.interiors:
        raise ValueError(f"catalogue floor {name}: parts do not form one simply connected area")
    return checked_floor(
        area.exterior.coords[:-1],
        [h.exterior.coords[:-1] for h in holes],
        name=name,
    )


def convex_room(width_m: float = 6.0, depth_m: float = 4.0) -> Floor:
    """A rectangular room: one drone sees everything from anywhere."""
    return _union("convex_room", box(0, 0, width_m, depth_m))


def l_corridor(leg_m: float = 8.0, width_m: float = 1.5) -> Floor:
    """Two corridors meeting at a right angle; neither end sees the other."""
    return _union("l_corridor", box(0, 0, leg_m, width_m), box(0, 0, width_m, leg_m))


def pillar_room(size_m: float = 8.0, pillar_m: float = 1.0) -> Floor:
    """A square room with one square pillar in the middle (no single-drone plan exists)."""
    c, h = size_m / 2, pillar_m / 2
    return _union("pillar_room", box(0, 0, size_m, size_m), holes=(box(c - h, c - h, c + h, c + h),))


def pinwheel(leg_m: float = 5.0, width_m: float = 1.5) -> Floor:
    """Three corridors from a 2 m junction (east, north, west), each turning twice (left, then
    right): seeing round an arm's second turn loses sight of the junction, so while one drone
    clears an arm, an evader can slip from a third arm into one already cleared: one drone
    never clears it, two do."""
    j, w = 1.0, width_m / 2
    east = [
        box(j - 0.1, -w, j + leg_m, w),  # out of the junction
        box(j + leg_m - width_m, -w, j + leg_m, w + leg_m),  # left (north)
        box(j + leg_m - width_m, leg_m - w, j + 2 * leg_m, w + leg_m),  # right (east)
    ]
    arms = []
    for quarter in (0, 1, 2):
        for part in east:
            pts = list(part.exterior.coords)
            for _ in range(quarter):
                pts = [(-y, x) for x, y in pts]
            arms.append(Polygon(pts))
    return _union("pinwheel", box(-j, -j, j, j), *arms)


def rack_hall(
    width_m: float = 30.0, depth_m: float = 20.0, racks: int = 3, rack_m: float = 1.2, aisle_m: float = 2.8
) -> Floor:
    """A warehouse hall with `racks` parallel racks (holes), aisles between and around them."""
    pitch = rack_m + aisle_m
    y0 = (depth_m - racks * rack_m - (racks - 1) * aisle_m) / 2
    shelves = tuple(box(4.0, y0 + k * pitch, width_m - 4.0, y0 + k * pitch + rack_m) for k in range(racks))
    return _union("rack_hall", box(0, 0, width_m, depth_m), holes=shelves)


def comb(
    teeth: int = 4, pitch_m: float = 4.0, width_m: float = 1.5, tooth_m: float = 1.2, depth_m: float = 3.0
) -> Floor:
    """A straight corridor with `teeth` dead-end bays on one side, each hidden from the others."""
    length = teeth * pitch_m
    bays = [
        box(
            k * pitch_m + (pitch_m - tooth_m) / 2,
            width_m - 0.1,
            k * pitch_m + (pitch_m + tooth_m) / 2,
            width_m + depth_m,
        )
        for k in range(teeth)
    ]
    return _union("comb", box(0, 0, length, width_m), *bays)


def zigzag(legs: int = 5, leg_m: float = 4.0, width_m: float = 1.2) -> Floor:
    """A corridor turning left and right by 90 degrees `legs - 1` times, like a staircase."""
    parts, x, y = [], 0.0, 0.0
    for k in range(legs):
        if k % 2 == 0:
            parts.append(box(x, y, x + leg_m, y + width_m))
            x += leg_m - width_m
        else:
            parts.append(box(x, y, x + width_m, y + leg_m))
            y += leg_m - width_m
    return _union("zigzag", *parts)


def narrow_door(door_m: float = 0.5, room_m: float = 4.0, wall_m: float = 0.2) -> Floor:
    """Two square rooms joined by one door of width `door_m` through a `wall_m` wall."""
    c = room_m / 2
    return _union(
        "narrow_door",
        box(0, 0, room_m, room_m),
        box(room_m - 0.01, c - door_m / 2, room_m + wall_m + 0.01, c + door_m / 2),
        box(room_m + wall_m, 0, 2 * room_m + wall_m, room_m),
    )


STANDARD_FLOORS: dict[str, Callable[[], Floor]] = {
    f.__name__: f for f in (convex_room, l_corridor, pillar_room, pinwheel, rack_hall, comb, zigzag, narrow_door)
}


@dataclass(frozen=True)
class RawCase:
    """A floor file's contents; `problem` (None: must load) and `where` are expected in the error line."""

    name: str
    text: str
    suffix: str = ".json"
    problem: str | None = None
    where: str = ""

    def write(self, directory: str | Path) -> Path:
        path = Path(directory) / f"{self.name}{self.suffix}"
        path.write_text(self.text)
        return path


def _local(outer, holes=(), units="m") -> str:
    return json.dumps({"units": units, "outer": outer, "holes": list(holes)})


def _geo(geometry: dict) -> str:
    return json.dumps(
        {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": geometry}]}
    )


_SQ = [[0, 0], [10, 0], [10, 8], [0, 8]]
_LON, _LAT = 5.7245, 45.1885


def _lonlat(ring_m, dx=0.0):
    """A ring given in metres, as lon/lat near 45.1885 N, 5.7245 E (about 1e-5 degree per metre)."""
    return [[_LON + (x + dx) * 1.27e-5, _LAT + y * 0.9e-5] for x, y in ring_m] + [
        [_LON + (ring_m[0][0] + dx) * 1.27e-5, _LAT + ring_m[0][1] * 0.9e-5]
    ]


BAD_INPUTS: tuple[RawCase, ...] = (
    RawCase("not_json", '{"outer": [[0, 0], [1, 0]', problem="not JSON", where="line 1"),
    RawCase("not_object", "[[0, 0], [1, 0], [1, 1]]", problem="expected a JSON object"),
    RawCase("deep_nesting", "[" * 100_000 + "]" * 100_000, problem="nested more than 64 levels", where="line 1"),
    RawCase(
        "deep_outer",
        '{"outer": ' + "[" * 1000 + "]" * 1000 + "}",
        problem="nested more than 64 levels",
        where="column 74",
    ),
    RawCase("missing_outer", json.dumps({"units": "m", "holes": []}), problem="'outer' missing"),
    RawCase("outer_not_list", json.dumps({"outer": 5}), problem="expected a list", where="outer"),
    RawCase(
        "vertex_not_numbers",
        json.dumps({"outer": [[0, 0], [4, "a"], [4, 4]]}),
        problem="expected [x, y] numbers",
        where="outer, vertex 1",
    ),
    RawCase(
        "vertex_three_numbers",
        json.dumps({"outer": [[0, 0], [4, 0, 1], [4, 4]]}),
        problem="expected [x, y] numbers",
        where="outer, vertex 1",
    ),
    RawCase(
        "holes_not_list",
        json.dumps({"outer": _SQ, "holes": {"a": 1}}),
        problem="expected a list of rings",
        where="holes",
    ),
    RawCase("unknown_units", _local(_SQ, units="ft"), problem='units "ft" not supported'),
    RawCase("units_not_text", _local(_SQ, units=["m"]), problem='units ["m"] not supported'),
    RawCase("empty_outer", _local([]), problem="only 0 distinct vertices", where="outer"),
    RawCase("two_vertices", _local([[0, 0], [5, 0], [0, 0]]), problem="only 2 distinct vertices", where="outer"),
    RawCase(
        "nan_vertex",
        _local([[0, 0], [float("nan"), 0], [10, 8], [0, 8]]),
        problem="not a finite number",
        where="outer, vertex 1",
    ),
    RawCase(
        "inf_vertex",
        _local(_SQ, [[[2, 2], [3, 2], [3, float("inf")]]]),
        problem="not a finite number",
        where="holes[0], vertex 2",
    ),
    RawCase("collinear_only", _local([[0, 0], [2, 0], [4, 0], [6, 0]]), problem="zero area", where="outer"),
    RawCase(
        "bow_tie",
        _local([[0, 0], [6, 6], [6, 0], [0, 6]]),
        problem="self-intersection at (3, 3)",
        where="edge 0-1 meets edge 2-3",
    ),
    RawCase(
        "pinched",
        _local([[0, 0], [4, 0], [4, 4], [8, 4], [8, 8], [4, 8], [4, 4], [0, 4]]),
        problem="self-intersection at (4, 4)",
        where="outer",
    ),
    RawCase(
        "spike",
        _local([[0, 0], [6, 0], [6, 3], [9, 3], [6, 3], [6, 6], [0, 6]]),
        problem="doubles back",
        where="outer, vertex 3 at (9, 3)",
    ),
    RawCase(
        "fold_back",
        _local([[0, 0], [6, 0], [6, 3], [6, 1], [6, 6], [0, 6]]),
        problem="doubles back",
        where="outer, vertex 2 at (6, 3)",
    ),
    RawCase(
        "hole_outside",
        _local(_SQ, [[[12, 2], [14, 2], [14, 4], [12, 4]]]),
        problem="outside the outer ring",
        where="holes[0]",
    ),
    RawCase(
        "hole_overlaps_outer",
        _local(_SQ, [[[8, 2], [12, 2], [12, 4], [8, 4]]]),
        problem="overlaps the outer ring",
        where="holes[0], vertex",
    ),
    RawCase(
        "hole_touches_outer",
        _local(_SQ, [[[10, 2], [8, 3], [8, 2.5]]]),
        problem="touches the outer ring at (10, 2)",
        where="holes[0], vertex 0",
    ),
    RawCase(
        "hole_edge_on_outer",
        _local(_SQ, [[[2, 0], [4, 0], [4, 2], [2, 2]]]),
        problem="touches the outer ring",
        where="holes[0]",
    ),
    RawCase(
        "holes_overlap",
        _local(_SQ, [[[2, 2], [5, 2], [5, 5], [2, 5]], [[4, 4], [7, 4], [7, 6], [4, 6]]]),
        problem="overlaps holes[0]",
        where="holes[1], vertex",
    ),
    RawCase(
        "hole_in_hole",
        _local(_SQ, [[[1, 1], [7, 1], [7, 7], [1, 7]], [[3, 3], [4, 3], [4, 4], [3, 4]]]),
        problem="overlaps holes[0]",
        where="holes[1]",
    ),
    RawCase(
        "holes_touch",
        _local(_SQ, [[[2, 2], [4, 2], [4, 4], [2, 4]], [[4, 4], [6, 4], [6, 6], [4, 6]]]),
        problem="touches holes[0] at (4, 4)",
        where="holes[1], vertex 0",
    ),
    RawCase(
        "lonlat_in_local",
        _local([[5.7245, 45.1885], [5.7246, 45.1885], [5.7246, 45.1886], [5.7245, 45.1886]]),
        problem="look like lon/lat degrees",
    ),
    RawCase("kilometres_as_m", _local([[0, 0], [20000, 0], [20000, 15000], [0, 15000]]), problem="plainly not m"),
    RawCase("millimetres_as_m", _local([[0, 0], [24000, 0], [24000, 12000], [0, 12000]]), problem="plainly not m"),
    RawCase(
        "geo_metres_as_degrees",
        json.dumps({"type": "Polygon", "coordinates": [_SQ + [[0, 0]]]}),
        suffix=".geojson",
        problem="plainly not the lon/lat",
    ),
    RawCase(
        "geo_projected",
        json.dumps(
            {
                "type": "Polygon",
                "coordinates": [[[730000, 5008000], [730010, 5008000], [730010, 5008008], [730000, 5008000]]],
            }
        ),
        suffix=".geojson",
        problem="is not lon/lat",
        where="coordinates[0] (outer ring), vertex 0",
    ),
    RawCase(
        "geo_two_parts",
        json.dumps({"type": "MultiPolygon", "coordinates": [[_lonlat(_SQ)], [_lonlat(_SQ, dx=20)]]}),
        suffix=".geojson",
        problem="several disconnected parts",
        where="MultiPolygon of 2 parts",
    ),
    RawCase(
        "geo_two_features",
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {"type": "Polygon", "coordinates": [_lonlat(_SQ)]},
                    },
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {"type": "Polygon", "coordinates": [_lonlat(_SQ, 20)]},
                    },
                ],
            }
        ),
        suffix=".geojson",
        problem="several disconnected parts",
        where="features 0 and 1",
    ),
    RawCase(
        "geo_no_polygon",
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [_LON, _LAT]}}
                ],
            }
        ),
        suffix=".geojson",
        problem="no Polygon or MultiPolygon feature",
    ),
    RawCase(
        "geo_point",
        json.dumps({"type": "Point", "coordinates": [_LON, _LAT]}),
        suffix=".geojson",
        problem='GeoJSON type "Point" not supported',
    ),
    RawCase(
        "geo_bow_tie",
        _geo({"type": "Polygon", "coordinates": [_lonlat([[0, 0], [6, 6], [6, 0], [0, 6]])]}),
        suffix=".geojson",
        problem="self-intersection at (lon 5.72",
        where="features[0].geometry.coordinates[0]",
    ),
    RawCase(
        "geo_bad_crs",
        json.dumps(
            {
                "type": "Polygon",
                "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::2154"}},
                "coordinates": [_lonlat(_SQ)],
            }
        ),
        suffix=".geojson",
        problem="must be WGS84",
    ),
    RawCase(
        "wkt_two_parts",
        "MULTIPOLYGON (((0 0, 4 0, 4 4, 0 0)), ((10 0, 14 0, 14 4, 10 0)))",
        suffix=".wkt",
        problem="several disconnected parts",
    ),
    RawCase("wkt_garbage", "POLYGON ((0 0, 4 0, 4 4", suffix=".wkt", problem="not WKT"),
)

CLEANABLE_INPUTS: tuple[RawCase, ...] = (
    RawCase(
        "collinear_and_duplicates",
        _local([[0, 0], [0, 0], [5, 0], [10, 0], [10, 4], [10, 8], [10, 8], [5, 8], [0, 8], [0, 0]]),
    ),
    RawCase("clockwise_with_cw_hole", _local([[0, 0], [0, 8], [10, 8], [10, 0]], [[[2, 2], [2, 4], [4, 4], [4, 2]]])),
    RawCase("centimetres", _local([[0, 0], [1000, 0], [1000, 800], [0, 800]], units="cm")),
    RawCase("millimetres", _local([[0, 0], [10000, 0], [10000, 8000], [0, 8000]], units="mm")),
    RawCase("geo_polygon", json.dumps({"type": "Polygon", "coordinates": [_lonlat(_SQ)]}), suffix=".geojson"),
    RawCase(
        "geo_multipolygon_one_part",
        json.dumps({"type": "MultiPolygon", "coordinates": [[_lonlat(_SQ)]]}),
        suffix=".geojson",
    ),
    RawCase(
        "geo_feature",
        json.dumps(
            {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [_lonlat(_SQ)]}}
        ),
        suffix=".geojson",
    ),
    RawCase(
        "geo_collection_with_point",
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [_LON, _LAT]}},
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {"type": "Polygon", "coordinates": [_lonlat(_SQ)]},
                    },
                ],
            }
        ),
        suffix=".geojson",
    ),
    RawCase("wkt_polygon", "POLYGON ((0 0, 10 0, 10 8, 0 8, 0 0), (2 2, 2 4, 4 4, 4 2, 2 2))", suffix=".wkt"),
)
