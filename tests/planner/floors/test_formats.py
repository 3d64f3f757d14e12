"""Floor plan files are read through a registry of formats (`formats.FORMATS`) and buildings
through one of sources (`venues.VENUES`): a new one is a module and a line, here a toy of each
in this module, registered by one argument."""

import json

import pytest

from planner.errors import FloorPlanError
from planner.floors import venues
from planner.floors.building import VenueFormat, one_level_building
from planner.floors.catalogue import convex_room
from planner.floors.checks import RawFloor, RawRing, check_values
from planner.floors.floorplan import load_floor
from planner.floors.formats import FORMATS, FloorFormat
from planner.floors.formats.document import Document
from planner.floors.venues import is_venue, read_building


def _parse_csv(document: Document, origin):
    """A toy format: one ring, a line "x,y" per vertex, in metres."""
    points = tuple(tuple(float(c) for c in line.split(",")) for line in document.text.split())
    raw = RawFloor(document.source, RawRing("outer", points))
    check_values(raw)
    return raw, origin


CSV = FloorFormat("CSV rings", lambda document: document.path.suffix == ".csv", _parse_csv)
TOY_VENUE = VenueFormat(
    "toy venue", lambda path: path.is_dir() and (path / "toy.venue").exists(), lambda path, origin: BUILDING
)
BUILDING = one_level_building(convex_room(), "toy")


def test_a_registered_format_reads_its_files_and_only_then(tmp_path):
    path = tmp_path / "room.csv"
    path.write_text("0,0\n6,0\n6,4\n0,4\n")
    floor = load_floor(path, formats=(CSV, *FORMATS))
    assert floor.polygon.area == pytest.approx(24.0) and floor.name == "room"
    with pytest.raises(FloorPlanError, match=r"room\.csv: not JSON"):  # unregistered: local JSON's turn
        load_floor(path)


@pytest.mark.parametrize(
    ("name", "text", "format_name"),
    [
        ("floor.wkt", "POLYGON ((0 0, 6 0, 6 4, 0 4, 0 0))", "WKT"),
        ("floor.txt", "  polygon ((0 0, 6 0, 6 4, 0 4, 0 0))", "WKT"),
        ("floor.json", json.dumps({"type": "Polygon", "coordinates": []}), "GeoJSON"),
        ("floor.json", json.dumps({"units": "m", "outer": [[0, 0], [6, 0], [6, 4]]}), "local JSON"),
        ("floor.json", "[]", "local JSON"),
    ],
)
def test_each_file_is_claimed_by_the_first_format_that_reads_it(tmp_path, name, text, format_name):
    document = Document(tmp_path / name, text)
    assert next(f.name for f in FORMATS if f.claims(document)) == format_name


def test_a_registered_building_source_reads_its_folders(tmp_path, monkeypatch):
    (tmp_path / "toy.venue").write_text("")
    assert not is_venue(tmp_path)
    monkeypatch.setattr(venues, "VENUES", (TOY_VENUE, *venues.VENUES))
    assert is_venue(tmp_path) and read_building(tmp_path) is BUILDING
