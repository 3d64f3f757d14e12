"""`fleet run` end to end over loopback TCP against mock ArduCopters running faster than real
time: the search clears and the journal verifies, with packet loss too; the guard's hold is
released only after the explorer's arrival is in the journal; refusals; a drone killed
mid-search; a manager restarted mid-run."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from fleet_helpers import CELL_M, abort_when_halted, ring_plan, sim_vehicles, targets, write_outdir

from fleet.cli import main
from fleet.manager.events import TroubleKind
from fleet.manager.journal import flown_tracks, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from planner.verifier import verify_tracks

SPEEDUP = 20.0
# The tests that expect a flawed plan to fail fly slower: at 20x a manager slowed by a loaded
# machine releases holds late in simulated time, which can hide the flaw they look for.
FLAW_SPEEDUP = 8.0
# --end rtl flies home straight through the ring's block: the building's fence would brake it
# (test_live_run.py::test_rtl_through_the_block_breaches_the_fence), so these fly without it
OPTIONS = RunOptions(end=End.RTL, cell_m=CELL_M, timeout_s=60.0, heartbeat_timeout_s=10.0, fence=False)


@pytest.fixture
def outdir(tmp_path):
    write_outdir(tmp_path / "out", ring_plan())
    return tmp_path / "out"


def _notes(records, what=None):
    return [r for r in records if r["kind"] == "note" and (what is None or r["note"].get("what") == what)]


def _check_release_after_arrival(records, plan):
    """The guard's release command comes after the explorer's arrival at (36, 36), item 5, is
    on record: its MISSION_ITEM_REACHED, a position within 2 m, or its current item past 5."""
    release = next(
        i
        for i, r in enumerate(records)
        if r["kind"] == "command"
        and r["command"]["type"] == "SetCurrent"
        and r["command"]["drone"] == "d2"
        and r["command"]["seq"] > 1
    )
    target = (plan.drone("d1").waypoints[2].x, plan.drone("d1").waypoints[2].y)
    arrived = [
        i
        for i, r in enumerate(records[:release])
        if r["kind"] == "event"
        and r["event"].get("drone") == "d1"
        and (
            (r["event"]["type"] == "ItemReached" and r["event"]["seq"] == 5)
            or (r["event"]["type"] == "Position" and math.dist((r["event"]["x_m"], r["event"]["y_m"]), target) <= 2.0)
        )
    ]
    assert arrived, "d2 was released before d1 was at its waypoint 2"
    return release


@pytest.mark.parametrize("loss", [0.0, 0.1])
def test_two_drones_clear_the_ring_and_the_journal_verifies(outdir, loss):
    lines = []
    with Simulation(sim_vehicles(2), speedup=SPEEDUP, loss=loss, seed=7) as sim:
        outcome = run_search(outdir, targets(sim), OPTIONS, show=lines.append)
    assert outcome.phase is RunPhase.DONE, lines
    assert outcome.search_s is not None and outcome.verification.cleared
    records = read_journal(outdir / "run.jsonl")
    upload = next(r for r in records if r["kind"] == "info" and r["what"] == "upload")
    assert [(u["drone"], u["ok"]) for u in upload["results"]] == [("d1", True), ("d2", True)]
    _check_release_after_arrival(records, ring_plan())
    flown = flown_tracks(records)
    assert {t.drone for t in flown.tracks.tracks} == {"d1", "d2"}
    # what was flown really went round: d1 ends near (36, 36), d2 near (20, 4) (the acceptance
    # radius, plus up to one position report's flight: 5 m/s at 4 Hz)
    ends = {t.drone: t.xy[-1] for t in flown.tracks.tracks}
    assert math.dist(ends["d1"], (36, 36)) <= 3.5 and math.dist(ends["d2"], (20, 4)) <= 3.5
    assert verify_tracks(flown.tracks.environment, flown.tracks.tracks, cell_m=CELL_M).cleared
    assert len(_notes(records, "landed")) == 2


def test_rtl_through_the_block_breaches_the_fence(outdir):
    """With the building's fence on the vehicles (the default), d1's return to launch from
    (36, 36) straight through the block to (0, 0) is a breach: its autopilot brakes, and the
    journal has the `FenceBreached` event and the trouble."""
    from dataclasses import replace

    lines: list[str] = []
    with Simulation(sim_vehicles(2), speedup=SPEEDUP) as sim:
        outcome = run_search(outdir, targets(sim), replace(OPTIONS, fence=True, timeout_s=20.0), show=lines.append)
    assert outcome.verification.cleared, lines  # the search itself was done before the breach
    records = read_journal(outdir / "run.jsonl")
    breaches = [r["event"] for r in records if r["kind"] == "event" and r["event"]["type"] == "FenceBreached"]
    assert breaches == [{"type": "FenceBreached", "drone": "d1"}]
    troubles = [r["note"] for r in records if r["kind"] == "note" and r["note"].get("kind") == "fence breached"]
    assert [t["drone"] for t in troubles] == ["d1"], lines
    assert any(
        line.endswith("d1: TROUBLE fence breached: its autopilot says it left the building's geofence")
        for line in lines
    )


def test_early_release_plan_flown_live_does_not_verify(tmp_path):
    """The guard waiting for d1's waypoint 1 only leaves the left leg open: the manager does
    what the plan says, and the journal check catches the plan's mistake."""
    out = tmp_path / "early"
    write_outdir(out, ring_plan(guard_waits_for=1))
    with Simulation(sim_vehicles(2), speedup=FLAW_SPEEDUP) as sim:
        outcome = run_search(out, targets(sim), OPTIONS, show=lambda line: None)
    assert outcome.phase is RunPhase.DONE
    assert not outcome.verification.cleared
    regions = outcome.verification.timings[0].regions
    assert any(r.point[0] < 8 and 8 < r.point[1] < 32 for r in regions)  # the left leg


