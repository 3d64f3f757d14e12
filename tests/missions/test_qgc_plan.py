import json

import pytest
from shapely.geometry import LinearRing

from missions.build import build_missions
from missions.errors import MissionInputError
from missions.export import building_fence
from missions.mission import End, Firmware
from missions.qgc_plan import QgcPlan, plan_document, read_qgc_plan, write_qgc_plan
from planner.floors.geodesy import LocalFrame


@pytest.fixture
def qgc(plan, origin):
    mission = build_missions(plan, origin, end=End.RTL)[0][0]
    return QgcPlan(mission, 1.25, 1.25, (building_fence(plan, LocalFrame(origin)),))


def test_document_has_the_qgc_layout(qgc):
    doc = plan_document(qgc)
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and doc["groundStation"]
    m = doc["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 3, 2)
    assert m["cruiseSpeed"] == m["hoverSpeed"] == 1.25
    home = qgc.mission.home.position
    assert m["plannedHomePosition"] == [home.lat_deg, home.lon_deg, home.alt_m]
    assert [it["doJumpId"] for it in m["items"]] == list(range(1, len(qgc.mission.items) + 1))
    assert {it["type"] for it in m["items"]} == {"SimpleItem"}
    assert all(len(it["params"]) == 7 for it in m["items"])
    takeoff, speed = m["items"][0], m["items"][1]
    assert (takeoff["command"], takeoff["frame"], takeoff["AltitudeMode"]) == (22, 3, 1)
    assert takeoff["Altitude"] == takeoff["params"][6] == 1.5
    assert (speed["command"], speed["frame"], speed["params"][1]) == (178, 2, 1.25)
    assert "Altitude" not in speed
    assert m["items"][-1]["command"] == 20
    assert doc["rallyPoints"] == {"points": [], "version": 2}
    fence = doc["geoFence"]
    assert fence["version"] == 2 and fence["circles"] == []
    (poly,) = fence["polygons"]
    assert poly["inclusion"] is True and poly["version"] == 1 and len(poly["polygon"]) == 4
    ring = LinearRing([(lon, lat) for lat, lon in poly["polygon"]])
    assert not ring.is_ccw  # QGC: clockwise on the map


@pytest.mark.parametrize("firmware", list(Firmware))
def test_round_trip_is_exact(plan, origin, tmp_path, firmware):
    fence = building_fence(plan, LocalFrame(origin))
    for mission in build_missions(plan, origin, firmware=firmware)[0]:
        qgc = QgcPlan(mission, 2.0, 1.5, (fence,))
        path = write_qgc_plan(qgc, tmp_path / f"{mission.drone}.plan")
        back = read_qgc_plan(path)
        assert back == qgc
        assert back.mission.to_wire() == mission.to_wire()


def _bad(tmp_path, qgc, edit):
    doc = plan_document(qgc)
    edit(doc)
    path = tmp_path / "bad.plan"
    path.write_text(json.dumps(doc, indent=2))
    return path


@pytest.mark.parametrize(
    "edit, field, on_line",
    [
        (lambda d: d.update(fileType="Mission"), "fileType", '"fileType": "Mission"'),
        (lambda d: d["mission"].update(firmwareType=0), "mission.firmwareType", '"firmwareType": 0'),
        (lambda d: d["mission"]["items"][2].update(command=183), "mission.items[2].command", '"command": 183'),
        (lambda d: d["mission"]["items"][2]["params"].__setitem__(4, "47"), "mission.items[2].params[4]", '"47"'),
        (lambda d: d["mission"]["items"][0]["params"].__setitem__(0, 15), "mission.items[0].params[0]", "15"),
        (lambda d: d["mission"]["items"][3].update(type="ComplexItem"), "mission.items[3].type", '"ComplexItem"'),
        (lambda d: d["mission"].pop("plannedHomePosition"), "mission.plannedHomePosition", '"mission": {'),
    ],
)
def test_errors_name_the_line_and_field(qgc, tmp_path, edit, field, on_line):
    path = _bad(tmp_path, qgc, edit)
    with pytest.raises(MissionInputError) as err:
        read_qgc_plan(path)
    line = err.value.line
    assert str(err.value).startswith(f"{path}:{line}: field {field}: ")
    assert err.value.exit_code == 2 and err.value.field == field
    assert on_line in path.read_text().splitlines()[line - 1]


def test_json_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "broken.plan"
    path.write_text('{\n  "fileType": "Plan",\n  "version": 1,,\n}\n')
    with pytest.raises(MissionInputError, match=rf"^{path}:3: not JSON"):
        read_qgc_plan(path)


def test_round_trip_south_west(make_plan, tmp_path):
    from planner.floors.geodesy import GeoOrigin

    origin = GeoOrigin(-33.4489, -70.6693, 570.0)
    plan = make_plan(origin=origin)
    for mission in build_missions(plan, origin, firmware=Firmware.PX4, end=End.LAND)[0]:
        qgc = QgcPlan(mission, 1.0, 1.0, (building_fence(plan, LocalFrame(origin)),))
        assert read_qgc_plan(write_qgc_plan(qgc, tmp_path / "m.plan"), drone=mission.drone) == qgc
