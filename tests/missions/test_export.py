import json

import pytest

from fleet.cli import main
from missions.errors import MissionInputError
from missions.export import write_missions
from missions.mission import Firmware
from missions.mission_map import read_mission_map
from missions.qgc_plan import read_qgc_plan
from missions.wpl import read_wpl
from planner.plan_file import write_plan


def test_write_missions_files_agree_with_the_map(plan, tmp_path):
    paths = write_missions(plan, tmp_path, firmware="px4", end="land")
    mdir = tmp_path / "missions"
    assert sorted(p.name for p in paths) == sorted(
        ["d1.waypoints", "d1.plan", "d2.waypoints", "d2.plan", "fence.json", "mission_map.json"]
    )
    assert all(p.parent == mdir and p.exists() for p in paths)
    mmap = read_mission_map(mdir / "mission_map.json")
    assert mmap.firmware is Firmware.PX4 and mmap.origin == plan.origin
    for entry in mmap.drones:
        wpl = read_wpl(mdir / entry.waypoints_file, firmware=mmap.firmware)
        qgc = read_qgc_plan(mdir / entry.plan_file)
        assert wpl == qgc.mission
        assert entry.mission_count == len(wpl.to_wire())
        assert qgc.cruise_speed_m_s == plan.speed_m_s


def test_origin_argument_overrides_and_is_required(make_plan, origin, tmp_path):
    bare = make_plan(origin=None)
    with pytest.raises(MissionInputError, match="no origin"):
        write_missions(bare, tmp_path)
    write_missions(bare, tmp_path, origin=origin)
    assert read_mission_map(tmp_path / "missions" / "mission_map.json").origin == origin


@pytest.mark.parametrize("kw", [{"firmware": "inav"}, {"end": "crash"}])
def test_bad_choices(plan, tmp_path, kw):
    with pytest.raises(MissionInputError, match="expected one of"):
        write_missions(plan, tmp_path, **kw)


def test_mission_map_round_trip(plan, tmp_path):
    write_missions(plan, tmp_path)
    path = tmp_path / "missions" / "mission_map.json"
    mmap = read_mission_map(path)
    assert mmap.to_json() == json.loads(path.read_text())
    d1 = mmap.drone("d1")
    assert d1.holds[0].wait_for[0].drone == "d2"


def test_fleet_missions_command(make_plan, tmp_path, capsys):
    write_plan(make_plan(origin=None), tmp_path / "plan.json")
    out = tmp_path / "out"
    assert main(["missions", str(tmp_path / "plan.json"), "-o", str(out)]) == 2
    assert "no origin" in capsys.readouterr().err
    assert (
        main(
            [
                "missions",
                str(tmp_path / "plan.json"),
                "--origin",
                "47.39,8.54,488",
                "--firmware",
                "px4",
                "--end",
                "rtl",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert "wrote 2 missions" in capsys.readouterr().out
    assert read_mission_map(out / "missions" / "mission_map.json").firmware is Firmware.PX4
    assert main(["missions", str(tmp_path / "plan.json"), "--origin", "47.39", "-o", str(out)]) == 2
    assert "error: --origin: expected LAT,LON" in capsys.readouterr().err


def test_mission_map_errors_name_line_and_field(plan, tmp_path):
    write_missions(plan, tmp_path)
    path = tmp_path / "missions" / "mission_map.json"
    path.write_text(path.read_text().replace('"end": "hold"', '"end": "loop"'))
    with pytest.raises(MissionInputError) as err:
        read_mission_map(path)
    assert err.value.field == "end" and '"end": "loop"' in path.read_text().splitlines()[err.value.line - 1]
    assert str(err.value).startswith(f"{path}:{err.value.line}: field end: ")
