"""Live runs of plans robust to a position error M: the autopilot's waypoint radius no wider
than M (refused, naming the parameter), a drone ready at waypoint 0 or holding its guard post
only within M and settled, `--position-error` on `fleet run FLOOR` and `fleet demo`, and the
simulator's true positions (SIMSTATE) journaled and checked with `fleet verify --track true`."""

from __future__ import annotations

import dataclasses
import math

import coordinator_harness
import pytest
from coordinator_harness import ALT
from fleet_helpers import CELL_M, ring_plan, sim_vehicles, targets, write_outdir

from fleet.cli import main
from fleet.errors import PreflightRefused
from fleet.manager.events import MissionCurrent, Position, SetCurrent
from fleet.manager.journal import TrackKind, flown_tracks, read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import DronePhase, RunPhase
from mavlink_io.firmware import ArduPilot, Px4
from mavlink_io.mock.runner import Simulation

SPEEDUP = 20.0


class Script(coordinator_harness.Script):
    """The ring plan at position error `m`, its reports with the vehicle's own clock (`vt`)."""

    def __init__(self, m: float):
        super().__init__(position_error_m=m)
        self.vt = 50.0

    def at(self, drone, x, y, speed=0.0, dt=0.25):
        self.vt += dt
        self.send(Position(drone, x, y, ALT, speed, self.vt))

    def airborne(self):
        for _ in range(3):  # GUIDED, Arm, Takeoff
            self.answer(self.poll())
        for d in ("d1", "d2"):
            self.at(d, 0.0, 0.0)
        self.poll()


def test_a_drone_0_28_m_from_its_post_is_not_ready_at_m_0_2():
    """Re-plan 2's guard of the SITL fault run counted as ready 0.28 m from its post."""
    s = Script(0.2)
    s.airborne()
    s.at("d1", 4, 4)
    for _ in range(20):  # 5 s of its clock, still
        s.at("d1", 4, 4)
        s.at("d2", 4.28, 4)
    s.poll()
    assert s.phase("d1") is DronePhase.READY
    assert s.phase("d2") is DronePhase.STAGING and s.coord.phase is RunPhase.STARTING


def test_the_same_drone_counts_as_ready_for_a_point_plan():
    """M = 0: no promise off the points; the acceptance radius (0.3 m) decides, as before."""
    s = Script(0.0)
    s.airborne()
    s.at("d1", 4, 4)
    s.at("d2", 4.28, 4, speed=0.8)
    s.poll()
    assert s.coord.phase is RunPhase.SEARCHING


def test_a_drone_within_m_is_ready_only_once_it_has_settled():
    s = Script(0.2)
    s.airborne()
    for _ in range(5):
        s.at("d1", 4, 4)
    s.at("d2", 4.05, 4, speed=0.6)  # within M, passing through
    s.at("d2", 4.02, 4, speed=0.3)
    assert s.phase("d2") is DronePhase.STAGING
    s.at("d2", 4.01, 4, speed=0.05)  # slow from here (vehicle time vt0)
    s.at("d2", 4.0, 4, speed=0.0, dt=0.5)
    assert s.phase("d2") is DronePhase.STAGING  # 0.5 s of its clock: not yet
    s.at("d2", 4.0, 4, speed=0.0, dt=0.5)
    assert s.phase("d2") is DronePhase.READY  # 1 s slow


def test_a_clock_going_back_starts_settling_again():
    s = Script(0.2)
    s.airborne()
    s.at("d2", 4, 4, speed=0.0)
    s.at("d2", 4, 4, speed=0.0, dt=-30.0)  # it rebooted: time since boot went back
    s.at("d2", 4, 4, speed=0.0, dt=0.5)
    assert s.phase("d2") is DronePhase.STAGING


def _searching(s: Script):
    s.airborne()
    for _ in range(5):
        s.at("d1", 4, 4)
        s.at("d2", 4, 4)
    s.answer(s.poll())  # search started: SetCurrent
    s.answer(s.poll())  # AUTO
    for d in ("d1", "d2"):
        s.coord.handle(MissionCurrent(d, 1), s.now)
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.coord.handle(MissionCurrent("d2", d2.holds[0].seq), s.now)
    s.coord.handle(MissionCurrent("d1", d1.end_seq), s.now)  # what the guard waits for happened
    return d2.holds[0]


