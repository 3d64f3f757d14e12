"""The SITL launcher's argument handling, against fake `arducopter` / `sim_vehicle.py` scripts."""

import os
import subprocess
import time
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "sitl_configs" / "ardupilot" / "launch_copters.sh"
HOME = "-35.363262,149.165237,584,353"

FAKE = """#!/usr/bin/env bash
# records how it was started, then runs until signalled, like SITL
{ printf '%s\\n' "$PWD"; printf '%s\\n' "$@"; } > "$PWD/args.txt"
trap 'echo stopped > "$PWD/stopped.txt"; exit 0' TERM
while true; do sleep 0.05; done
"""


def _fake(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(FAKE)
    path.chmod(0o755)
    return path


def _run(*args, env=None, cwd=None):
    full_env = {k: v for k, v in os.environ.items() if k != "ARDUPILOT_HOME"}
    full_env.update(env or {})
    return subprocess.run(
        ["bash", str(SCRIPT), *map(str, args)], capture_output=True, text=True, env=full_env, cwd=cwd, timeout=30
    )


def _args(run_dir: Path, i: int) -> list[str]:
    f = run_dir / f"copter-{i}" / "args.txt"
    for _ in range(100):
        if f.exists() and f.read_text().endswith("\n"):
            break
        time.sleep(0.05)
    return f.read_text().splitlines()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is not alive
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.exists() and stat.read_text().split()[2] == "Z")


@pytest.fixture
def ardupilot(tmp_path):
    """A fake ArduPilot checkout: built binary and ArduPilot's copter defaults."""
    root = tmp_path / "ardupilot"
    _fake(root / "build" / "sitl" / "bin" / "arducopter")
    (root / "Tools" / "autotest" / "default_params").mkdir(parents=True)
    (root / "Tools" / "autotest" / "default_params" / "copter.parm").write_text("FRAME_CLASS 1\n")
    return root


def test_starts_instances_prints_vehicles_and_stops(ardupilot, tmp_path):
    run_dir = tmp_path / "run"
    res = _run(3, "--home", HOME, "--ids", "a,b,c", "--run-dir", run_dir, env={"ARDUPILOT_HOME": str(ardupilot)})
    assert res.returncode == 0, res.stderr
    pids = []
    try:
        assert res.stdout.splitlines()[-1] == (
            "--vehicle a=tcp:127.0.0.1:5760 --vehicle b=tcp:127.0.0.1:5770 --vehicle c=tcp:127.0.0.1:5780"
        )
        for i in range(3):
            d = run_dir / f"copter-{i}"
            pids.append(int((d / "pid").read_text()))
            cwd, *argv = _args(run_dir, i)
            assert cwd == str(d)
            opts = dict(zip(argv, argv[1:]))
            assert opts["-I"] == str(i) and opts["--home"] == HOME and opts["--serial0"] == "tcp:0"
            assert opts["--model"] == "+" and "-w" in argv
            defaults = opts["--defaults"].split(",")
            assert defaults == [
                str(ardupilot / "Tools/autotest/default_params/copter.parm"),
                str(SCRIPT.parent / "labyrinth-copter.parm"),
                str(d / "sysid.parm"),
            ]
            sysid = (d / "sysid.parm").read_text()
            assert f"MAV_SYSID {i + 1}\n" in sysid and f"SYSID_THISMAV {i + 1}\n" in sysid
            assert os.getsid(pids[-1]) == pids[-1]  # its own session: survives our exit
        assert all(_alive(p) for p in pids)
        again = _run(1, "--home", HOME, "--run-dir", run_dir, env={"ARDUPILOT_HOME": str(ardupilot)})
        assert again.returncode == 2 and "still running" in again.stderr
    finally:
        stop = _run("stop", "--run-dir", run_dir)
    assert stop.returncode == 0, stop.stderr
    assert "3 instance(s) stopped" in stop.stdout
    for _ in range(100):
        if not any(_alive(p) for p in pids):
            break
        time.sleep(0.05)
    assert not any(_alive(p) for p in pids)
    assert all((run_dir / f"copter-{i}" / "stopped.txt").exists() for i in range(3))  # SIGTERM, cleanly


