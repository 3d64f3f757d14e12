"""The console driven in a pseudo-terminal: `fleet run --console` shows the vehicles and reacts
to pause and abort; `fleet console` alone shows any vehicle and commands it."""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys
import time

import pytest
from fleet_helpers import ring_plan, sim_vehicles, targets, write_outdir

from fleet.console import Row, parse_command, render
from fleet.errors import FleetInputError
from fleet.manager.events import Operator, OperatorAction
from mavlink_io.enums import CopterMode
from mavlink_io.mock.runner import Simulation

ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


class Pty:
    """A `fleet` subprocess on a pseudo-terminal; `expect` reads until a pattern shows."""

    def __init__(self, *args: str):
        self.master, slave = os.openpty()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "fleet.cli", *args], stdin=slave, stdout=slave, stderr=slave, close_fds=True
        )
        os.close(slave)
        self.text = ""

    def expect(self, pattern: str, timeout_s: float = 20.0) -> str:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if re.search(pattern, ANSI.sub("", self.text)):
                return self.text
            ready, _, _ = select.select([self.master], [], [], 0.1)
            if ready:
                try:
                    self.text += os.read(self.master, 65536).decode("utf-8", "replace")
                except OSError:  # the process ended
                    break
        raise AssertionError(f"{pattern!r} never showed; screen:\n{ANSI.sub('', self.text)[-3000:]}")

    def send(self, line: str) -> None:
        os.write(self.master, (line + "\n").encode())

    def wait(self, timeout_s: float = 30.0) -> int:
        try:
            while self.proc.poll() is None and timeout_s > 0:
                ready, _, _ = select.select([self.master], [], [], 0.1)
                if ready:
                    try:
                        self.text += os.read(self.master, 65536).decode("utf-8", "replace")
                    except OSError:
                        pass
                timeout_s -= 0.1
            return self.proc.wait(timeout=1)
        finally:
            os.close(self.master)


def wait_until(cond, timeout_s=10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.05)
    return cond()


def test_parse_command():
    assert parse_command("pause") == Operator(OperatorAction.PAUSE)
    assert parse_command(" Release d2 ") == Operator(OperatorAction.RELEASE, "d2")
    for bad in ("", "release", "abort now", "land"):
        with pytest.raises(FleetInputError):
            parse_command(bad)


def test_render_lines_up_columns_and_shows_the_log():
    rows = [
        Row("d1", 1, "flying 2/3", "AUTO", True, 80, "(1.0, 2.0) 3.0 m", "4/7", "-", 0.4),
        Row("d22", None, "lost", "-", None, None, "-", "-", "waits for d1#2", None),
    ]
    text = render("title", rows, ["  0.0 s  search started"])
    lines = text.splitlines()
    header = next(line for line in lines if line.startswith("id"))
    assert header.index("sysid") == lines[lines.index(header) + 1].index(" 1 ") + 1
    assert "waits for d1#2" in text and "search started" in text and "80%" in text


def test_run_console_shows_vehicles_and_reacts_to_pause_and_abort(tmp_path):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    with Simulation(sim_vehicles(2), speedup=2.0) as sim:
        args = ["run", str(out), "--console", "--cell", "0.5", "--timeout", "60", "--end", "land"]
        for t in targets(sim):
            args += ["--vehicle", f"{t.drone}={t.connection}"]
        term = Pty(*args)
        term.expect(r"d2\s+2\s+guard")  # d2 holds for d1
        term.expect(r"d1\s+1\s+flying")
        term.send("pause")
        term.expect(r"run: paused")
        assert wait_until(lambda: all(r.copter.mode == CopterMode.BRAKE for r in sim.runners))
        term.send("abort")
        status = term.wait()
        modes = [r.copter.mode for r in sim.runners]
    assert status == 1
    assert modes == [CopterMode.LAND, CopterMode.LAND]
    assert "search NOT complete" in ANSI.sub("", term.text)


def test_console_alone_shows_any_vehicle_and_commands_it():
    with Simulation(sim_vehicles(1), speedup=5.0) as sim:
        term = Pty("console", "--connect", targets(sim, ("x",))[0].connection, "--duration", "15")
        term.expect(r"sysid 1: heard")
        term.expect(r"\n1\s+1\s+-\s+STABILIZE\s+no\s+100%")
        term.send("abort")
        term.expect(r"sysid 1: abort: RTL accepted")
        assert sim.runners[0].copter.mode == CopterMode.RTL
        term.proc.terminate()
        term.wait()


def test_console_names_vehicles_and_places_them_as_fleet_run_does(tmp_path):
    out = tmp_path / "out"
    write_outdir(out, ring_plan())
    with Simulation(sim_vehicles(2), speedup=5.0) as sim:
        one, two = (t.connection for t in targets(sim))
        term = Pty("console", str(out), "--vehicle", f"d1={one}", "--connect", two, "--sysid", "d2=2")
        term.expect(r"d1 \(sysid 1\): heard")
        term.expect(r"d2 \(sysid 2\): heard")
        # in the plan's metres (vehicle 2 stands 3 m east of vehicle 1, on the plan's origin)
        term.expect(r"\nd1\s+1\s+-\s+STABILIZE\s+no\s+100%\s+\(0\.0, 0\.0\)")
        term.expect(r"\nd2\s+2\s+-\s+STABILIZE\s+no\s+100%\s+\(3\.0, 0\.0\)")
        term.send("abort")
        term.expect(r"d2 \(sysid 2\): abort: RTL accepted")
        term.proc.terminate()
        term.wait()


def test_console_needs_a_link():
    status = subprocess.run(
        [sys.executable, "-m", "fleet.cli", "console", "--duration", "1"], capture_output=True, text=True, timeout=30
    )
    assert status.returncode == 2
    assert (
        status.stderr
        == "fleet console: error: give --connect CONNECTION or --vehicle ID=CONNECTION (repeat for more)\n"
    )
