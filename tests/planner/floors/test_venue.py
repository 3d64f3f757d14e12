"""Buildings of several levels: the IMDF and OSM indoor readers, each level's Floor, connectors,
inferred doors, `fleet inspect` on a building, and one-line errors naming the feature id."""

import dataclasses
import json
import shutil
import zipfile
from pathlib import Path

import pytest
from shapely.geometry import Point, Polygon

from fleet.cli import main
from planner.errors import VenueError
from planner.floors.building import Level, Unit, level_floor
from planner.floors.doors import infer_doors, infer_level_doors
from planner.floors.floorplan import load_floor
from planner.floors.flyable import flyable_space
from planner.floors.imdf import read_imdf
from planner.floors.osm_indoor import parse_levels, read_osm
from planner.floors.venues import read_building

DATA = Path(__file__).resolve().parent / "data"
IMDF = DATA / "imdf-two-level"
OSM = DATA / "indoor-two-level.osm"


def copy_venue(tmp_path: Path) -> Path:
    return Path(shutil.copytree(IMDF, tmp_path / "venue"))


def edit(venue: Path, kind: str, change) -> None:
    path = venue / f"{kind}.geojson"
    doc = json.loads(path.read_text())
    change(doc["features"])
    path.write_text(json.dumps(doc))


def test_imdf_levels_units_openings_connector():
    b = read_imdf(IMDF)
    assert [(lv.ordinal, lv.name, lv.elevation_m) for lv in b.levels] == [(0, "L0", 0.0), (1, "L1", 3.5)]
    assert [sorted(u.category for u in lv.units) for lv in b.levels] == [["room", "room", "stairs", "walkway"]] * 2
    assert [len(lv.openings) for lv in b.levels] == [3, 3]
    (c,) = b.connectors
    assert (c.id, c.category, c.level_ids, c.unit_ids) == (
        "stairs-0-1",
        "stairs",
        ("level-0", "level-1"),
        ("stairs-0", "stairs-1"),
    )
    assert [f.area for f in c.footprints] == [pytest.approx(12.0, abs=0.2)] * 2  # 3 x 4 m
    assert not c.inferred


def test_level_floor_walls_doors_and_fixtures():
    b = read_imdf(IMDF)
    lv0 = b.levels[0]
    lf = level_floor(b, lv0)
    assert lf.unreached == ()
    assert len(lf.floor.holes) == 1  # the kiosk
    assert 75 < lf.floor.polygon.area < 78  # 84 m2 of units less 0.1 m of wall inside each, the kiosk, plus doors
    assert level_floor(b, lv0, fixtures=False).floor.holes == ()
    # without its openings every room is walled in: only the largest unit (the walkway) is left
    shut = level_floor(b, dataclasses.replace(lv0, openings=()))
    assert sorted(shut.unreached) == ["room-a-0", "room-b-0", "stairs-0"]


def test_zip_reads_like_the_folder_and_needs_a_manifest(tmp_path):
    good, bad = tmp_path / "venue.zip", tmp_path / "nomanifest.zip"
    with zipfile.ZipFile(good, "w") as z, zipfile.ZipFile(bad, "w") as y:
        for p in IMDF.iterdir():
            z.write(p, p.name)
            if p.name != "manifest.json":
                y.write(p, p.name)
    a, b = read_imdf(IMDF), read_imdf(good)
    assert [len(lv.units) for lv in a.levels] == [len(lv.units) for lv in b.levels]
    assert a.connectors[0].footprints[0].equals(b.connectors[0].footprints[0])
    with pytest.raises(VenueError, match="the zip holds no IMDF manifest.json"):
        read_imdf(bad)


def _unit_on_no_level(fs):
    fs[1]["properties"]["level_id"] = "level-9"


def _opening_off_units(fs):
    fs[0]["geometry"]["coordinates"] = [[5.7, 45.1885], [5.70001, 45.1885]]


def _level_no_units(fs):
    fs.append({**fs[0], "id": "level-7", "properties": {**fs[0]["properties"], "ordinal": 7}})


