"""Failsafes on real ArduCopter SITL: its stock parameters (ArduPilot's own copter.parm, as
sim_vehicle.py loads them) fly home on losing RC (FS_THR_ENABLE 1) and when the EKF starts
dead reckoning (FS_DR_ENABLE 2), and pre-flight refuses them, naming each; `--set-failsafes`
sets them to land on the firmware itself; the launcher's labyrinth-copter.parm passes. The
mock's stock failsafes are SITL's."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from contextlib import closing

import pytest
from sitl_site import HOME, ORIGIN, SPEEDUP

from fleet.errors import PreflightRefused
from fleet.manager.preflight import PreflightLimits
from fleet.manager.readying import await_ready
from fleet.manager.vehicles import Fleet
from fleet.sitl import BINARY, free_instances
from mavlink_io.mock.flavours import ArduCopterFlavour
from mavlink_io.params import ParamRead
from missions.mission import Firmware
from missions.upload import Target
from planner.floors.geodesy import LocalFrame, parse_origin

FRAME = LocalFrame(parse_origin(ORIGIN))


@pytest.fixture
def stock_copter(ardupilot, tmp_path):
    """One SITL copter with ArduPilot's copter.parm alone (no Labyrinth parameters)."""
    instance = free_instances(1)
    defaults = ardupilot / "Tools" / "autotest" / "default_params" / "copter.parm"
    proc = subprocess.Popen(
        [str(ardupilot / BINARY), "--model", "+", "--speedup", f"{SPEEDUP:g}", "--home", HOME, "-I", str(instance)]
        + ["--serial0", "tcp:0", "--defaults", str(defaults), "-w"],
        cwd=tmp_path,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        yield Target("d1", f"tcp:127.0.0.1:{5760 + 10 * instance}")
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=10)


def _fleet(target: Target) -> Fleet:
    deadline = time.monotonic() + 20
    while True:  # the TCP port opens a moment after the process starts
        try:
            return Fleet([target])
        except Exception:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)


def _read(target: Target, names) -> dict[str, float]:
    with closing(_fleet(target)) as fleet:
        assert not fleet.discover(20.0)
        read = ParamRead((fleet.sysids[target.drone], 1), names, bytewise=False)
        fleet.session(target.drone).link.add(read)
        while not read.done:
            fleet.step(0.05)
    return read.values


def _ready(target: Target, *, set_failsafes: bool = False) -> list[str]:
    """Pre-flight of one vehicle for a 1.5 m flight; the lines it showed."""
    shown: list[str] = []
    with closing(_fleet(target)) as fleet:
        assert not fleet.discover(20.0)
        await_ready(
            fleet,
            {target.drone: (0.0, 0.0)},
            firmware=Firmware.ARDUPILOT,
            frame=FRAME,
            timeout_s=90.0,
            limits=PreflightLimits(),
            show=shown.append,
            altitude_m=1.5,
            accept_radius_m=0.3,
            set_failsafes=set_failsafes,
        )
    return shown


def test_stock_failsafes_are_refused_naming_them_then_set(stock_copter):
    with pytest.raises(PreflightRefused) as refused:
        _ready(stock_copter)
    text = str(refused.value)
    assert "FS_THR_ENABLE 1 (always RTL) on losing RC" in text
    assert "FS_DR_ENABLE 2 (RTL) when the EKF starts dead reckoning" in text
    assert "BATT_FS" not in text and "FS_GCS_ENABLE" not in text  # stock 0: no action
    stock = ArduCopterFlavour.DEFAULT_PARAMS
    assert _read(stock_copter, stock) == {n: v for n, (v, _) in stock.items()}  # what the mock models
    shown = _ready(stock_copter, set_failsafes=True)
    assert "d1: set FS_THR_ENABLE 1 (always RTL) -> 3 (always land)" in shown
    assert "d1: set FS_DR_ENABLE 2 (RTL) -> 1 (land)" in shown
    assert shown[-1] == "pre-flight checks passed for all 1 vehicles"


def test_the_launchers_parameters_pass(sitl):
    (target,) = sitl(["d1"]).targets
    shown = _ready(target)
    assert shown[-1] == "pre-flight checks passed for all 1 vehicles"
    assert not any(" set " in line for line in shown)
