"""The PX4 path of `fleet upload` and `fleet run` against the mock's PX4 over loopback TCP:
parameters that would make the mission fail are refused before flight, PX4's rejection of a
mission after its upload is reported in its own words, the autopilot's warnings reach the
operator and the journal, and a rejection mid-run is trouble rather than a later "stuck"."""

from __future__ import annotations

import time

import pytest
from fleet_helpers import CELL_M, ORIGIN, sim_vehicles, targets, write_outdir
from test_coordinator import Script

from fleet.errors import PreflightRefused
from fleet.manager.events import AutopilotText, TroubleKind
from fleet.manager.journal import read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.run_state import RunPhase
from mavlink_io.enums import MavSeverity
from mavlink_io.mock.runner import Simulation
from missions.mission import End
from missions.upload import upload_missions
from planner.floors.floorplan import floor_from_rings
from planner.plan_file import DronePlan, Plan, Waypoint

SPEEDUP = 20.0
OPTIONS = RunOptions(end=End.LAND, cell_m=CELL_M, timeout_s=60.0, heartbeat_timeout_s=10.0)


def corridor_plan(alt_m: float = 1.5) -> Plan:
    """One drone along an L corridor at an indoor altitude (the floor `fleet run` was reported
    to fail on PX4 with)."""
    floor = floor_from_rings([(0, 0), (12, 0), (12, 12), (9, 12), (9, 3), (0, 3)])
    d1 = DronePlan("d1", (Waypoint(1.5, 1.5), Waypoint(10.5, 1.5), Waypoint(10.5, 10.5)))
    return Plan(floor, (d1,), origin=ORIGIN, speed_m_s=2.0, altitude_m=alt_m)


@pytest.fixture
def outdir(tmp_path):
    write_outdir(tmp_path / "out", corridor_plan(), firmware="px4")
    return tmp_path / "out"


def test_px4_defaults_are_refused_before_anything_flies(outdir):
    """PX4's own NAV_ACC_RAD (2 m), MIS_TAKEOFF_ALT (2.5 m) and RTL_RETURN_ALT (30 m) would make
    a 1.5 m mission fail, and its NAV_RCL_ACT (2, return) fly home through the walls: read by
    PARAM_REQUEST_READ and refused as mistakes (once they have stood for the pre-flight's
    settling time, not at its timeout), each named."""
    with Simulation(sim_vehicles(1, px4=True, position_ready_after_s=0.0, params={}), speedup=SPEEDUP) as sim:
        started = time.monotonic()
        with pytest.raises(PreflightRefused) as refused:
            run_search(outdir, targets(sim, ("d1",)), OPTIONS, show=lambda line: None)
        assert time.monotonic() - started < OPTIONS.preflight_timeout_s / 4
        assert not sim.runners[0].copter.armed and not sim.runners[0].copter.mission
    text = str(refused.value)
    assert "NAV_ACC_RAD 2 m: PX4 rejects a take-off to 1.5 m" in text
    assert "MIS_TAKEOFF_ALT 2.5 m is above the flight altitude 1.5 m" in text
    assert "RTL_RETURN_ALT 30 m is above the flight altitude 1.5 m" in text
    assert "NAV_RCL_ACT 2 (return) on losing RC (and, on v1.12, all links)" in text
    assert not (outdir / "run.jsonl").exists()


def test_the_launchers_parameters_fly_the_indoor_floor(outdir):
    lines: list[str] = []
    with Simulation(sim_vehicles(1, px4=True), speedup=SPEEDUP) as sim:
        outcome = run_search(outdir, targets(sim, ("d1",)), OPTIONS, show=lines.append)
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared
    assert "pre-flight checks passed for all 1 vehicles" in lines


def test_upload_reports_px4s_own_rejection_and_clears_it(outdir):
    """`fleet upload` (no pre-flight): the transfer is ACCEPTED, then PX4's feasibility check
    says no in a STATUSTEXT; the upload fails with those words, and the mission is cleared."""
    params = {"MIS_TAKEOFF_ALT": 1.0}  # NAV_ACC_RAD stays PX4's 2 m
    with Simulation(sim_vehicles(1, px4=True, position_ready_after_s=0.0, params=params), speedup=SPEEDUP) as sim:
        (result,) = upload_missions(outdir, targets(sim, ("d1",)))
        assert not sim.runners[0].copter.mission
    assert not result.ok
    assert "rejected the mission after the upload: 'Mission rejected: Takeoff altitude too low!'" in result.detail
    assert result.detail.endswith("its mission was cleared")


def test_autopilot_warnings_are_shown_and_journaled(outdir):
    lines: list[str] = []
    shown = {"yes": "Preflight Fail: Compass inconsistent", "no": "[logger] ./log/2026-01-01.ulg"}

    def say(copter, now):
        copter._text(shown["yes"], MavSeverity.WARNING)
        copter._text(shown["no"], MavSeverity.INFO)

    with Simulation(sim_vehicles(1, px4=True), speedup=SPEEDUP) as sim:

        def show(line: str) -> None:
            lines.append(line)
            if "search started" in line:
                sim.runners[0].inject(say)

        outcome = run_search(outdir, targets(sim, ("d1",)), OPTIONS, show=show)
    assert outcome.phase is RunPhase.DONE
    assert any(line.endswith(f"d1: autopilot: {shown['yes']}") for line in lines)
    assert not any(shown["no"] in line for line in lines)
    texts = [r["event"] for r in read_journal(outdir / "run.jsonl") if r["kind"] == "event"]
    texts = [e for e in texts if e["type"] == "AutopilotText"]
    assert [(e["text"], e["severity"], e["mission_rejected"]) for e in texts] == [(shown["yes"], 4, False)]


def test_a_rejection_before_the_search_aborts_with_px4s_words():
    s = Script()
    s.answer(s.poll())  # GUIDED
    s.send(AutopilotText("d1", 2, "Mission rejected: Takeoff altitude too low!", mission_rejected=True))
    s.poll()
    assert s.coord.phase is RunPhase.ABORTED
    trouble = [n for n in s.notes if getattr(n, "kind", None) is TroubleKind.MISSION_REJECTED]
    assert [t.detail for t in trouble] == ["Mission rejected: Takeoff altitude too low!"]
    assert [n.detail for n in s.notes if getattr(n, "what", "") == "aborted"] == [
        "d1 mission rejected before the search started"
    ]


def test_a_rejection_mid_search_is_trouble_not_stuck():
    s = Script()
    s.to_search()
    s.send(AutopilotText("d2", 4, "Mission rejected: Takeoff altitude too low!", mission_rejected=True))
    s.send(AutopilotText("d1", 4, "Preflight Fail: Compass inconsistent"))
    assert s.coord.phase is RunPhase.HALTED  # the script's coordinator does not re-plan
    assert s.coord.halt.kind is TroubleKind.MISSION_REJECTED and s.coord.halt.drone == "d2"
    assert ("autopilot", "d1", "Preflight Fail: Compass inconsistent") in [
        (n.what, n.drone, n.detail) for n in s.notes if hasattr(n, "what")
    ]