def _released(s: Script, hold) -> bool:
    return any(isinstance(c, SetCurrent) and c.drone == "d2" and c.seq == hold.resume_seq for c in s.sent)


@pytest.mark.parametrize("where", ["off_by_0.28", "still_moving"])
def test_a_guard_holds_its_post_only_within_m_and_settled(where):
    s = Script(0.2)
    hold = _searching(s)
    for _ in range(8):
        if where == "off_by_0.28":
            s.at("d2", 4, 4.28)
        else:
            s.at("d2", 4.1, 4, speed=0.4)
        s.poll()
    assert not _released(s, hold)
    s.at("d2", 4.05, 4.05, speed=0.02)  # there, slow: settling from now
    s.poll()
    assert not _released(s, hold)
    for _ in range(4):
        s.at("d2", 4.05, 4.05, speed=0.0)
    s.poll()
    assert _released(s, hold)


def test_waypoint_radius_wider_than_m_is_named_with_both_values():
    texts = ArduPilot().parameter_problems(
        {"WP_RADIUS_M": 0.5}, altitude_m=ALT, accept_radius_m=0.3, position_error_m=0.3
    )
    assert texts == [
        "WP_RADIUS_M 0.5 m is wider than the plan's position error 0.3 m: the autopilot would count a waypoint "
        "reached up to 0.5 m from it; set WP_RADIUS_M to at most 0.3"
    ]
    assert (
        ArduPilot().parameter_problems(
            {"WP_RADIUS_M": 0.30000001}, altitude_m=ALT, accept_radius_m=0.3, position_error_m=0.3
        )
        == []
    )
    px4 = Px4().parameter_problems(
        {"NAV_ACC_RAD": 0.3, "MIS_TAKEOFF_ALT": 1.0, "RTL_RETURN_ALT": 1.5},
        altitude_m=ALT,
        accept_radius_m=0.3,
        position_error_m=0.2,
    )
    assert len(px4) == 1 and px4[0].startswith("NAV_ACC_RAD 0.3 m is wider than the plan's position error 0.2 m")
    # a point plan promises nothing under position error: not judged so
    assert (
        ArduPilot().parameter_problems({"WP_RADIUS_M": 2.0}, altitude_m=ALT, accept_radius_m=0.3, position_error_m=0.0)
        == []
    )


def test_run_refuses_an_autopilot_whose_waypoint_radius_is_wider_than_m(tmp_path):
    out = tmp_path / "out"
    write_outdir(out, dataclasses.replace(ring_plan(), position_error_m=0.3))
    with Simulation(sim_vehicles(2, accept_radius_m=0.5), speedup=SPEEDUP) as sim:
        with pytest.raises(PreflightRefused) as refused:
            run_search(out, targets(sim), RunOptions(preflight_timeout_s=20.0), show=lambda line: None)
        assert not any(r.copter.armed for r in sim.runners)
    lines = str(refused.value).splitlines()
    assert lines[0] == "pre-flight checks failed for 2 of 2 vehicles; nothing was flown:"
    assert all("WP_RADIUS_M 0.5 m is wider than the plan's position error 0.3 m" in line for line in lines[1:])


