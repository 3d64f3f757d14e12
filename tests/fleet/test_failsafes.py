"""Failsafes that would fly home indoors: pre-flight reads them from the vehicle and refuses
them by name (a mistake: at once, not at the timeout); `set_failsafes` sets them to land and
reads them back; the launchers' parameter files pass; `--end rtl` warns."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
from fleet_helpers import CELL_M, ring_plan, sim_vehicles, targets, write_outdir

from fleet.cli import build_parser
from fleet.commands.run import options_from_args
from fleet.errors import PreflightRefused
from fleet.manager.live import RTL_WARNING, RunOptions, run_search
from fleet.manager.preflight import parameter_problems
from fleet.manager.run_state import RunPhase
from mavlink_io.failsafes import ARDUCOPTER_FAILSAFES
from mavlink_io.firmware import ArduPilot, Px4
from mavlink_io.mock.config import ARDUPILOT_LAUNCHER_PARAMS, PX4_LAUNCHER_PARAMS
from mavlink_io.mock.flavours import ArduCopterFlavour, Px4Flavour
from mavlink_io.mock.runner import Simulation
from mavlink_io.params import ParamServer
from missions.mission import End

SPEEDUP = 20.0
OPTIONS = RunOptions(end=End.LAND, cell_m=CELL_M, timeout_s=60.0, heartbeat_timeout_s=10.0)
PARM = Path(__file__).resolve().parents[2] / "sitl_configs" / "ardupilot" / "labyrinth-copter.parm"


def _values(table: dict[str, tuple[float, int]]) -> dict[str, float]:
    return {n: v for n, (v, _) in table.items()}


@pytest.fixture
def outdir(tmp_path):
    write_outdir(tmp_path / "out", ring_plan())
    return tmp_path / "out"


def _refusal(outdir, options=OPTIONS, **changes) -> tuple[str, list[str]]:
    lines: list[str] = []
    with Simulation(sim_vehicles(2, position_ready_after_s=0.0, **changes), speedup=SPEEDUP) as sim:
        started = time.monotonic()
        with pytest.raises(PreflightRefused) as refused:
            run_search(outdir, targets(sim), options, show=lines.append)
        assert time.monotonic() - started < options.preflight_timeout_s / 4
        assert not sim.runners[0].copter.armed and not sim.runners[0].copter.mission
    return str(refused.value), lines


def test_stock_arducopter_failsafes_are_refused_naming_them(outdir):
    text, _ = _refusal(outdir, params={})
    assert "FS_THR_ENABLE 1 (always RTL) on losing RC (throttle failsafe): a return to launch flies" in text
    assert "set it to 3 (always land), or fleet run --set-failsafes" in text
    assert "FS_DR_ENABLE 2 (RTL) when the EKF starts dead reckoning" in text
    assert "BATT_FS_LOW_ACT" not in text and "FS_GCS_ENABLE" not in text  # stock 0: no action, not a return
    assert not (outdir / "run.jsonl").exists()


@pytest.mark.parametrize("name", [f.name for f in ARDUCOPTER_FAILSAFES])
def test_each_returning_arducopter_failsafe_is_named(name):
    values = {**_values(ArduCopterFlavour.DEFAULT_PARAMS), **ARDUPILOT_LAUNCHER_PARAMS, name: 6.0}
    problems = parameter_problems(ArduPilot(), values, (), altitude_m=1.5, accept_radius_m=0.3)
    assert [p.text.split(" ", 1)[0] for p in problems] == [name]
    assert "auto DO_LAND_START or RTL" in problems[0].text and not problems[0].waiting


def test_set_failsafes_sets_them_to_land_reads_them_back_and_flies(outdir):
    lines: list[str] = []
    options = RunOptions(**{**OPTIONS.__dict__, "set_failsafes": True})
    with Simulation(sim_vehicles(2, position_ready_after_s=0.0, params={}), speedup=SPEEDUP) as sim:
        outcome = run_search(outdir, targets(sim), options, show=lines.append)
        params = sim.runners[0].copter.params
        assert [params.get(n) for n in ("FS_THR_ENABLE", "FS_DR_ENABLE", "BATT_FS_LOW_ACT")] == [3, 1, 0]
    assert outcome.phase is RunPhase.DONE
    assert "d1: set FS_THR_ENABLE 1 (always RTL) -> 3 (always land)" in lines
    assert "d1: set FS_DR_ENABLE 2 (RTL) -> 1 (land)" in lines
    assert lines.index("d1: set FS_DR_ENABLE 2 (RTL) -> 1 (land)") < lines.index(
        "pre-flight checks passed for all 2 vehicles"
    )


def test_a_failsafe_that_does_not_take_is_refused(outdir, monkeypatch):
    """A vehicle that answers PARAM_SET with its old value (a read-only or clamped parameter)."""
    handle = ParamServer.handle

    def stubborn(self, msg, now):
        if msg._type == "PARAM_SET" and msg.param_id.rstrip("\0") == "FS_THR_ENABLE":
            msg.param_value = 1.0
        handle(self, msg, now)

    monkeypatch.setattr(ParamServer, "handle", stubborn)
    options = RunOptions(**{**OPTIONS.__dict__, "set_failsafes": True})
    text, _ = _refusal(outdir, options, params={})
    assert "FS_THR_ENABLE: set to 3 (always land), reads back 1" in text
    assert "FS_DR_ENABLE" not in text


def test_stock_px4_failsafes_are_refused_naming_them():
    values = _values(Px4Flavour.DEFAULT_PARAMS)
    problems = [p.text for p in parameter_problems(Px4(), values, (), altitude_m=1.5, accept_radius_m=0.3)]
    assert any(t.startswith("NAV_RCL_ACT 2 (return) on losing RC") for t in problems)
    assert not any(t.startswith(("COM_LOW_BAT_ACT", "NAV_DLL_ACT")) for t in problems)  # 0: warning, disabled
    values.update({"COM_LOW_BAT_ACT": 3, "NAV_DLL_ACT": 2})
    problems = [p.text for p in parameter_problems(Px4(), values, (), altitude_m=1.5, accept_radius_m=0.3)]
    assert any(t.startswith("COM_LOW_BAT_ACT 3 (return at critical, land at emergency level)") for t in problems)
    assert any(t.startswith("NAV_DLL_ACT 2 (return) on losing the ground station") for t in problems)


def test_the_launchers_failsafes_pass():
    ardupilot = {**_values(ArduCopterFlavour.DEFAULT_PARAMS), **ARDUPILOT_LAUNCHER_PARAMS}
    assert not parameter_problems(ArduPilot(), ardupilot, (), altitude_m=1.5, accept_radius_m=0.3)
    px4 = {**_values(Px4Flavour.DEFAULT_PARAMS), **PX4_LAUNCHER_PARAMS}
    assert not parameter_problems(Px4(), px4, (), altitude_m=1.5, accept_radius_m=0.3)


def test_the_ardupilot_parameter_file_is_what_the_mock_models():
    sets = dict(re.findall(r"^(\w+)\s+(\S+)", PARM.read_text(), flags=re.M))
    modelled = {n: float(v) for n, v in sets.items() if n in ArduCopterFlavour.DEFAULT_PARAMS}
    assert modelled == ARDUPILOT_LAUNCHER_PARAMS


def test_end_rtl_warns_before_preflight(outdir):
    options = RunOptions(**{**OPTIONS.__dict__, "end": End.RTL})
    _, lines = _refusal(outdir, options, params={})
    assert lines[0] == RTL_WARNING
    assert "through the walls" in RTL_WARNING


def test_the_run_option_reaches_the_preflight():
    parse = build_parser("run").parse_args
    assert options_from_args(parse(["run", "out", "--set-failsafes"])).set_failsafes
    assert not options_from_args(parse(["run", "out"])).set_failsafes
