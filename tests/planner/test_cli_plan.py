"""`fleet plan` end to end: files written, exit statuses, one-line errors."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from fleet.cli import main
from planner.floors.catalogue import BAD_INPUTS, convex_room, pillar_room, pinwheel
from planner.plan_file import read_plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HOUSE = EXAMPLES / "houseexpo" / "1f99717550c31ae321ca2313edceedcc.json"


def _floor_file(tmp_path, floor, name="floor.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"units": "m", **floor.to_json()}))
    return path


def test_plan_writes_verified_plan_picture_and_debug(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["plan", str(HOUSE), "-o", str(out), "--drones", "1", "--speed", "2", "--alt", "2.5"]) == 0
    plan = read_plan(out / "plan.json")
    assert plan.stats["verified"] is True
    assert plan.speed_m_s == 2.0 and plan.altitude_m == 2.5 and plan.origin is None
    assert plan.stats["makespan_s"] == pytest.approx(plan.stats["path_length_m"] / 2, abs=1e-3)
    assert (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    debug = json.loads((out / "planner_debug.json").read_text())
    assert debug["critical_points"] and debug["visibility_graph"]["nodes"] == len(debug["critical_points"])
    assert debug["surveillance_graph"]["route"][0] in range(len(debug["critical_points"]))
    assert "verified True" in capsys.readouterr().out
    assert main(["verify", str(out / "plan.json")]) == 0


def test_team_starts_apart_from_one_start_or_one_per_drone(tmp_path, capsys):
    from planner.floors.catalogue import rack_hall

    floor = _floor_file(tmp_path, rack_hall())
    assert main(["plan", str(floor), "-o", str(tmp_path / "one"), "--start", "1,1"]) == 0
    starts = [(d.waypoints[0].x, d.waypoints[0].y) for d in read_plan(tmp_path / "one" / "plan.json").drones]
    assert (1.0, 1.0) in starts and len(starts) == 2 and math.dist(*starts) >= 1.1
    assert main(["plan", str(floor), "-o", str(tmp_path / "two"), "--start", "1,1", "--start", "5,1"]) == 0
    plan = read_plan(tmp_path / "two" / "plan.json")
    assert [(d.waypoints[0].x, d.waypoints[0].y) for d in plan.drones] == [(1.0, 1.0), (5.0, 1.0)]
    assert plan.stats["verified"] is True
    capsys.readouterr()
    assert main(["plan", str(floor), "-o", str(tmp_path / "bad"), "--start", "1,1", "--start", "1.5,1"]) == 2
    assert "0.50 m apart: drones need 1.10 m" in capsys.readouterr().err


def test_auto_tries_one_drone_first(tmp_path):
    out = tmp_path / "out"
    assert main(["plan", str(HOUSE), "-o", str(out)]) == 0
    plan = read_plan(out / "plan.json")
    assert plan.stats["method"] == "single drone" and len(plan.drones) == 1 and plan.stats["verified"]
    debug = json.loads((out / "planner_debug.json").read_text())
    assert debug["attempts"][0]["drones"] == 1


def test_plan_with_start_and_origin_writes_missions(tmp_path):
    out = tmp_path / "out"
    assert main(["plan", str(HOUSE), "-o", str(out), "--start", "1.5,1.5", "--origin", "45.1885,5.7245,210"]) == 0
    plan = read_plan(out / "plan.json")
    first = plan.drones[0].waypoints[0]
    assert (first.x, first.y) == (1.5, 1.5)
    assert plan.origin.lat_deg == 45.1885 and plan.origin.alt_m == 210
    assert (out / "missions" / "d1.waypoints").read_text().startswith("QGC WPL 110")
    assert (out / "missions" / "mission_map.json").exists()


def test_no_single_drone_plan_exit_1(tmp_path, capsys):
    path = _floor_file(tmp_path, pillar_room())
    assert main(["plan", str(path), "-o", str(tmp_path / "out"), "--drones", "1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no single-drone plan" in err and "hole" in err


def test_auto_is_the_default_and_plans_a_team_for_a_pillar_room(tmp_path, capsys):
    path = _floor_file(tmp_path, pillar_room())
    out = tmp_path / "out"
    assert main(["plan", str(path), "-o", str(out)]) == 0
    plan = read_plan(out / "plan.json")
    assert len(plan.drones) == plan.stats["drones"] == 2 == plan.stats["drones_lower_bound"]
    assert plan.stats["verified"] is True
    assert "2 drones (lower bound 2, static cover" in capsys.readouterr().out


def test_a_team_plan_says_in_a_line_whether_a_smaller_team_was_ruled_out(tmp_path, capsys):
    """The pinwheel: one drone finds no plan, two do. The line printed gives the verdict on a
    smaller team; the plan's stats keep the verdict with the teams tried, and the debug file
    each attempt's outcome."""
    out = tmp_path / "out"
    assert main(["plan", str(_floor_file(tmp_path, pinwheel())), "-o", str(out)]) == 0
    verdict = "not found (not ruled out: only 1 is proved, a search needs a drone)"
    assert f"a smaller team: {verdict})," in capsys.readouterr().out
    assert read_plan(out / "plan.json").stats["smaller_team"] == f"{verdict}; tried 1 by single drone: no plan found"
    attempts = json.loads((out / "planner_debug.json").read_text())["attempts"]
    assert [(a["drones"], a["outcome"]) for a in attempts] == [(1, "no-plan"), (2, "planned")]