def test_a_relative_ardupilot_home_still_finds_its_defaults(ardupilot, tmp_path):
    """SITL runs in its instance's folder: a relative ARDUPILOT_HOME (the README's
    `../shared/sitl/ardupilot`) must reach it as an absolute path."""
    run_dir = tmp_path / "run"
    res = _run(1, "--home", HOME, "--run-dir", run_dir, env={"ARDUPILOT_HOME": "ardupilot"}, cwd=tmp_path)
    try:
        assert res.returncode == 0, res.stderr
        _, *argv = _args(run_dir, 0)
        defaults = argv[argv.index("--defaults") + 1].split(",")
        assert defaults[0] == str(ardupilot / "Tools/autotest/default_params/copter.parm")
    finally:
        assert _run("stop", "--run-dir", run_dir).returncode == 0


def test_params_file_loads_last_for_every_instance(ardupilot, tmp_path):
    """`--params FILE` (e.g. wind-gps-noise.parm), relative to where the launcher runs, reaches
    every instance as an absolute path after Labyrinth's own defaults."""
    (tmp_path / "wind.parm").write_text("SIM_WIND_SPD 3\n")
    run_dir = tmp_path / "run"
    res = _run(
        2,
        "--home",
        HOME,
        "--run-dir",
        run_dir,
        "--params",
        "wind.parm",
        env={"ARDUPILOT_HOME": str(ardupilot)},
        cwd=tmp_path,
    )
    try:
        assert res.returncode == 0, res.stderr
        for i in range(2):
            _, *argv = _args(run_dir, i)
            defaults = argv[argv.index("--defaults") + 1].split(",")
            assert defaults[-2:] == [str(run_dir / f"copter-{i}" / "sysid.parm"), str(tmp_path / "wind.parm")]
    finally:
        assert _run("stop", "--run-dir", run_dir).returncode == 0


def test_an_instance_that_panics_at_start_stops_them_all_and_says_why(ardupilot, tmp_path):
    """What SITL does with a defaults file it cannot read: PANIC, then spin without a heartbeat."""
    (ardupilot / "build/sitl/bin/arducopter").write_text(
        "#!/usr/bin/env bash\n"
        'echo $$ > "$PWD/self.pid"\n'
        'if [ "$(basename "$PWD")" = copter-1 ]; then echo "PANIC: Failed to load defaults from x.parm"; fi\n'
        "while true; do sleep 0.05; done\n"
    )
    run_dir = tmp_path / "run"
    res = _run(2, "--home", HOME, "--run-dir", run_dir, env={"ARDUPILOT_HOME": str(ardupilot)})
    assert res.returncode == 2
    assert "copter-1 did not start: PANIC: Failed to load defaults from x.parm" in res.stderr
    pids = [int(p.read_text()) for p in run_dir.glob("copter-*/self.pid")]
    assert len(pids) == 2 and not any(_alive(p) for p in pids)


def test_sim_vehicle_when_no_binary_is_built(tmp_path):
    root = tmp_path / "ardupilot"
    _fake(root / "Tools" / "autotest" / "sim_vehicle.py")
    run_dir = tmp_path / "run"
    res = _run(1, "--home", HOME, "--run-dir", run_dir, "--speedup", "2", env={"ARDUPILOT_HOME": str(root)})
    try:
        assert res.returncode == 0, res.stderr
        _, *argv = _args(run_dir, 0)
        assert argv[:6] == ["-v", "ArduCopter", "-f", "+", "-I", "0"]
        assert "--no-mavproxy" in argv and f"--custom-location={HOME}" in argv
        assert argv[argv.index("-A") + 1] == "--serial0 tcp:0"
        assert argv[argv.index("--sysid") + 1] == "1"
        assert f"--add-param-file={run_dir / 'copter-0' / 'sysid.parm'}" in argv
        assert argv[argv.index("--speedup") + 1] == "2"
        assert res.stdout.splitlines()[-1] == "--vehicle d1=tcp:127.0.0.1:5760"
    finally:
        assert _run("stop", "--run-dir", run_dir).returncode == 0