def test_robust_plan_flies_on_the_mocks_and_the_true_track_is_journaled(tmp_path, capsys):
    """A ring plan at M = 0.3 on mocks whose true position is 0.25 m east of their estimate, as
    SITL's SIMSTATE tells it: the run clears (ready and holding only settled), the journal holds
    both tracks, and `fleet verify --track true` checks where they really flew."""
    out = tmp_path / "out"
    write_outdir(out, dataclasses.replace(ring_plan(), position_error_m=0.3))
    with Simulation(sim_vehicles(2, true_offset_m=(0.0, 0.25)), speedup=SPEEDUP) as sim:
        args = ["run", str(out), "--cell", str(CELL_M), "--timeout", "60", "--end", "hold"]
        args += [f"--vehicle={t.drone}={t.connection}" for t in targets(sim)]
        assert main(args) == 0
    printed = capsys.readouterr().out
    assert "d2: ready: at waypoint 0" in printed and "d2: hold released" in printed
    records = read_journal(out / "run.jsonl")
    assert records[0]["config"]["position_error_m"] == 0.3
    reported = flown_tracks(records).tracks
    true = flown_tracks(records, track=TrackKind.TRUE).tracks
    for r, t in zip(reported.tracks, true.tracks):
        assert r.drone == t.drone
        last_r, last_t = r.xy[-1], t.xy[-1]
        assert math.dist(last_r, last_t) == pytest.approx(0.25, abs=0.02)
        assert last_t[0] - last_r[0] == pytest.approx(0.25, abs=0.02)  # east: plan x
    journal = str(out / "run.jsonl")
    assert main(["verify", journal, "--cell", str(CELL_M), "--track", "true"]) == 0
    assert "VERIFIED: every timing (1) clears the floor" in capsys.readouterr().out


def test_point_plan_keeps_a_wide_radius_and_says_so(tmp_path, capsys):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())  # position_error_m 0
    with Simulation(sim_vehicles(2, accept_radius_m=0.5), speedup=SPEEDUP) as sim:
        args = ["run", str(out), "--cell", str(CELL_M), "--timeout", "60", "--end", "hold"]
        args += [f"--vehicle={t.drone}={t.connection}" for t in targets(sim)]
        assert main(args) == 0
    printed = capsys.readouterr().out
    assert "WP_RADIUS_M 0.5 m not checked: the plan is a point plan (position_error_m 0)" in printed
    # a journal of vehicles that sent no SIMSTATE (real ones) has no true track to check
    journal = out / "run.jsonl"
    lines = [line for line in journal.read_text().splitlines() if '"TruePosition"' not in line]
    journal.write_text("\n".join(lines) + "\n")
    assert main(["verify", str(journal), "--track", "true"]) == 2
    assert "no true positions (SIMSTATE" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "demo"])
def test_negative_position_error_is_one_line_and_exit_2(tmp_path, capsys, command):
    floor = tmp_path / "floor.json"
    floor.write_text('{"units": "m", "outer": [[0, 0], [4, 0], [4, 3], [0, 3]]}')
    args = [command, str(floor), "--position-error", "-0.1"] if command == "run" else [command, "--position-error=-0.1"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"fleet {command}: error: --position-error must be 0 or more metres, got -0.1"]


def test_position_error_plans_a_floor_only(tmp_path, capsys):
    assert main(["run", str(tmp_path), "--vehicle", "d1=tcp:127.0.0.1:9", "--position-error", "0.2"]) == 2
    assert "--position-error" in capsys.readouterr().err


def test_true_track_check_refuses_a_team_member_without_true_positions(tmp_path, capsys):
    """One vehicle sent no SIMSTATE (a real drone beside SITL ones): its true track is unknown,
    so `--track true` says so rather than judge the team without it."""
    out = tmp_path / "out"
    write_outdir(out, dataclasses.replace(ring_plan(), position_error_m=0.3))
    with Simulation(sim_vehicles(2, true_offset_m=(0.0, 0.1)), speedup=SPEEDUP) as sim:
        args = ["run", str(out), "--cell", str(CELL_M), "--timeout", "60", "--end", "hold"]
        assert main(args + [f"--vehicle={t.drone}={t.connection}" for t in targets(sim)]) == 0
    journal = out / "run.jsonl"
    lines = [line for line in journal.read_text().splitlines() if not ('"TruePosition"' in line and '"d2"' in line)]
    journal.write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert main(["verify", str(journal), "--cell", str(CELL_M), "--track", "true"]) == 2
    assert "no true positions of d2 (SIMSTATE" in capsys.readouterr().err
    assert main(["verify", str(journal), "--cell", str(CELL_M)]) == 0  # the reported track is all there
