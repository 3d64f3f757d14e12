"""`fleet demo` end to end (planning, in-process mock copters on loopback TCP, the live run,
the journal check) and `fleet run FLOOR` planning first, against mock vehicles."""

from __future__ import annotations

import json
import math
import time

from fleet.cli import main
from fleet.demo import DEMO_ORIGIN, demo_vehicles
from fleet.manager.journal import read_journal
from planner.floors.geodesy import LocalFrame
from planner.plan_file import read_plan


def test_demo_plans_flies_and_verifies_the_bundled_team_floor(tmp_path, capsys):
    out = tmp_path / "demo"
    started = time.monotonic()
    status = main(["demo", "--no-console", "-o", str(out)])
    wall_s = time.monotonic() - started
    text = capsys.readouterr().out
    assert status == 0, text
    assert wall_s < 90
    plan = read_plan(out / "plan.json")
    assert len(plan.drones) >= 2  # the bundled floor needs a team
    mission_map = json.loads((out / "missions" / "mission_map.json").read_text())
    assert {d["id"] for d in mission_map["drones"]} == {d.id for d in plan.drones}
    for d in plan.drones:
        assert (out / "missions" / f"{d.id}.waypoints").is_file()
    records = read_journal(out / "run.jsonl")
    assert [n["note"]["what"] for n in records if n["kind"] == "note"].count("landed") == len(plan.drones)
    assert "journal check: CLEARED" in text and "VERIFIED" in text and "demo CLEARED" in text
    assert f"wrote {out / 'run.jsonl'}" in text
    # the journal verifies again from the file alone
    assert main(["verify", str(out / "run.jsonl")]) == 0


def test_demo_refuses_an_outdir_that_holds_a_flown_run(tmp_path, capsys):
    out = tmp_path / "used"
    out.mkdir()
    (out / "run.jsonl").write_text("{}\n")
    assert main(["demo", "--no-console", "-o", str(out)]) == 2
    assert "holds a flown run" in capsys.readouterr().err


