"""Searches flown on real ArduCopter SITL (speed-up 5), each started right after the launcher
with no waiting by hand: the fleet manager waits for the autopilots to be ready. Every run ends
cleared and `fleet verify run.jsonl` accepts its journal."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from pathlib import Path

from sitl_site import ORIGIN

from fleet.cli import main
from fleet.manager.journal import read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from missions.mission import End
from missions.upload import Target
from planner.floors.catalogue import rack_hall
from planner.plan_file import read_plan

DATA = Path(__file__).resolve().parents[2] / "fleet" / "data"
FLAT = DATA / "houseexpo" / "1f99717550c31ae321ca2313edceedcc.json"  # one drone clears it
RUN_TIMEOUT_S = "240"
REPLAN_S = 120.0


def _plan(tmp_path, floor: Path, *options: str) -> Path:
    out = tmp_path / "out"
    assert main(["plan", str(floor), "-o", str(out), "--origin", ORIGIN, *options]) == 0
    return out


def _rack_hall(tmp_path) -> Path:
    path = tmp_path / "rack_hall.json"
    path.write_text(json.dumps({"units": "m", **rack_hall().to_json()}))
    return path


def _vehicles(fleet) -> list[str]:
    return [a for t in fleet.targets for a in ("--vehicle", f"{t.drone}={t.connection}")]


def _notes(records, what):
    return [r["note"] for r in records if r["kind"] == "note" and r["note"].get("what") == what]


def _fly(out: Path, fleet, capsys) -> list[str]:
    status = main(["run", str(out), *_vehicles(fleet), "--end", "land", "--timeout", RUN_TIMEOUT_S])
    printed = capsys.readouterr().out
    assert status == 0, printed
    assert main(["verify", str(out / "run.jsonl")]) == 0
    return printed.splitlines()


def test_one_drone_floor(tmp_path, sitl, capsys):
    out = _plan(tmp_path, FLAT, "--drones", "1")
    fleet = sitl(["d1"], homes_dir=out / "missions")
    lines = _fly(out, fleet, capsys)
    assert "journal check: CLEARED" in lines


def test_team_floor_with_guard_holds(tmp_path, sitl, capsys):
    """The rack hall (racks are holes: two drones at least), started from one point: the team
    starts apart and each drone holds at its post until the others are at theirs."""
    out = _plan(tmp_path, _rack_hall(tmp_path), "--start", "1,1")
    plan = read_plan(out / "plan.json")
    assert len(plan.drones) == 2 and any(w.wait_for for d in plan.drones for w in d.waypoints)
    fleet = sitl([d.id for d in plan.drones], homes_dir=out / "missions")
    lines = _fly(out, fleet, capsys)
    records = read_journal(out / "run.jsonl")
    assert _notes(records, "hold released") and not any("TROUBLE" in line for line in lines)


def test_autopilot_killed_mid_search_and_a_spare_joins(tmp_path, sitl):
    out = _plan(tmp_path, _rack_hall(tmp_path), "--start", "1,1")
    plan = read_plan(out / "plan.json")
    team = sitl([d.id for d in plan.drones], homes_dir=out / "missions")
    spare = sitl(["spare1"], home="45.1885225,5.7245127,200,0")  # 2.5 m north and 1 m east of the origin
    explorer = max(plan.drones, key=lambda d: d.path_length_m).id
    killed = threading.Event()
    lines: list[str] = []

    def show(line: str) -> None:
        lines.append(line)
        if f"{explorer}: reached: waypoint 2" in line and not killed.is_set():
            killed.set()
            team.kill(explorer)

    # a robust (M = 0.3) plan of the rack hall from scratch takes ~40 s on a busy 2-core host:
    # more than the default re-plan limit (30 s, 22.5 s of it planning) leaves the planner
    options = RunOptions(end=End.LAND, timeout_s=float(RUN_TIMEOUT_S), replan_time_limit_s=REPLAN_S)
    outcome = run_search(out, team.targets, options, show=show, spares=[Target("spare1", spare.targets[0].connection)])
    assert killed.is_set() and outcome.phase is RunPhase.DONE, lines
    assert any(f"{explorer}: TROUBLE lost" in line for line in lines), lines
    records = read_journal(out / "run.jsonl")
    replanned = [r["event"] for r in records if r["kind"] == "event" and r["event"]["type"] == "Replanned"]
    assert replanned and "spare1" in {d["id"] for d in replanned[-1]["mission_map"]["drones"]}, lines
    assert outcome.verification.cleared, lines
    assert main(["verify", str(out / "run.jsonl")]) == 0


def test_manager_restarted_mid_run_resumes(tmp_path, sitl, capsys):
    out = _plan(tmp_path, _rack_hall(tmp_path), "--start", "1,1")
    fleet = sitl([d.id for d in read_plan(out / "plan.json").drones], homes_dir=out / "missions")
    args = ["run", str(out), *_vehicles(fleet), "--end", "land", "--timeout", RUN_TIMEOUT_S]
    first = subprocess.Popen(
        [sys.executable, "-m", "fleet.cli", *args], stdout=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True
    )
    seen = []
    try:
        for line in first.stdout:
            seen.append(line)
            if ": reached: waypoint 2" in line:
                break
    finally:
        first.kill()  # the manager dies mid-run; the copters fly on with their missions
        first.wait()
    assert any(": reached: waypoint 2" in line for line in seen), "".join(seen)
    lines = _fly(out, fleet, capsys)
    assert any(line.startswith("resuming the run journaled in") for line in lines)
    records = read_journal(out / "run.jsonl")
    assert len([r for r in records if r["kind"] == "run"]) == 1 and len(_notes(records, "search started")) == 1


def test_demo_on_sitl(tmp_path, ardupilot, capsys, monkeypatch):
    monkeypatch.setenv("ARDUPILOT_HOME", str(ardupilot))
    assert main(["demo", "--sitl", "--no-console", "-o", str(tmp_path / "demo")]) == 0
    printed = capsys.readouterr().out
    assert "ArduCopter SITL on tcp:127.0.0.1:" in printed and "demo CLEARED" in printed
    assert not list((tmp_path / "demo" / "sitl").glob("copter-*/pid"))  # every copter stopped


def test_end_home_flies_back_round_the_walls_and_lands_where_it_took_off(tmp_path, sitl, capsys):
    """The rack hall's team with --end home: each copter flies the flyable way back to its
    take-off point after the search and lands there, inside the fence."""
    import math

    out = _plan(tmp_path, _rack_hall(tmp_path), "--start", "1,1")
    fleet = sitl([d.id for d in read_plan(out / "plan.json").drones], homes_dir=out / "missions")
    status = main(["run", str(out), *_vehicles(fleet), "--end", "home", "--timeout", RUN_TIMEOUT_S])
    printed = capsys.readouterr().out
    assert status == 0, printed
    records = read_journal(out / "run.jsonl")
    assert len(_notes(records, "home")) == len(fleet.targets)
    assert not [r for r in records if r["kind"] == "event" and r["event"]["type"] == "FenceBreached"]
    for t in fleet.targets:
        xy = [
            (r["event"]["x_m"], r["event"]["y_m"])
            for r in records
            if r["kind"] == "event" and r["event"]["type"] == "Position" and r["event"]["drone"] == t.drone
        ]
        assert math.dist(xy[0], xy[-1]) <= 1.0, (t.drone, xy[0], xy[-1])


def test_rack_hall_at_a_4_m_range_swept_by_a_line_of_drones(tmp_path, sitl, capsys):
    """Issue 27's hall: 20 x 14 m with two racks, cameras that see 4 m: the line sweep's two
    drones abreast, each move synchronised, flown on SITL; cleared, and the journal verifies."""
    hall = tmp_path / "hall.json"
    racks = [[[6, 3], [6, 11], [7.2, 11], [7.2, 3]], [[12.8, 3], [12.8, 11], [14, 11], [14, 3]]]
    hall.write_text(json.dumps({"units": "m", "outer": [[0, 0], [20, 0], [20, 14], [0, 14]], "holes": racks}))
    out = _plan(tmp_path, hall, "--sensor-range", "4")
    plan = read_plan(out / "plan.json")
    assert plan.stats["method"] == "line sweep" and len(plan.drones) == 2
    fleet = sitl([d.id for d in plan.drones], homes_dir=out / "missions")
    lines = _fly(out, fleet, capsys)
    assert "journal check: CLEARED" in lines
