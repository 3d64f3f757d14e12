"""`sitl_configs/px4/launch_px4.sh` against a fake PX4 build (a script standing in for bin/px4),
and its parameter file against the mock's model of it."""

import os
import re
import subprocess
import time
from pathlib import Path

import pytest

from mavlink_io.mock.config import PX4_LAUNCHER_PARAMS
from mavlink_io.mock.flavours import Px4Flavour

HERE = Path(__file__).resolve().parents[2] / "sitl_configs" / "px4"
SCRIPT = HERE / "launch_px4.sh"
HOME = "45.1885,5.7245,212"

# records how it was started (and what its startup script would find on PATH), then runs
# until signalled, like PX4
FAKE = """#!/usr/bin/env bash
{ printf '%s\\n' "$PWD" "$PX4_SIM_MODEL" "$PX4_HOME_LAT,$PX4_HOME_LON,$PX4_HOME_ALT" \\
    "$(command -v px4-rc.params)" "$(readlink "$(command -v px4-commander)")"; printf '%s\\n' "$@"; } > "$PWD/args.txt"
trap 'echo stopped > "$PWD/stopped.txt"; exit 0' TERM
while true; do sleep 0.05; done
"""


@pytest.fixture
def px4(tmp_path):
    root = tmp_path / "px4-build"
    (root / "bin").mkdir(parents=True)
    (root / "bin" / "px4").write_text(FAKE)
    (root / "bin" / "px4").chmod(0o755)
    (root / "bin" / "px4-alias.sh").write_text(
        "alias commander='px4-commander --instance $px4_instance'\nalias param='px4-param --instance $px4_instance'\n"
    )
    airframes = root / "etc" / "init.d-posix" / "airframes"
    airframes.mkdir(parents=True)
    (airframes / "10040_sihsim_quadx").write_text("# SIH quadrotor\n")
    return root


def _run(*args, cwd=None):
    env = {k: v for k, v in os.environ.items() if k != "PX4_SITL_DIR"}
    return subprocess.run(
        ["bash", str(SCRIPT), *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd, timeout=30
    )


def _started(run_dir: Path, i: int) -> list[str]:
    f = run_dir / f"px4-{i}" / "args.txt"
    for _ in range(100):
        if f.exists() and len(f.read_text().splitlines()) >= 13:
            break
        time.sleep(0.05)
    return f.read_text().splitlines()


def test_starts_instances_with_links_and_parameters_then_stops(px4, tmp_path):
    run_dir = tmp_path / "run"
    (run_dir / "px4-5" / "eeprom").mkdir(parents=True)
    (run_dir / "px4-5" / "eeprom" / "parameters_10040").write_text("old")
    res = _run(2, "--home", HOME, "--px4", px4, "--ids", "a,b", "--run-dir", run_dir, "--instance", 5)
    assert res.returncode == 0, res.stderr
    pids = [int((run_dir / f"px4-{i}" / "pid").read_text()) for i in (5, 6)]
    try:
        assert res.stdout.splitlines()[-1] == "--connect udpin:127.0.0.1:14550 --sysid a=6 --sysid b=7"
        for i in (5, 6):
            cwd, model, home, params, module, *argv = _started(run_dir, i)
            assert (cwd, model, home) == (str(run_dir / f"px4-{i}"), "sihsim_quadx", HOME)
            assert params == str(HERE / "px4-rc.params")  # PX4's rcS sources the first on PATH
            assert module == "px4" and (run_dir / "bin" / "px4").resolve() == (px4 / "bin" / "px4").resolve()
            assert argv == ["-d", str(px4 / "etc"), "-s", "etc/init.d-posix/rcS", "-i", str(i), "-w", cwd]
        assert not (run_dir / "px4-5" / "eeprom").exists()  # wiped: the parameter file applies afresh
        assert all(os.getsid(p) == p for p in pids)  # each in its own session: it outlives the script
        again = _run(1, "--home", HOME, "--px4", px4, "--run-dir", run_dir)
        assert again.returncode == 2 and "still running" in again.stderr
    finally:
        stop = _run("stop", "--run-dir", run_dir)
    assert stop.returncode == 0 and "2 instance(s) stopped" in stop.stdout, stop.stderr
    assert all((run_dir / f"px4-{i}" / "stopped.txt").exists() for i in (5, 6))  # SIGTERM: PX4 shuts down cleanly


def test_homes_from_px4_missions(px4, plan, tmp_path):
    from missions.export import write_missions

    write_missions(plan, tmp_path / "out", firmware="px4")
    mdir, run_dir = tmp_path / "out" / "missions", tmp_path / "run"
    res = _run(2, "--home", HOME, "--px4", px4, "--homes", mdir, "--run-dir", run_dir)
    try:
        assert res.returncode == 0, res.stderr
        for i, drone in enumerate(("d1", "d2")):
            row = (mdir / f"{drone}.waypoints").read_text().splitlines()[1].split("\t")
            assert _started(run_dir, i)[2] == ",".join(row[8:11])
    finally:
        assert _run("stop", "--run-dir", run_dir).returncode == 0


@pytest.mark.parametrize(
    "args, message",
    [
        (["0", "--home", HOME], "N must be a positive integer"),
        (["1", "--home", "1,2"], "--home must be LAT,LON,ALT"),
        (["1", "--home", HOME], "give --px4 DIR"),
        (["1", "--home", HOME, "--px4", "/nonexistent"], "no bin/px4 and etc/init.d-posix"),
        (["2", "--home", HOME, "--ids", "a"], "--ids names 1 drones but N is 2"),
        (["1", "--home", HOME, "--instance", "x"], "--instance must be a whole number"),
        (["1", "--frobnicate"], "unknown argument"),
    ],
)
def test_rejects_bad_arguments(tmp_path, args, message):
    res = _run(*args, cwd=tmp_path)
    assert res.returncode == 2 and message in res.stderr
    assert not list(tmp_path.glob("px4-run/px4-*/pid"))


def test_parameter_file_is_what_the_mock_models():
    text = (HERE / "px4-rc.params").read_text()
    sets = re.findall(r"^param set (\w+) (\S+)$", text, flags=re.M)
    assert {name: float(value) for name, value in sets} == PX4_LAUNCHER_PARAMS
    assert set(PX4_LAUNCHER_PARAMS) <= set(Px4Flavour.DEFAULT_PARAMS)