def test_cli_refuses_a_vehicle_far_from_its_start(outdir, capsys):
    with Simulation(sim_vehicles(2, east_m=500.0), speedup=SPEEDUP) as sim:
        args = ["run", str(outdir), "--preflight-timeout", "2", "--heartbeat-timeout", "5"]
        for t in targets(sim):
            args += ["--vehicle", f"{t.drone}={t.connection}"]
        status = main(args)
        armed = [r.copter.armed for r in sim.runners]
    err = capsys.readouterr().err
    assert status == 3
    assert "pre-flight checks failed for 2 of 2 vehicles" in err and "wrong vehicle or wrong origin" in err
    assert not any(armed)
    assert not (outdir / "run.jsonl").exists()


def _run_with_trouble(outdir, trouble) -> tuple:
    """A live run where `trouble(sim)` strikes once d1 reached waypoint 1, and the operator
    aborts as soon as the run waits for them; (outcome, printed lines)."""
    lines = []
    with Simulation(sim_vehicles(2), speedup=SPEEDUP) as sim:

        def show(line):
            lines.append(line)
            if "d1: reached: waypoint 1" in line:
                trouble(sim)

        outcome = abort_when_halted(outdir, sim, OPTIONS, show)
    return outcome, lines


def test_drone_killed_mid_search_halts_guards_and_reports_contamination(outdir):
    # d1 dies on its way to waypoint 2
    outcome, lines = _run_with_trouble(outdir, lambda sim: sim.runners[0].stop())
    assert outcome.halt is not None and outcome.halt.drone == "d1" and outcome.halt.kind is TroubleKind.LOST
    assert outcome.phase is RunPhase.ABORTED
    records = read_journal(outdir / "run.jsonl")
    commands = [r["command"] for r in records if r["kind"] == "command"]
    assert {"type": "SetMode", "drone": "d2", "mode": "HOLD"} in [
        {k: c[k] for k in ("type", "drone", "mode")} for c in commands if c["type"] == "SetMode"
    ]
    assert not [c for c in commands if c["type"] == "SetCurrent" and c["drone"] == "d2" and c["seq"] > 1]
    report = next(r for r in records if r["kind"] == "info" and r["what"] == "contamination")
    assert "may hold the intruder" in report["lines"][0]
    assert any("may hold the intruder" in line for line in lines)
    assert not outcome.verification.cleared


def test_manager_restarted_mid_run_resumes_from_the_journal(outdir):
    class Crash(Exception):
        pass

    with Simulation(sim_vehicles(2), speedup=SPEEDUP) as sim:

        def show(line):
            if "d1: reached: waypoint 1" in line:
                raise Crash

        with pytest.raises(Crash):
            run_search(outdir, targets(sim), OPTIONS, show=show)
        before = read_journal(outdir / "run.jsonl")
        assert not _notes(before, "hold released")
        lines = []
        outcome = run_search(outdir, targets(sim), OPTIONS, show=lines.append)
    assert outcome.resumed and outcome.phase is RunPhase.DONE, lines
    records = read_journal(outdir / "run.jsonl")
    assert len([r for r in records if r["kind"] == "run"]) == 1
    assert len(_notes(records, "search started")) == 1
    _check_release_after_arrival(records, ring_plan())
    assert outcome.verification.cleared


def test_vehicle_rebooting_mid_search_halts_the_run(outdir):
    outcome, _ = _run_with_trouble(outdir, lambda sim: sim.runners[0].inject(lambda copter, now: copter.reboot(now)))
    assert outcome.halt is not None and outcome.halt.drone == "d1"
    assert outcome.halt.kind is TroubleKind.REBOOTED
    assert outcome.phase is RunPhase.ABORTED
    assert not outcome.verification.problems and not outcome.verification.cleared  # its flight home is cut