def test_demo_on_sitl_refuses_in_one_line_without_a_sitl_binary(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("ARDUPILOT_HOME", str(tmp_path / "no-ardupilot"))
    assert main(["demo", "--sitl", "-o", str(tmp_path / "demo")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("fleet demo: error: no ArduCopter SITL binary")
    assert "no-ardupilot/build/sitl/bin/arducopter" in err and "ARDUPILOT_HOME" in err
    assert not (tmp_path / "demo").exists()  # nothing planned


def test_mock_homes_sit_on_each_first_waypoint():
    from fleet.demo import FALLBACK_FLOOR
    from planner.floors.floorplan import load_floor
    from planner.planning import PlanOptions, make_plan

    plan = make_plan(load_floor(FALLBACK_FLOOR), PlanOptions(origin=DEMO_ORIGIN)).plan
    frame = LocalFrame(DEMO_ORIGIN)
    vehicles = demo_vehicles(plan)
    assert [v.config.sysid for v in vehicles] == list(range(1, len(plan.drones) + 1))
    for d, v in zip(plan.drones, vehicles):
        x, y = frame.to_local(v.config.home_lon_deg, v.config.home_lat_deg)
        assert math.dist((float(x), float(y)), (d.waypoints[0].x, d.waypoints[0].y)) < 0.01


def test_demo_floors_are_package_data_with_houseexpos_notice():
    """The floors `fleet demo` plans sit inside the `fleet` package (importlib.resources), and
    pyproject's package data ships them, with HouseExpo's MIT notice beside its copy."""
    import fnmatch
    import tomllib
    from importlib import resources
    from pathlib import Path

    from fleet.demo import DEFAULT_FLOOR, FALLBACK_FLOOR

    package = Path(resources.files("fleet"))
    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    data = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]["package-data"]

    def shipped(path: Path) -> bool:
        rel = path.relative_to(package)
        module, name = ".".join(("fleet", *rel.parent.parts)), rel.name
        return any(fnmatch.fnmatch(name, pattern) for key in ("*", module) for pattern in data.get(key, ()))

    notice = FALLBACK_FLOOR.parent / "LICENSE"
    for path in (DEFAULT_FLOOR, FALLBACK_FLOOR, notice):
        assert path.is_file() and path.is_relative_to(package), path
        assert shipped(path), f"{path} is not package data"
    assert notice.read_text().startswith("MIT License") and "Tingguang Li" in notice.read_text()
    assert "HouseExpo" in json.loads(FALLBACK_FLOOR.read_text())["source"]


def _floor_file(tmp_path, floor):
    path = tmp_path / f"{floor.name}.json"
    path.write_text(json.dumps({"name": floor.name, "units": "m", **floor.to_json()}))
    return path


def test_run_given_a_floor_plans_first_then_flies_it_against_mock_vehicles(tmp_path, capsys):
    from fleet_helpers import ORIGIN, sim_vehicles, targets

    from mavlink_io.mock.runner import Simulation
    from planner.floors.catalogue import pillar_room

    floor = _floor_file(tmp_path, pillar_room())  # one drone never clears it (a pillar), two guards do
    out = tmp_path / "planned"
    origin = f"{ORIGIN.lat_deg},{ORIGIN.lon_deg},{ORIGIN.alt_m}"
    # launched inside the room (at (1, 1) and (4, 1)): on its wall they would start outside the fence
    with Simulation(sim_vehicles(2, east_m=1.0, north_m=1.0), speedup=20.0) as sim:
        args = [
            "run",
            str(floor),
            "--drones",
            "auto",
            f"--origin={origin}",
            "-o",
            str(out),
            "--timeout",
            "60",
            "--end",
            "land",
        ]
        for t in targets(sim):
            args += ["--vehicle", f"{t.drone}={t.connection}"]
        status = main(args)
    text = capsys.readouterr().out
    assert status == 0, text
    plan = read_plan(out / "plan.json")
    assert [d.id for d in plan.drones] == ["d1", "d2"]
    assert (out / "missions" / "mission_map.json").is_file()
    assert f"planning {floor}" in text and "journal check: CLEARED" in text
    assert main(["verify", str(out / "run.jsonl")]) == 0


def test_run_given_a_floor_plans_next_to_it_and_needs_an_origin(tmp_path, capsys):
    from planner.floors.catalogue import pillar_room

    floor = _floor_file(tmp_path, pillar_room())
    assert main(["run", str(floor), "--vehicle", "d1=tcp:127.0.0.1:9"]) == 2
    assert "needs --origin" in capsys.readouterr().err
    assert not (tmp_path / "pillar_room-run" / "plan.json").exists()
    assert main(["run", str(tmp_path), "--drones", "2", "--vehicle", "d1=tcp:127.0.0.1:9"]) == 2
    assert "plan a FLOOR file first" in capsys.readouterr().err


def test_demo_falls_back_to_the_one_drone_floor_when_the_bundled_one_has_no_plan(tmp_path, capsys):
    """One drone never clears the warehouse (it has holes): the demo says so and flies the
    fallback floor instead. Standard output is no terminal here: plain lines, no console."""
    from fleet.demo import FALLBACK_FLOOR

    out = tmp_path / "fallback"
    assert main(["demo", "--drones", "1", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "standard output is not a terminal: plain log lines" in text and "\x1b[" not in text
    assert f"falling back to the single-drone floor {FALLBACK_FLOOR}" in text
    assert f"floor: {FALLBACK_FLOOR} (fallback: no team plan for warehouse-1-07.json" in text
    assert len(read_plan(out / "plan.json").drones) == 1
    assert "demo CLEARED" in text


def test_demo_shows_the_console_on_a_terminal(tmp_path):
    """The default demo view, on a pseudo-terminal: the vehicle table redrawn live, then the
    closing lines. (The one-drone fallback floor keeps it short.)"""
    import os
    import re
    import select
    import subprocess
    import sys

    master, slave = os.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-m", "fleet.cli", "demo", "--drones", "1", "-o", str(tmp_path / "tty")],
        stdin=slave,
        stdout=slave,
        stderr=slave,
        close_fds=True,
    )
    os.close(slave)
    screen = b""
    end = time.monotonic() + 60.0
    try:
        while time.monotonic() < end:
            if select.select([master], [], [], 0.1)[0]:
                try:
                    chunk = os.read(master, 65536)
                except OSError:  # the process ended and closed the terminal
                    break
                if not chunk:
                    break
                screen += chunk
        status = proc.wait(timeout=5)
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
    raw = screen.decode("utf-8", "replace")
    text = re.sub(r"\x1b\[[0-9;]*[A-Za-z]", "", raw)
    assert status == 0, text[-3000:]
    assert raw.count("\x1b[H\x1b[2J") >= 3  # redrawn while flying
    assert re.search(r"id\s+sysid\s+role\s+mode\s+armed", text)
    assert "Labyrinth fleet run: done" in text and re.search(r"d1\s+1\s+landed", text)
    assert "demo CLEARED" in text


def test_run_and_demo_plan_for_a_sensor_range_and_check_the_flight_at_it(tmp_path, capsys):
    """`fleet run FLOOR --sensor-range` and `fleet demo --sensor-range`: the plan is made for
    the range (a 10 x 3 m room seen from one stop, but not within 2 m), written with it, and the
    flown journal checks at it."""
    from fleet_helpers import ORIGIN, sim_vehicles, targets

    from mavlink_io.mock.runner import Simulation
    from planner.floors.catalogue import convex_room

    floor = _floor_file(tmp_path, convex_room(10.0, 3.0))
    out = tmp_path / "planned"
    origin = f"{ORIGIN.lat_deg},{ORIGIN.lon_deg},{ORIGIN.alt_m}"
    with Simulation(sim_vehicles(1), speedup=20.0) as sim:
        args = ["run", str(floor), "--drones", "1", "--sensor-range", "2", f"--origin={origin}", "-o", str(out)]
        args += ["--timeout", "60", "--end", "land", "--time-limit", "120"]
        for t in targets(sim):
            args += ["--vehicle", f"{t.drone}={t.connection}"]
        assert main(args) == 0, capsys.readouterr().out
    plan = read_plan(out / "plan.json")
    assert plan.sensor_range_m == 2.0 and len(plan.drones[0].waypoints) > 1
    assert "journal check: CLEARED" in capsys.readouterr().out
    assert main(["verify", str(out / "run.jsonl")]) == 0
    assert "sensor range 2 m" in capsys.readouterr().out

    demo = tmp_path / "demo"
    args = ["demo", "--floor", str(floor), "--drones", "1", "--sensor-range", "2", "--time-limit", "120"]
    assert main([*args, "-o", str(demo)]) == 0
    text = capsys.readouterr().out
    assert "sensor range 2 m" in text and "demo CLEARED" in text
    assert read_plan(demo / "plan.json").sensor_range_m == 2.0
