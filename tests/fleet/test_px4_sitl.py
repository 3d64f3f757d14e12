"""A one-drone floor flown on a real PX4 SITL (PX4 v1.12 with SIH physics, from
../shared/sitl/px4 or $PX4_SITL_DIR), the way a user does it: `fleet plan`, `fleet missions
--firmware px4`, `sitl_configs/px4/launch_px4.sh`, then at once `fleet run` (its pre-flight waits
for the position and reads PX4's parameters back) and `fleet verify` of the journal. Skipped,
with the reason, when the binary is absent. The SITL runs in a temporary folder and is stopped
at the end, whatever happened."""

from __future__ import annotations

import fcntl
import json
import os
import socket
import subprocess
from pathlib import Path

import pytest

from fleet.cli import main
from fleet.manager.journal import read_journal
from planner.floors.catalogue import zigzag

REPO = Path(__file__).resolve().parents[2]
LAUNCHER = REPO / "sitl_configs" / "px4" / "launch_px4.sh"
PX4_DIR = Path(os.environ.get("PX4_SITL_DIR") or REPO.parent / "shared" / "sitl" / "px4")
ORIGIN = "45.1885,5.7245,212"  # SIH's magnetic field is set for Grenoble


def _held(lock: Path) -> bool:
    """Whether a running PX4 holds its instance lock (the file itself outlives it)."""
    try:
        with lock.open("r+b") as f:
            fcntl.lockf(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except FileNotFoundError:
        return False
    except OSError:
        return True
    return False


def _free_instance() -> int:
    """A PX4 instance number other runs are unlikely to use: its lock not held, its UDP port free."""
    for i in range(41, 50):
        if _held(Path(f"/tmp/px4_lock-{i}")):
            continue
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind(("127.0.0.1", 18570 + i))
            except OSError:
                continue
        return i
    pytest.skip("no free PX4 instance among 41..49 (/tmp/px4_lock-I or UDP 18570+I in use)")


@pytest.fixture
def px4_sitl(tmp_path):
    if not (PX4_DIR / "bin" / "px4").is_file():
        pytest.skip(f"no PX4 SITL at {PX4_DIR} (set PX4_SITL_DIR to a build with bin/px4 and etc/)")
    run_dir = tmp_path / "px4-run"
    yield run_dir, _free_instance()
    subprocess.run(["bash", str(LAUNCHER), "stop", "--run-dir", str(run_dir)], capture_output=True, timeout=30)


def _zigzag_missions(tmp_path):
    """OUTDIR of a one-drone zigzag at 1.5 m, planned and its PX4 missions written."""
    floor, out = tmp_path / "zigzag.json", tmp_path / "out"
    floor.write_text(json.dumps(zigzag().to_json()))
    assert main(["plan", str(floor), "-o", str(out), "--drones", "1", "--alt", "1.5"]) == 0
    assert main(["missions", str(out / "plan.json"), "--origin", ORIGIN, "--firmware", "px4", "-o", str(out)]) == 0
    return out


def _launched(out, run_dir, instance):
    """One PX4 SIH homed on the plan's first waypoint (its missions' home), launched."""
    launch = subprocess.run(
        ["bash", str(LAUNCHER), "1", "--home", ORIGIN, "--homes", str(out / "missions"), "--px4", str(PX4_DIR)]
        + ["--run-dir", str(run_dir), "--instance", str(instance)],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert launch.returncode == 0, launch.stderr
    return launch


def test_one_drone_zigzag_at_1_5_m_flies_on_px4_and_verifies(px4_sitl, tmp_path, capsys):
    run_dir, instance = px4_sitl
    out = _zigzag_missions(tmp_path)
    launch = _launched(out, run_dir, instance)
    assert launch.stdout.splitlines()[-1] == f"--connect udpin:127.0.0.1:14550 --sysid d1={instance + 1}"
    capsys.readouterr()
    # One process talks to this instance, so its own port will do (PX4 answers the first
    # ground station it hears; udpin:127.0.0.1:14550 would hear other users' instances too).
    link = f"d1=udpout:127.0.0.1:{18570 + instance}"
    status = main(["run", str(out), "--vehicle", link, "--timeout", "150", "--preflight-timeout", "60"])
    printed = capsys.readouterr().out
    assert status == 0, printed + (run_dir / f"px4-{instance}" / "px4.log").read_text()[-3000:]
    assert "pre-flight checks passed for all 1 vehicles" in printed and "journal check: CLEARED" in printed
    records = read_journal(out / "run.jsonl")
    modes = {r["event"]["mode"] for r in records if r["kind"] == "event" and r["event"]["type"] == "Status"}
    # fleet run ends with a landing where the mission ends (--end land, the default indoors)
    assert {"AUTO.TAKEOFF", "AUTO.LOITER", "AUTO.MISSION", "AUTO.LAND"} <= modes and "AUTO.RTL" not in modes
    highest = max(r["event"]["alt_m"] for r in records if r["kind"] == "event" and r["event"]["type"] == "Position")
    assert highest < 2.0  # indoors: take-off and mission at about 1.5 m
    assert main(["verify", str(out / "run.jsonl")]) == 0


def test_the_fence_read_back_from_px4_is_the_one_uploaded(px4_sitl, tmp_path):
    """PX4 v1.12 SIH takes the building's fence (fence.json of `fleet missions --firmware px4`)
    and reads its items back labelled mission_type 0, frame 5: the download takes them, equal."""
    from mavlink_io.client import GroundSession
    from mavlink_io.mission_item import MissionType
    from missions.fence import FILENAME, read_fence

    run_dir, instance = px4_sitl
    out = _zigzag_missions(tmp_path)
    launch = subprocess.run(
        ["bash", str(LAUNCHER), "1", "--home", ORIGIN, "--px4", str(PX4_DIR)]
        + ["--run-dir", str(run_dir), "--instance", str(instance)],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert launch.returncode == 0, launch.stderr
    sysid = instance + 1
    sent = read_fence(out / "missions" / FILENAME).items()
    with GroundSession(f"udpout:127.0.0.1:{18570 + instance}") as gcs:
        gcs.wait_heartbeat(sysid, 20)
        gcs.upload_mission(sysid, sent, mission_type=MissionType.FENCE)
        back = gcs.download_mission(sysid, mission_type=MissionType.FENCE)
    key = lambda it: (int(it.command), it.param1, it.x, it.y)  # noqa: E731
    assert [key(it) for it in back] == [key(it) for it in sent]
    assert {(it.frame, it.mission_type) for it in back} == {(5, 0)}  # PX4 v1.12's labels


def test_px4_arms_inside_the_building_fence_and_lands_on_a_breach(px4_sitl, tmp_path):
    """PX4 v1.12 SIH with the zigzag's fence and GF_ACTION 2 (hold): with PX4's default
    accelerations it refused to arm ("Arming denied, vehicle outside geofence": it checks a point
    its braking distance, about 5 m, ahead, out of a 1.2 m corridor); with px4-rc.params' indoor
    ones it arms at the mission's start. Flown 3 m out of the building with GF_ACTION 0, then
    GF_ACTION 5: it lands at once."""
    import math
    import time

    from mavlink_io.client import GroundSession
    from mavlink_io.command import CommandSender
    from mavlink_io.enums import MavParamType
    from mavlink_io.mission_item import MavCmd, MavFrame, MissionType
    from mavlink_io.params import ParamWrite
    from missions.fence import FILENAME, read_fence
    from planner.floors.geodesy import GeoOrigin, LocalFrame

    run_dir, instance = px4_sitl
    out = _zigzag_missions(tmp_path)
    _launched(out, run_dir, instance)
    sysid = instance + 1
    frame = LocalFrame(GeoOrigin(*(float(v) for v in ORIGIN.split(","))))

    with GroundSession(f"udpout:127.0.0.1:{18570 + instance}") as gcs:

        def gf_action(value: float) -> None:
            write = ParamWrite(
                (sysid, 1), {"GF_ACTION": (value, MavParamType.INT32)}, bytewise=gcs.firmware(sysid).param_bytewise
            )
            gcs.link.add(write)
            gcs.link.run_until(lambda: write.done, 10)
            gcs.link.remove(write)
            assert not write.unconfirmed

        def y_m(s) -> float:
            return float(frame.to_local(s.lon_deg, s.lat_deg)[1])

        home_alt = gcs.wait_for(sysid, lambda s: s.home_alt_msl_m is not None, 40).home_alt_msl_m
        gcs.upload_mission(sysid, read_fence(out / "missions" / FILENAME).items(), mission_type=MissionType.FENCE)
        gf_action(2)
        gcs.pump(3)
        gcs.arm(sysid)  # refused before the indoor accelerations
        gcs.command(sysid, MavCmd.NAV_TAKEOFF, (0, 0, 0, math.nan, math.nan, math.nan, home_alt + 1.5))
        gcs.wait_for(sysid, lambda s: (s.alt_rel_m or 0.0) > 1.2, 30, "the take-off")
        gf_action(0)
        lon, lat = frame.to_geo(2.0, -3.0)  # 3 m south of the outline's bottom edge
        params = (-1, 1, 0, math.nan, round(float(lat) * 1e7), round(float(lon) * 1e7), home_alt + 1.5)
        gcs.run(
            CommandSender(
                (sysid, 1), MavCmd.DO_REPOSITION, params, use_int=True, frame=MavFrame.GLOBAL, own_sysid=gcs.sysid
            ),
            10,
        )
        gcs.wait_for(sysid, lambda s: y_m(s) < -2.5, 60, "out of the building")
        gf_action(5)
        breached = time.monotonic()
        landing = gcs.wait_for(sysid, lambda s: s.mode == "AUTO.LAND", 20, "the breach's landing")
        after_s = time.monotonic() - breached
        print(f"PX4 breach: {landing.mode} {after_s:.2f} s (wall) after GF_ACTION 5, at y = {y_m(landing):.1f} m")
        texts = [t.text for t in gcs.state(sysid).statustexts]
    assert not any("outside geofence" in t for t in texts), texts