def test_cli_run_prints_the_outcome_then_tracks_and_verify_read_the_journal(outdir, capsys, tmp_path):
    with Simulation(sim_vehicles(2), speedup=SPEEDUP) as sim:
        args = ["run", str(outdir), "--cell", str(CELL_M), "--timeout", "60"]
        for t in targets(sim):
            args += ["--vehicle", f"{t.drone}={t.connection}"]
        assert main(args) == 0
    out = capsys.readouterr().out
    assert "d2: hold released: waypoint 0" in out and "journal check: CLEARED" in out
    journal = outdir / "run.jsonl"
    assert main(["verify", str(journal), "--cell", str(CELL_M)]) == 0
    assert main(["tracks", str(journal), "-o", str(tmp_path / "tracks.json")]) == 0
    assert main(["verify", str(tmp_path / "tracks.json"), "--cell", str(CELL_M)]) == 0
    with Simulation(sim_vehicles(2), speedup=SPEEDUP) as sim:  # a finished run is not flown again
        args = ["run", str(outdir)] + [f"--vehicle={t.drone}={t.connection}" for t in targets(sim)]
        assert main(args) == 2
    assert "already ended (done)" in capsys.readouterr().err


def test_one_shared_udp_link_with_vehicles_told_apart_by_sysid(outdir):
    import socket
    from dataclasses import replace

    from mavlink_io.transports import Endpoint
    from missions.upload import Target

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    vehicles = [replace(v, tcp_port=None, udp_out=Endpoint("udpout", "127.0.0.1", port)) for v in sim_vehicles(2)]
    with Simulation(vehicles, speedup=SPEEDUP) as sim:
        link = f"udpin:127.0.0.1:{port}"
        outcome = run_search(outdir, [Target("d1", link, 1), Target("d2", link, 2)], OPTIONS, show=lambda line: None)
        assert all(not r.copter.armed for r in sim.runners)
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared


def test_hold_released_with_mission_set_current_when_the_command_is_unsupported(outdir):
    with Simulation(sim_vehicles(2, set_current_command=False), speedup=SPEEDUP) as sim:
        outcome = run_search(outdir, targets(sim), OPTIONS, show=lambda line: None)
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared
    _check_release_after_arrival(read_journal(outdir / "run.jsonl"), ring_plan())


def test_px4_vehicles_fly_the_px4_missions(tmp_path):
    out = tmp_path / "px4"
    write_outdir(out, ring_plan(), firmware="px4")
    with Simulation(sim_vehicles(2, px4=True), speedup=SPEEDUP) as sim:
        outcome = run_search(out, targets(sim), OPTIONS, show=lambda line: None)
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared


@pytest.mark.parametrize("radius_m", [0.2, 2.0])
def test_planner_office_plan_flown_live_verifies_only_with_a_tight_acceptance_radius(tmp_path, radius_m):
    """`fleet plan` of the generated office-1-00 (one drone, 13 waypoints, some under a metre
    apart at the doors), flown live without waypoint holds: with a 0.2 m waypoint radius the
    journal verifies; with ArduPilot's 2 m default the vehicle cuts through the rooms and the
    journal check says so (a hold at each waypoint would bring it onto the point)."""
    from missions.export import write_missions
    from planner.plan_file import read_plan, write_plan

    plan = read_plan(Path(__file__).parent / "data" / "office-1-00.plan.json")
    out = tmp_path / "office"
    out.mkdir()
    write_plan(plan, out / "plan.json")
    write_missions(plan, out, origin=plan.origin, dwell_s=0.0)
    options = RunOptions(end=End.LAND, cell_m=0.1, timeout_s=60.0, accept_radius_m=radius_m)
    with Simulation(sim_vehicles(1, accept_radius_m=radius_m), speedup=FLAW_SPEEDUP) as sim:
        outcome = run_search(out, targets(sim, ("d1",)), options, show=lambda line: None)
    assert outcome.phase is RunPhase.DONE and not outcome.verification.problems
    assert outcome.verification.cleared is (radius_m < 1.0)


def test_end_home_flies_round_the_block_inside_the_fence_and_lands_where_it_took_off(outdir):
    """--end home: where RTL would cut through the ring's block (and breach the fence), each
    drone flies the flyable way back round it to where it took off, and lands there."""
    from dataclasses import replace

    import shapely

    lines: list[str] = []
    with Simulation(sim_vehicles(2), speedup=SPEEDUP) as sim:
        outcome = run_search(outdir, targets(sim), replace(OPTIONS, end=End.HOME, fence=True), show=lines.append)
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared, lines
    records = read_journal(outdir / "run.jsonl")
    assert not [r for r in records if r["kind"] == "event" and r["event"]["type"] == "FenceBreached"]
    assert sorted(r["note"]["drone"] for r in _notes(records, "home")) == ["d1", "d2"]
    floor = ring_plan().environment.polygon
    complete = next(i for i, r in enumerate(records) if r["kind"] == "note" and r["note"]["what"] == "search complete")
    for drone in ("d1", "d2"):
        xy = [
            (r["event"]["x_m"], r["event"]["y_m"])
            for r in records
            if r["kind"] == "event" and r["event"]["type"] == "Position" and r["event"]["drone"] == drone
        ]
        assert math.dist(xy[-1], xy[0]) <= 1.0  # landed where it took off (a corner of the floor)
        after = [
            (r["event"]["x_m"], r["event"]["y_m"])
            for r in records[complete:]
            if r["kind"] == "event" and r["event"]["type"] == "Position" and r["event"]["drone"] == drone
        ]
        assert shapely.LineString(after).within(floor.buffer(0.5))  # never across the block