def _ordinal_twice(fs):
    fs[1]["properties"]["ordinal"] = 0


def _missing_destination(fs):
    fs[0]["properties"]["destination"]["id"] = "stairs-5"


BAD = [
    ("unit", _unit_on_no_level, "unit room-a-0: on no level (level_id 'level-9' is no level)"),
    ("opening", _opening_off_units, "opening door-a-0: not on the boundary of any unit of level level-0"),
    ("level", _level_no_units, "level level-7 (L0): no units"),
    ("level", _ordinal_twice, "level level-1: ordinal 0 given twice for building building-1 (also level level-0)"),
    ("relationship", _missing_destination, "relationship stairs-0-1: names missing feature(s) stairs-5"),
]


@pytest.mark.parametrize(("kind", "change", "message"), BAD, ids=[b[2].split(":")[1].strip() for b in BAD])
def test_bad_venue_one_line_exit_2(kind, change, message, tmp_path, capsys):
    venue = copy_venue(tmp_path)
    edit(venue, kind, change)
    assert main(["inspect", str(venue)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == f"fleet inspect: error: {venue}: {message}\n"


def test_zip_without_manifest_exit_2(tmp_path, capsys):
    bad = tmp_path / "venue.zip"
    with zipfile.ZipFile(bad, "w") as z:
        z.write(IMDF / "unit.geojson", "unit.geojson")
    assert main(["inspect", str(bad)]) == 2
    assert capsys.readouterr().err == f"fleet inspect: error: {bad}: the zip holds no IMDF manifest.json\n"


def test_inspect_building_lines(capsys):
    assert main(["inspect", str(IMDF)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"building   {IMDF} (Two-level test venue): 2 level(s)"
    assert out[1].startswith("level      0 'L0' at 0 m: 4 units (room 2, stairs 1, walkway 1); openings 3; floor 7")
    assert out[1].endswith(", 1 holes, 0 units left out")
    assert out[3:] == [
        "units      room 4, stairs 2, walkway 2",
        "openings   6 in the data",
        "connectors 1 (stairs 1)",
        "  stairs stairs-0-1: levels L0 - L1",
    ]


def test_no_openings_refused_then_inferred(tmp_path, capsys):
    venue = copy_venue(tmp_path)
    (venue / "opening.geojson").unlink()
    assert main(["inspect", str(venue)]) == 2
    err = capsys.readouterr().err
    assert (
        err == f"fleet inspect: error: {venue}: the data has no openings (doors): give --doors infer to put them in\n"
    )
    assert main(["inspect", str(venue), "--doors", "infer", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    # the walkway shares a wall with room a, room b and the stairs on each level
    assert [(lv["openings"], lv["doors_inferred"], lv["units_unreached"]) for lv in s["levels"]] == [(0, 3, [])] * 2
    assert s["doors_inferred"] == 6
    assert main(["inspect", str(venue), "--doors", "infer", "--door-width", "4.5"]) == 0
    text = capsys.readouterr().out
    # room b (4 m of shared wall) gets no 4.5 m door; room a (5 m) does
    assert "openings 0 + 1 inferred" in text and "6 doors" not in text and "2 doors inferred (4.5 m wide)" in text


def test_inferred_doors_lie_on_the_shared_wall():
    b = read_imdf(IMDF)
    b = dataclasses.replace(b, levels=tuple(dataclasses.replace(lv, openings=()) for lv in b.levels))
    doors = infer_doors(b, door_m=0.9).levels[0].openings
    assert sorted(d.id for d in doors) == [
        "door:walkway-0|room-a-0",
        "door:walkway-0|room-b-0",
        "door:walkway-0|stairs-0",
    ]
    walkway = next(u for u in b.levels[0].units if u.id == "walkway-0").polygon
    for d in doors:
        assert abs(d.line.length - 0.9) < 1e-6
        assert walkway.boundary.distance(d.line) < 1e-3
        assert d.line.bounds[1] == pytest.approx(d.line.bounds[3], abs=1e-3)  # along the y = 3 m wall


def test_osm_levels_units_doors_connector():
    b = read_osm(OSM)
    assert [(lv.ordinal, lv.name) for lv in b.levels] == [(0, "Ground"), (1, "First")]
    assert [sorted((u.id, u.category) for u in lv.units) for lv in b.levels] == [
        [("way/100", "walkway"), ("way/101", "room"), ("way/102", "stairs")],
        [("way/100", "walkway"), ("way/101", "room"), ("way/102", "stairs"), ("way/103", "room")],
    ]
    assert [sorted(o.id for o in lv.openings) for lv in b.levels] == [
        ["node/13", "node/8"],
        ["node/12", "node/13", "node/8"],
    ]
    (c,) = b.connectors
    assert (c.id, c.category, c.level_ids) == ("way/102", "stairs", ("0", "1"))
    assert [level_floor(b, lv).unreached for lv in b.levels] == [(), ()]


def test_osm_level_without_units(tmp_path):
    text = OSM.read_text().replace(
        '<tag k="level" v="1"/><tag k="name" v="First"/>', '<tag k="level" v="4"/><tag k="name" v="Roof"/>'
    )
    path = tmp_path / "roof.osm"
    path.write_text(text)
    with pytest.raises(VenueError, match=r"roof.osm: level 4 \(Roof\): no units$"):
        read_osm(path)


@pytest.mark.parametrize(
    ("text", "levels"), [("1", (1,)), ("1;2", (1, 2)), ("0-3", (0, 1, 2, 3)), ("-2--1", (-2, -1)), ("3;0-1", (0, 1, 3))]
)
def test_level_lists_and_ranges(text, levels):
    assert parse_levels(text, "way/1") == levels


def test_level_not_whole():
    with pytest.raises(VenueError, match=r"way/1: level '0.5' is not a list of whole numbers"):
        parse_levels("0.5", "way/1")


def test_floor_file_is_a_one_level_building():
    b = read_building(Path(__file__).resolve().parents[3] / "examples/generated/office-1-04.json")
    (lv,) = b.levels
    assert lv.floor is not None and level_floor(b, lv).floor is lv.floor and not b.needs_openings


def test_inferred_door_is_straight_where_the_shared_wall_turns_a_corner():
    walkway = Unit("w", "walkway", "0", Polygon([(0, 0), (2, 0), (2, 2), (0, 2)]))
    room = Unit("r", "room", "0", Polygon([(2, 0), (4, 0), (4, 4), (0, 4), (0, 2), (2, 2)]))  # round its corner
    (door,) = infer_level_doors(Level("0", 0, "0", 0.0, (walkway, room)))
    (a, b) = door.line.coords
    assert door.line.length == pytest.approx(0.9) and Point(a).distance(Point(b)) == pytest.approx(0.9)


def test_osm_elevator_way_without_indoor_and_restrooms(tmp_path):
    text = OSM.read_text().replace(
        '<tag k="indoor" v="room"/><tag k="stairs" v="yes"/>', '<tag k="highway" v="elevator"/>'
    )
    text = text.replace('<tag k="name" v="Store"/>', '<tag k="amenity" v="toilets"/><tag k="female" v="yes"/>')
    path = tmp_path / "lift.osm"
    path.write_text(text)
    b = read_osm(path)
    assert sorted(u.category for u in b.levels[1].units) == ["elevator", "restroom.female", "room", "walkway"]
    assert [(c.id, c.category, c.level_ids) for c in b.connectors] == [("way/102", "elevator", ("0", "1"))]


def test_plan_one_level_of_a_building(tmp_path, capsys):
    assert main(["plan", str(IMDF), "-o", str(tmp_path / "b"), "--level", "3"]) == 2
    assert capsys.readouterr().err == f"fleet plan: error: {IMDF}: no level 3 (levels 0, 1)\n"
    argv = ["plan", str(IMDF), "-o", str(tmp_path / "c"), "--level", "1", "--position-error", "0", "--quiet"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert (
        out.startswith("planned Two-level test venue level L1, position error 0 m: 1 drone") and "verified True" in out
    )
    plan = json.loads((tmp_path / "c" / "plan.json").read_text())
    assert plan["environment"]["outer"]


def test_real_osm_excerpt_inferred_doors_open_every_room():
    """Eleven OSM ways of the osmtoimdf building (ODbL, see the NOTICE beside them): no openings in
    the data; every inferred door is a straight 0.9 m and opens its room to the drones."""
    b = read_osm(DATA / "osmtoimdf-level5-excerpt.osm")
    assert b.needs_openings
    opened = infer_doors(b)
    (lv,) = opened.levels
    assert len(lv.openings) == 12
    for d in lv.openings:
        (a, z) = d.line.coords
        assert Point(a).distance(Point(z)) == pytest.approx(0.9)
    lf = level_floor(opened, lv)
    assert lf.unreached == ()
    space = flyable_space(lf.floor)
    assert len(space.components) == 1 and space.report() == ()


@pytest.mark.parametrize(
    ("node", "message"),
    [
        ('lat="45.18850000" lon="east"', "node/1: lat/lon are not numbers"),
        ('lat="45.1885" lon="572.45"', "is not lon/lat"),
    ],
)
def test_osm_bad_node_one_line(node, message, tmp_path):
    path = tmp_path / "bad.osm"
    path.write_text(OSM.read_text().replace('lat="45.18850000" lon="5.72450000"', node, 1))
    with pytest.raises(VenueError, match=message):
        read_osm(path)


def test_levels_out_writes_floors_that_load(tmp_path, capsys):
    assert main(["inspect", str(IMDF), "--levels-out", str(tmp_path / "levels"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    for lv in s["levels"]:
        floor = load_floor(tmp_path / "levels" / f"level-{lv['ordinal']}.json")
        assert floor.polygon.area == pytest.approx(lv["floor_m2"], rel=1e-3)


def test_plan_every_level_of_a_building_and_verify_it(tmp_path, capsys):
    """Without --level: every level, its stair landings held, verified through the stairs."""
    out = tmp_path / "all"
    assert main(["plan", str(IMDF), "-o", str(out), "--position-error", "0", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("planned Two-level test venue: 2 levels, 1 portals (stairs, lifts), ")
    assert "(1 at landings)" in text and "verified True" in text
    building = json.loads((out / "building_plan.json").read_text())
    assert building["format"] == "pursuit-building-plan/1" and building["stats"]["verified"] is True
    assert [lv["ordinal"] for lv in building["levels"]] == [0, 1]
    # each level's drones take off on it: its plan's anchor (their homes) is raised to the level
    low, high = (lv["plan"]["origin"]["alt"] for lv in building["levels"])
    assert high - low == pytest.approx(building["levels"][1]["elevation_m"] - building["levels"][0]["elevation_m"])
    assert building["levels"][1]["elevation_m"] > building["levels"][0]["elevation_m"]
    for lv in building["levels"]:
        level_plan = json.loads((out / "levels" / str(lv["ordinal"]) / "plan.json").read_text())
        assert level_plan["drones"] == lv["plan"]["drones"]
        assert (out / "levels" / str(lv["ordinal"]) / "plan.png").is_file()
    assert main(["verify", str(out), "--seeds", "1"]) == 0
    assert "VERIFIED: every timing (2) clears every level, through the portals" in capsys.readouterr().out
    assert main(["plan", str(IMDF), "-o", str(tmp_path / "s"), "--start", "1,1"]) == 2
    assert "--start names a point on one level: give --level with it" in capsys.readouterr().err
    assert main(["plan", str(IMDF), "-o", str(tmp_path / "e"), "--endurance", "300"]) == 2
    assert "a whole building's plan is not fitted to an endurance yet" in capsys.readouterr().err
