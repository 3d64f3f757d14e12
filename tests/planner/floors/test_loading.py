"""Loading real floors and every accepted format; orientation, cleaning, units, GeoJSON frames."""

import json
from pathlib import Path

import pytest
from shapely.geometry import Point, Polygon

from planner.floors.catalogue import CLEANABLE_INPUTS
from planner.floors.checks import RawRing, clean_ring
from planner.floors.floorplan import load_floor
from planner.floors.geodesy import GeoOrigin, LocalFrame

REPO = Path(__file__).resolve().parents[3]
EXAMPLES = sorted((REPO / "examples").glob("*/*.json")) + sorted((REPO / "examples").glob("*/*.geojson"))
SHARED = REPO.parent / "shared" / "floorplans"
GENERATED_ORIGIN = GeoOrigin(45.1885, 5.7245)


def shared_floors():
    if not SHARED.is_dir():
        return []
    floors = sorted(SHARED.glob("*/*.json")) + sorted(SHARED.glob("*/*.geojson"))
    return [p for p in floors if not p.name.endswith(".plan.json")]  # witnesses/ holds plans too


def assert_well_formed(floor):
    poly = floor.polygon
    assert poly.is_valid and poly.area > 0
    assert Polygon(floor.outer).exterior.is_ccw
    assert all(not Polygon(h).exterior.is_ccw for h in floor.holes)
    for ring in (floor.outer, *floor.holes):
        assert len(ring) >= 3 and ring[0] != ring[-1]
        assert len(set(ring)) == len(ring)


def test_examples_are_bundled():
    names = {p.name for p in EXAMPLES}
    assert any(p.parent.name == "houseexpo" for p in EXAMPLES)
    assert {"office-1-04.json", "office-1-04.geojson"} <= names
    assert (REPO / "examples" / "houseexpo" / "LICENSE").read_text().startswith("MIT License")


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_load_valid(path):
    assert_well_formed(load_floor(path))
    assert_well_formed(load_floor(path, simplify_m=0))


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/floorplans not present")
def test_all_shared_floors_load_valid():
    paths = shared_floors()
    assert len(paths) > 250
    for path in paths:
        assert_well_formed(load_floor(path))


@pytest.mark.parametrize("case", CLEANABLE_INPUTS, ids=lambda c: c.name)
def test_cleanable_inputs(case, tmp_path):
    floor = load_floor(case.write(tmp_path))
    assert_well_formed(floor)
    assert len(floor.outer) == 4
    if case.suffix == ".geojson":  # the 10 m x 8 m square, placed roughly in degrees
        assert floor.polygon.area == pytest.approx(80, rel=0.01)
        assert floor.origin is not None
    else:
        assert floor.polygon.area == pytest.approx(80 - 4 * len(floor.holes))
        assert floor.origin is None


def test_clean_ring_keeps_file_indices():
    ring = RawRing("outer", ((0, 0), (0, 0), (2, 0), (4, 0), (4, 3), (4, 3), (0, 3), (0, 0)))
    clean = clean_ring(ring)
    assert clean.points == ((0, 0), (4, 0), (4, 3), (0, 3))
    assert clean.index == (1, 3, 5, 6)


def test_units_are_converted(tmp_path):
    ring_m = [[0, 0], [7.5, 0], [7.5, 3.25], [0, 3.25]]
    areas = []
    for units, k in (("m", 1), ("cm", 100), ("mm", 1000)):
        path = tmp_path / f"{units}.json"
        path.write_text(json.dumps({"units": units, "outer": [[x * k, y * k] for x, y in ring_m]}))
        floor = load_floor(path)
        assert floor.polygon.bounds == pytest.approx((0, 0, 7.5, 3.25))
        areas.append(floor.polygon.area)
    assert areas == pytest.approx([7.5 * 3.25] * 3)


def _pairs():
    pairs = [(REPO / "examples/generated/office-1-04.json", REPO / "examples/generated/office-1-04.geojson")]
    if SHARED.is_dir():
        pairs += [(p, p.with_suffix(".geojson")) for p in sorted((SHARED / "generated").glob("*.json"))]
    return pairs


@pytest.mark.parametrize("local,geo", _pairs(), ids=lambda p: p.parent.parent.name + "/" + p.name)
def test_geojson_matches_local_json_within_1cm(local, geo):
    for simplify_m in (0.0, 0.03):
        a = load_floor(local, simplify_m=simplify_m)
        b = load_floor(geo, origin=GENERATED_ORIGIN, simplify_m=simplify_m)
        assert b.origin == GENERATED_ORIGIN
        assert len(a.holes) == len(b.holes)
        assert a.polygon.hausdorff_distance(b.polygon) < 0.01
        assert a.polygon.symmetric_difference(b.polygon).area < 0.01 * a.polygon.length


def test_geojson_default_origin_is_centroid():
    floor = load_floor(REPO / "examples/generated/office-1-04.geojson")
    local = load_floor(REPO / "examples/generated/office-1-04.json")
    assert Polygon(floor.outer).centroid.distance(Point(0, 0)) < 0.01  # centred on the outer ring
    assert floor.polygon.area == pytest.approx(local.polygon.area, rel=1e-4)
    # the recorded origin maps the floor back onto its lon/lat
    frame = LocalFrame(floor.origin)
    lon, lat = frame.to_geo(*floor.outer[0])
    data = json.loads((REPO / "examples/generated/office-1-04.geojson").read_text())
    ring = data["features"][0]["geometry"]["coordinates"][0]
    nearest = min(ring, key=lambda p: (p[0] - lon) ** 2 + (p[1] - lat) ** 2)
    assert abs(nearest[0] - lon) < 1e-7 and abs(nearest[1] - lat) < 1e-7


def test_local_origin_is_recorded():
    floor = load_floor(REPO / "examples/generated/office-1-04.json", origin=GENERATED_ORIGIN)
    assert floor.origin == GENERATED_ORIGIN


def test_geojson_forms_agree(tmp_path):
    data = json.loads((REPO / "examples/generated/office-1-04.geojson").read_text())
    geometry = data["features"][0]["geometry"]
    forms = {
        "polygon": geometry,
        "multipolygon": {"type": "MultiPolygon", "coordinates": [geometry["coordinates"]]},
        "feature": data["features"][0],
        "collection": data,
    }
    floors = []
    for name, doc in forms.items():
        path = tmp_path / f"{name}.geojson"
        path.write_text(json.dumps(doc))
        floors.append(load_floor(path, origin=GENERATED_ORIGIN))
    assert all(f.outer == floors[0].outer and f.holes == floors[0].holes for f in floors)


def test_wkt_matches_json(tmp_path):
    local = load_floor(REPO / "examples/generated/warehouse-1-07.json", simplify_m=0)
    path = tmp_path / "warehouse.wkt"
    path.write_text(local.polygon.wkt)
    floor = load_floor(path, simplify_m=0)
    assert floor.outer == local.outer and floor.holes == local.holes
