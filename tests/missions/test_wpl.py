import pytest
from pymavlink import mavwp

from missions.build import build_missions
from missions.errors import MissionInputError
from missions.mission import End, Firmware
from missions.wpl import HEADER, format_wpl, read_wpl, write_wpl


@pytest.fixture
def missions(plan, origin):
    return build_missions(plan, origin, end=End.LAND)[0]


@pytest.mark.parametrize("firmware", list(Firmware))
def test_round_trip_is_exact(plan, origin, tmp_path, firmware):
    for mission in build_missions(plan, origin, firmware=firmware)[0]:
        path = write_wpl(mission, tmp_path / f"{mission.drone}.waypoints")
        back = read_wpl(path, firmware=firmware)
        assert back == mission
        assert back.to_wire() == mission.to_wire()


def test_layout_home_row_and_seven_decimals(missions):
    text = format_wpl(missions[0])
    lines = text.splitlines()
    assert lines[0] == HEADER
    rows = [line.split("\t") for line in lines[1:]]
    assert all(len(r) == 12 for r in rows)
    assert [int(r[0]) for r in rows] == list(range(len(rows)))
    home = rows[0]
    assert home[1:4] == ["1", "0", "16"]  # current, GLOBAL, NAV_WAYPOINT
    assert float(home[10]) == missions[0].home.position.alt_m
    for r in rows:
        for col in (8, 9):
            assert len(r[col].split(".")[1]) == 7
    assert [r[2] for r in rows[1:] if r[3] == "16"] and all(r[2] == "3" for r in rows[1:] if r[3] == "16")


def test_pymavlink_loader_reads_our_files(missions, tmp_path):
    for mission in missions:
        path = write_wpl(mission, tmp_path / "m.waypoints")
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(path)) == len(mission.items) + 1
        wire = [mission.home.to_wire(0)] + [it.to_wire(i) for i, it in enumerate(mission.items, 1)]
        for i, w in enumerate(wire):
            got = loader.wp(i)
            assert (got.seq, got.command) == (w.seq, w.command)
            assert round(got.x * 1e7) == w.x and round(got.y * 1e7) == w.y
            assert got.z == pytest.approx(w.z)
            assert (got.param1, got.param2, got.param3, got.param4) == pytest.approx(
                (w.param1, w.param2, w.param3, w.param4)
            )


def test_reads_space_separated_and_comment_lines(missions, tmp_path):
    text = format_wpl(missions[0]).replace("\t", "  ")
    lines = text.splitlines()
    lines.insert(2, "# a comment from MAVProxy")
    path = tmp_path / "d1.waypoints"
    path.write_text("\n".join(lines) + "\n")
    assert read_wpl(path, firmware=Firmware.ARDUPILOT) == missions[0]


def _corrupt(tmp_path, mission, line_no, col, value):
    lines = format_wpl(mission).splitlines()
    cols = lines[line_no - 1].split("\t")
    cols[col] = value
    lines[line_no - 1] = "\t".join(cols)
    path = tmp_path / "bad.waypoints"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize(
    "line_no, col, value, field",
    [
        (4, 8, "47.3x", "LATITUDE"),
        (5, 9, "200.0", "LONGITUDE"),
        (3, 4, "1", "PARAM1"),  # takeoff with a pitch we do not write
        (6, 3, "183", "COMMAND"),  # DO_SET_SERVO is not ours
        (6, 2, "0", "COORD_FRAME"),  # absolute altitude
        (5, 0, "9", "INDEX"),
        (7, 11, "2", "AUTOCONTINUE"),
        (2, 3, "22", "COMMAND"),  # home that is not a waypoint
    ],
)
def test_errors_name_line_and_field(missions, tmp_path, line_no, col, value, field):
    path = _corrupt(tmp_path, missions[0], line_no, col, value)
    with pytest.raises(MissionInputError) as err:
        read_wpl(path, firmware=Firmware.ARDUPILOT)
    msg = str(err.value)
    assert msg.startswith(f"{path}:{line_no}: field {field}: ")
    assert err.value.exit_code == 2 and err.value.line == line_no and err.value.field == field


def test_errors_header_and_columns(missions, tmp_path):
    path = tmp_path / "x.waypoints"
    path.write_text("QGC WPL 100\n")
    with pytest.raises(MissionInputError, match=r":1: expected header"):
        read_wpl(path, firmware=Firmware.PX4)
    path.write_text(format_wpl(missions[0]) + "9\t0\t3\t16\n")
    with pytest.raises(MissionInputError, match=rf":{len(missions[0].items) + 3}: expected 12"):
        read_wpl(path, firmware=Firmware.PX4)
    with pytest.raises(MissionInputError, match="cannot read"):
        read_wpl(tmp_path / "missing.waypoints", firmware=Firmware.PX4)


@pytest.mark.parametrize(
    "origin_deg", [(-35.363262, 149.165237, 584.0), (40.7128, -74.006, 10.0), (-0.0000001, -0.0000004, 0.0)]
)
def test_round_trip_in_every_hemisphere(make_plan, tmp_path, origin_deg):
    from planner.floors.geodesy import GeoOrigin

    origin = GeoOrigin(*origin_deg)
    for mission in build_missions(make_plan(origin=origin), origin, end=End.RTL)[0]:
        path = write_wpl(mission, tmp_path / f"{mission.drone}.waypoints")
        assert read_wpl(path, firmware=Firmware.ARDUPILOT) == mission
        loader = mavwp.MAVWPLoader()
        loader.load(str(path))
        assert [(round(w.x * 1e7), round(w.y * 1e7)) for w in loader.wpoints] == [
            (w.x, w.y) for w in [mission.home.to_wire(0)] + [i.to_wire(1) for i in mission.items]
        ]


def test_extreme_coordinates_are_written_exactly(tmp_path):
    from missions.items import Home, Position, Waypoint
    from missions.mission import Mission

    points = [(-5, -1), (899999999, 1800000000), (-900000000, -1800000000), (0, 10000000), (-10000000, 7)]
    mission = Mission(
        "x",
        Firmware.PX4,
        Home(Position(0, 0, -12.25)),
        tuple(Waypoint(Position(lat, lon, 1e-3)) for lat, lon in points),
    )
    text = format_wpl(mission)
    assert "\t-0.0000005\t-0.0000001\t" in text and "\t-180.0000000\t" in text
    path = tmp_path / "x.waypoints"
    path.write_text(text)
    assert read_wpl(path, firmware=Firmware.PX4) == mission