def test_start_outside_flyable_space_exit_2(tmp_path, capsys):
    assert main(["plan", str(HOUSE), "-o", str(tmp_path / "out"), "--start", "0.11,0.11"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_time_limit_exit_3(tmp_path, capsys):
    big = EXAMPLES / "houseexpo" / "0a1b29dba355df2ab02630133187bfab.json"
    assert main(["plan", str(big), "-o", str(tmp_path / "out"), "--drones", "1", "--time-limit", "0.05"]) == 3
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == "fleet plan: error: planning time limit (0.05 s) reached; allow more with --time-limit S"
    assert all(line.startswith("note: ") for line in err[:-1])


@pytest.mark.parametrize("case", BAD_INPUTS[::4], ids=lambda c: c.name)
def test_bad_floor_exit_2_one_line(case, tmp_path, capsys):
    path = case.write(tmp_path)
    assert main(["plan", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"fleet plan: error: {path}: ") and case.problem in err


def test_bad_option_no_traceback():
    run = subprocess.run(
        [sys.executable, "-m", "fleet.cli", "plan", str(HOUSE), "-o", "x", "--clearance", "-1"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2 and "Traceback" not in run.stderr and "--clearance" in run.stderr


def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path):
    """`fleet plan ... | head`: the closed pipe ends the command with 141 (SIGPIPE's status), no traceback."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "fleet.cli", "plan", str(HOUSE), "-o", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # the reader is gone before the command writes its summary
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and "BrokenPipeError" not in err


def test_sensor_range_is_planned_for_written_and_verified(tmp_path, capsys):
    path = _floor_file(tmp_path, convex_room(10.0, 3.0))
    out = tmp_path / "out"
    # (a time limit a loaded 2-core host cannot hit: the one-drone search takes about 22 s alone)
    assert main(["plan", str(path), "-o", str(out), "--sensor-range", "2", "--time-limit", "600"]) == 0
    plan = read_plan(out / "plan.json")
    assert plan.sensor_range_m == 2.0 and plan.stats["verified"] is True
    assert len(plan.drones[0].waypoints) > 1  # one stop sees the room, but not within 2 m
    assert "sensor range 2 m, position error 0.3 m:" in capsys.readouterr().out
    assert main(["verify", str(out / "plan.json")]) == 0
    assert "sensor range 2 m" in capsys.readouterr().out


@pytest.mark.parametrize("value", ["0", "-1", "inf", "two"])
def test_bad_sensor_range_exit_2(value, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", str(HOUSE), "-o", str(tmp_path / "out"), "--sensor-range", value])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--sensor-range" in err and "range in metres" in err and "Traceback" not in err


def test_southern_and_western_origins_parse_like_any_other(tmp_path):
    """`--origin -35.36,...` (CMAC, SITL's default home): argparse alone takes it for an option."""
    out = tmp_path / "out"
    assert main(["plan", str(HOUSE), "-o", str(out), "--drones", "1", "--origin", "-35.363262,-149.165237,584"]) == 0
    plan = read_plan(out / "plan.json")
    assert (plan.origin.lat_deg, plan.origin.lon_deg) == (-35.363262, -149.165237)


def test_a_geometry_library_failure_is_one_line_exit_4(tmp_path, capsys, monkeypatch):
    import shapely.errors

    import planner.planning

    def fails(*args, **kwargs):
        raise shapely.errors.GEOSException("TopologyException: side location conflict")

    monkeypatch.setattr(planner.planning, "plan_single_drone", fails)
    assert main(["plan", str(HOUSE), "-o", str(tmp_path / "out"), "--drones", "1"]) == 4
    err = capsys.readouterr().err
    assert "the geometry library failed while planning" in err and "side location conflict" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_endurance_cuts_the_route_into_legs_flown_by_spares(tmp_path, capsys):
    house = EXAMPLES / "houseexpo" / "1dfb7bd5d9a447175a9719096fbacea7.json"  # one drone, 10.9 m at M = 0
    out = tmp_path / "out"
    args = ["plan", str(house), "-o", str(out), "--drones", "1", "--position-error", "0", "--workers", "1"]
    assert main([*args, "--endurance", "8", "--reserve", "0", "--separation", "0.7"]) == 0
    printed = capsys.readouterr().out
    plan = read_plan(out / "plan.json")
    assert plan.endurance is not None and plan.endurance.budget_s == 8.0 and plan.separation_m == 0.7
    assert plan.stats["verified"] is True and plan.stats["spares"] == len(plan.reliefs) >= 1
    assert plan.stats["longest_flight_s"] <= 8.0
    relief = plan.reliefs[0]
    # s1 stands off 0.7 m away by 7.3 s: d1 still flies 0.7 m out of its way before its 8 s are up
    assert relief.relieved == "d1" and relief.relief == "s1" and relief.handover_s <= 8.0 - 0.7 + 1e-6
    assert "endurance 8 s (reserve 0 s):" in printed and "relief: s1 relieves d1 (leg) at" in printed
    assert main(["verify", str(out / "plan.json")]) == 0
    verified = capsys.readouterr().out
    assert "swap d1 -> s1" in verified and ", separation 0.7 m" in verified and "VERIFIED" in verified

    # The default 1.1 m (2 x clearance + 0.5 m) does not fit three drones in this flat's doorways.
    assert main([*args, "--endurance", "8", "--reserve", "0"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "keeps 1.1 m from every airborne drone" in err[0]
    assert main([*args, "--endurance", "2", "--reserve", "0", "--separation", "0.7"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "endurance 2 s - reserve 0 s runs out before s1 took its post" in err[0]
    assert main([*args, "--endurance", "2", "--reserve", "0", "--spares-at", "6.5,1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot fit the" in err[0] and "transit from the spares' pad (6.50, 1.00)" in err[0]
    assert main([*args, "--endurance", "7", "--reserve", "0", "--spares-at", "9,1"]) == 2
    assert "the spares' pad (9.00, 1.00) is outside the flyable space" in capsys.readouterr().err
    assert main([*args, "--endurance", "50", "--reserve", "60"]) == 2
    assert "--reserve 60 s leaves no flight of --endurance 50 s" in capsys.readouterr().err
    assert main([*args, "--reserve", "10"]) == 2
    assert "--reserve and --spares-at need --endurance S" in capsys.readouterr().err


def test_a_room_behind_a_door_no_drone_passes_is_named_and_left_out_on_request(tmp_path, capsys):
    from planner.floors.catalogue import narrow_door

    floor = _floor_file(tmp_path, narrow_door(door_m=0.5))
    assert main(["plan", str(floor), "-o", str(tmp_path / "refused"), "--drones", "auto", "-q"]) == 1
    err = capsys.readouterr().err
    assert "door near (4.10, 2.00), about 0.50 m wide" in err and "--leave-out-closed plans the rest" in err
    out = tmp_path / "rest"
    assert main(["plan", str(floor), "-o", str(out), "--drones", "auto", "-q", "--leave-out-closed"]) == 0
    assert "note: left out, not searched: door near (4.10, 2.00)" in capsys.readouterr().err
    plan = read_plan(out / "plan.json")
    assert plan.stats["verified"] is True and plan.stats["left_out"][0].startswith("door near (4.10, 2.00)")
    assert plan.environment.polygon.area == pytest.approx(32.1 - 16.05, abs=0.05)
    assert main(["verify", str(out / "plan.json")]) == 0