def test_instance_option_moves_every_port(ardupilot, tmp_path):
    run_dir = tmp_path / "run"
    res = _run(2, "--home", HOME, "--instance", "40", "--run-dir", run_dir, env={"ARDUPILOT_HOME": str(ardupilot)})
    try:
        assert res.returncode == 0, res.stderr
        assert res.stdout.splitlines()[-1] == "--vehicle d1=tcp:127.0.0.1:6160 --vehicle d2=tcp:127.0.0.1:6170"
        for i in range(2):
            _, *argv = _args(run_dir, i)
            assert argv[argv.index("-I") + 1] == str(40 + i)
            assert f"MAV_SYSID {i + 1}\n" in (run_dir / f"copter-{i}" / "sysid.parm").read_text()
    finally:
        assert _run("stop", "--run-dir", run_dir).returncode == 0


def test_binary_option_without_ardupilot_home(tmp_path):
    binary = _fake(tmp_path / "bin" / "arducopter")
    run_dir = tmp_path / "run"
    res = _run(1, "--home", HOME, "--binary", binary, "--run-dir", run_dir, "--keep-eeprom")
    try:
        assert res.returncode == 0, res.stderr
        _, *argv = _args(run_dir, 0)
        assert "-w" not in argv
        assert argv[argv.index("--defaults") + 1].split(",")[0].endswith("labyrinth-copter.parm")
        assert "copter.parm not found" in res.stderr
    finally:
        assert _run("stop", "--run-dir", run_dir).returncode == 0


@pytest.mark.parametrize(
    "args, message",
    [
        (["0", "--home", HOME], "N must be a positive integer"),
        (["2", "--home", "1,2,3"], "--home must be LAT,LON,ALT,HDG"),
        (["2", "--home", HOME, "--ids", "a"], "--ids names 1 drones but N is 2"),
        (["1", "--home", HOME], "ARDUPILOT_HOME"),
        (["1", "--home", HOME, "--binary", "/nonexistent/arducopter"], "no such file"),
        (["1", "--home", HOME, "--frobnicate"], "unknown argument"),
        (["1", "--home"], "--home needs a value"),
        (["2", "--home", HOME, "--instance", "x"], "--instance must be an instance number"),
        (["2", "--home", HOME, "--instance", "5977"], "--instance must be an instance number 0..5976"),
        (["1", "--home", HOME, "--params", "nowhere.parm"], "--params: no such file: nowhere.parm"),
        (["1", "--home", HOME, "--params"], "--params needs a value"),
    ],
)
def test_rejects_bad_arguments(tmp_path, args, message):
    res = _run(*args, cwd=tmp_path)  # default run directory: ./sitl-run
    assert res.returncode == 2
    assert message in res.stderr
    assert not list(tmp_path.glob("sitl-run/copter-*/pid"))


def test_homes_from_mission_files(ardupilot, plan, tmp_path):
    from missions.export import write_missions
    from missions.mission import Firmware
    from missions.wpl import read_wpl

    write_missions(plan, tmp_path / "out")
    mdir = tmp_path / "out" / "missions"
    run_dir = tmp_path / "run"
    res = _run(2, "--home", HOME, "--homes", mdir, "--run-dir", run_dir, env={"ARDUPILOT_HOME": str(ardupilot)})
    try:
        assert res.returncode == 0, res.stderr
        for i, drone in enumerate(("d1", "d2")):
            _, *argv = _args(run_dir, i)
            home = read_wpl(mdir / f"{drone}.waypoints", firmware=Firmware.ARDUPILOT).home.position
            lat, lon, alt, hdg = argv[argv.index("--home") + 1].split(",")
            assert (round(float(lat) * 1e7), round(float(lon) * 1e7)) == (home.lat_e7, home.lon_e7)
            assert float(alt) == home.alt_m and hdg == HOME.split(",")[-1]
    finally:
        assert _run("stop", "--run-dir", run_dir).returncode == 0
    bad = _run(
        2,
        "--home",
        HOME,
        "--homes",
        mdir,
        "--ids",
        "d1,zz",
        "--run-dir",
        tmp_path / "run2",
        env={"ARDUPILOT_HOME": str(ardupilot)},
    )
    assert bad.returncode == 2 and "no mission file" in bad.stderr
    assert not list((tmp_path / "run2").glob("copter-*/pid"))  # nothing started
