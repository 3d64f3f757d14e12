"""Pre-flight readiness: `fleet run` waits for what ArduCopter reports (the pre-arm check bit, a
3D GPS fix, an estimator with an absolute position) and, when its time runs out, refuses with
the autopilot's own reasons. The mocks warm up like SITL (scaled); see `mavlink_io.mock.warmup`."""

from __future__ import annotations

import dataclasses
import time

import pytest
from fleet_helpers import ring_plan, sim_vehicles, targets, write_outdir

from fleet.errors import PreflightRefused
from fleet.manager.journal import read_journal
from fleet.manager.live import RunOptions, run_search
from fleet.manager.preflight import readiness_problems
from fleet.manager.run_state import RunPhase
from mavlink_io.enums import MavAutopilot
from mavlink_io.mock.runner import Simulation
from mavlink_io.mock.warmup import EKF_CONST_POS, EKF_READY, SITL_READY_S
from mavlink_io.telemetry import VehicleState
from missions.mission import End

_FIELDS = {f.name: None for f in dataclasses.fields(VehicleState)}


def _state(**changes) -> VehicleState:
    base = dict(_FIELDS, sysid=1, compid=1, autopilot=MavAutopilot.ARDUPILOTMEGA, mode="GUIDED", statustexts=())
    return VehicleState(**{**base, **changes})


def test_ardupilot_is_ready_only_with_a_fix_an_absolute_position_and_its_prearm_bit():
    ready = dict(gps_fix_type=6, ekf_flags=EKF_READY, prearm_ok=True)
    assert readiness_problems(_state(**ready)) == []
    texts = [p.text for p in readiness_problems(_state(**{**ready, "ekf_flags": EKF_CONST_POS}))]
    assert texts == ["estimator has no absolute position yet (EKF_STATUS_REPORT flags 0x0a7)"]
    texts = [p.text for p in readiness_problems(_state(**{**ready, "prearm_ok": False, "gps_fix_type": 1}))]
    assert texts == ["no 3D GPS fix (GPS_RAW_INT fix_type 1)", "pre-arm checks failing in GUIDED (SYS_STATUS)"]
    nothing_heard = [p.text for p in readiness_problems(_state())]
    assert len(nothing_heard) == 3 and all(p.waiting for p in readiness_problems(_state()))
    # PX4 reports none of these the ArduPilot way: only what it reports is checked
    assert readiness_problems(_state(autopilot=MavAutopilot.PX4)) == []


def test_run_waits_out_the_warmup_and_flies(tmp_path):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    options = RunOptions(end=End.HOLD, timeout_s=60.0, preflight_timeout_s=30.0)
    lines: list[str] = []
    with Simulation(sim_vehicles(2, position_ready_after_s=20.0), speedup=10.0) as sim:
        started = time.monotonic()
        outcome = run_search(out, targets(sim), options, show=lines.append)
    assert outcome.phase is RunPhase.DONE and outcome.verification.cleared
    assert time.monotonic() - started > 1.5  # 20 s of the mocks' time at 10x: it waited
    assert not any("Arm: command" in line for line in lines)  # arming was never refused
    # the warm-up's pre-arm texts: one status line per vehicle and change, not errors in the log
    assert any(line.startswith("d1 warming up (not an error), waits for: ") for line in lines)
    assert not any("PreArm:" in line for line in lines)
    journaled = [r["event"] for r in read_journal(out / "run.jsonl") if r["kind"] == "event"]
    assert not any("PreArm:" in e.get("text", "") for e in journaled)


def test_refused_at_the_timeout_with_the_autopilots_own_words(tmp_path):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    options = RunOptions(preflight_timeout_s=3.0)
    # SITL's warm-up at 10x: after 3 s (30 s of its time) home is set but the estimator is not ready
    with Simulation(sim_vehicles(2, position_ready_after_s=SITL_READY_S), speedup=10.0) as sim:
        with pytest.raises(PreflightRefused) as refused:
            run_search(out, targets(sim), options, show=lambda line: None)
        assert not any(r.copter.armed for r in sim.runners)
    lines = str(refused.value).splitlines()
    assert lines[0] == "pre-flight checks failed for 2 of 2 vehicles; nothing was flown:"
    for line in lines[1:]:
        assert "estimator has no absolute position yet (EKF_STATUS_REPORT flags 0x0a7)" in line
        assert "pre-arm checks failing in GUIDED" in line
        assert line.endswith("the autopilot says: PreArm: Need Position Estimate")
    assert not (out / "run.jsonl").exists()
