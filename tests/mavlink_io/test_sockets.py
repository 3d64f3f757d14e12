"""Mock vehicles and our ground station over real loopback sockets."""

import socket
import subprocess
import sys
import time

import pytest
from mavlink_io_helpers import waypoints

from mavlink_io.client import GroundSession, download_mission, upload_mission
from mavlink_io.enums import MavMissionResult, MavResult
from mavlink_io.errors import CommandTimeout, LinkTimeout, MissionAckError, MissionTimeout, OperationTimeout
from mavlink_io.heartbeat import LinkEventKind
from mavlink_io.mission import MissionTimeouts, MissionUpload
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.runner import Simulation, SimVehicle
from mavlink_io.signing import ground_signing, vehicle_signing
from mavlink_io.transports import Endpoint

KEY = bytes(range(100, 132))


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tcp(runner):
    return f"tcp:127.0.0.1:{runner.tcp_address[1]}"


def test_several_vehicles_on_tcp_and_one_udp_port():
    port = free_udp_port()
    out = Endpoint("udpout", "127.0.0.1", port)
    vehicles = [SimVehicle(CopterConfig.fast(sysid), 0, out) for sysid in (1, 2, 3)]
    with Simulation(vehicles, speedup=4) as sim:
        for i, runner in enumerate(sim.runners):
            with GroundSession(tcp(runner)) as gcs:
                items = waypoints(20 + i)
                gcs.wait_heartbeat(i + 1, timeout_s=5)
                gcs.upload_mission(i + 1, items)
                assert gcs.download_mission(i + 1) == items
                assert gcs.vehicles() == [(i + 1, 1)]
        with GroundSession(f"udpin:127.0.0.1:{port}", link_timeout_s=1.5) as gcs:
            for sysid in (1, 2, 3):
                gcs.wait_heartbeat(sysid, timeout_s=5)
            assert gcs.vehicles() == [(1, 1), (2, 1), (3, 1)]
            # one link, three vehicles: each transfer reaches only its target
            gcs.upload_mission(2, waypoints(7))
            assert len(gcs.download_mission(2)) == 7 and len(gcs.download_mission(3)) == 22
            errors = gcs.upload_missions({1: waypoints(30), 2: waypoints(31), 3: waypoints(32)})
            assert errors == {1: None, 2: None, 3: None}
            assert [len(r.copter.mission) for r in sim.runners] == [30, 31, 32]
            with pytest.raises(OperationTimeout):
                gcs.run(MissionUpload((1, 1), waypoints(100), own_sysid=255), timeout_s=0.01)
            gcs.set_mode(3, "GUIDED")
            gcs.arm(3)
            assert gcs.wait_for(3, lambda s: s.armed and s.mode == "GUIDED", 3).armed
            assert not gcs.state(1).armed
            sim.runners[0].stop()  # vehicle 1 dies
            gcs.pump(2.0)
            events = [(e.kind, e.sysid) for e in gcs.events()]
            assert (LinkEventKind.LOST, 1) in events and (LinkEventKind.LOST, 2) not in events
            assert not gcs.state(1).link_ok and gcs.state(2).link_ok


def test_one_shot_helpers_errors_and_loss():
    cfg = CopterConfig.fast(1)
    with Simulation([SimVehicle(cfg, 0)], speedup=1, loss=0.2, seed=3) as sim:
        conn = tcp(sim.runners[0])
        items = waypoints(30)
        quick = MissionTimeouts(default_s=0.3, item_s=0.05, retries=20)
        upload_mission(conn, 1, items, timeouts=quick)
        assert download_mission(conn, 1, timeouts=quick) == items
        with pytest.raises(LinkTimeout, match="system 9"):
            upload_mission(conn, 9, items, heartbeat_timeout_s=0.5)
        sim.runners[0].inject(lambda copter, now: copter.refuse_missions())
        with pytest.raises(MissionAckError) as info:
            upload_mission(conn, 1, items, timeouts=quick)
        assert info.value.code == MavMissionResult.NO_SPACE and info.value.exit_code == 1


def test_set_current_falls_back_over_sockets():
    cfg = CopterConfig.fast(4, set_current_command=False)
    with Simulation([SimVehicle(cfg, 0)]) as sim, GroundSession(tcp(sim.runners[0])) as gcs:
        gcs.wait_heartbeat(4)
        gcs.upload_mission(4, waypoints(5))
        with pytest.raises(Exception) as info:
            gcs.command(4, 224, (3,))
        assert info.value.result == MavResult.UNSUPPORTED
        gcs.set_current(4, 3)
        assert gcs.wait_for(4, lambda s: s.mission_seq == 3, 2).mission_seq == 3


def test_signing_accepted_and_refused():
    cfg = CopterConfig.fast(5)
    with Simulation([SimVehicle(cfg, 0)], signing=vehicle_signing(KEY)) as sim:
        conn = tcp(sim.runners[0])
        fast = MissionTimeouts(default_s=0.3, item_s=0.1, retries=2)
        with GroundSession(conn, signing=ground_signing(KEY, require_signed_telemetry=True)) as gcs:
            assert gcs.wait_heartbeat(5, 3).signed
            gcs.upload_mission(5, waypoints(10))
            gcs.set_mode(5, "GUIDED")
        with GroundSession(conn) as plain:
            state = plain.wait_heartbeat(5, 3)  # telemetry is readable unsigned...
            assert state.mode == "GUIDED" and not state.signed  # no key: signatures unchecked
            with pytest.raises(MissionTimeout):  # ...but mission writes are ignored
                plain.upload_mission(5, waypoints(3), timeouts=fast)
            with pytest.raises(CommandTimeout):
                plain.command(5, 400, (1,), timeout_s=0.3, retries=1)
        with GroundSession(conn, signing=ground_signing(bytes(32))) as wrong:
            wrong.wait_heartbeat(5, 3)
            with pytest.raises(MissionTimeout):
                wrong.upload_mission(5, waypoints(3), timeouts=fast)
        assert sim.runners[0].copter.missions.items() == waypoints(10)


def test_unsigned_vehicle_refused_by_strict_ground():
    with Simulation([SimVehicle(CopterConfig.fast(6), 0)]) as sim:
        with GroundSession(tcp(sim.runners[0]), signing=ground_signing(KEY, require_signed_telemetry=True)) as gcs:
            with pytest.raises(LinkTimeout):
                gcs.wait_heartbeat(6, 1.5)


def test_fleet_sim_process_serves_sitl_port_and_stops_on_sigterm():
    instance = 331  # TCP 127.0.0.1:9070, away from the SITL ports other tests may use
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "fleet.cli",
            "sim",
            "--instance",
            str(instance),
            "--sysid",
            "7",
            "--fast",
            "--speedup",
            "2",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert line.startswith("sysid 7: tcp:127.0.0.1:9070"), line + proc.stderr.read()
        with GroundSession("tcp:127.0.0.1:9070") as gcs:
            assert gcs.wait_heartbeat(7, 5).firmware == "ardupilot"
            gcs.upload_mission(7, waypoints(3))
        proc.terminate()
        assert proc.wait(timeout=10) == 0
        assert "stopped" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_link_cut_restore_latency_and_duplicate_sysids():
    port = free_udp_port()
    out = Endpoint("udpout", "127.0.0.1", port)
    twins = [SimVehicle(CopterConfig.fast(8), 0, out), SimVehicle(CopterConfig.fast(8), 0, out)]
    with Simulation(twins) as sim, GroundSession(f"udpin:127.0.0.1:{port}", link_timeout_s=1.5) as gcs:
        gcs.wait_heartbeat(8, 3)
        gcs.pump(1.2)
        kinds = [e.kind for e in gcs.events()]
        assert kinds[:2] == [LinkEventKind.FOUND, LinkEventKind.DUPLICATE]
        sim.runners[1].stop()
        faults = sim.runners[0].link.faults
        faults.cut = True
        gcs.pump(2.0)
        assert [e.kind for e in gcs.events()] == [LinkEventKind.LOST]
        faults.cut = False
        gcs.wait_heartbeat(8, 3)
        assert [e.kind for e in gcs.events()] == [LinkEventKind.REGAINED]
        faults.latency_out_s = faults.latency_in_s = 0.2
        t0 = time.monotonic()
        gcs.command(8, 511, (33, 200_000))
        assert time.monotonic() - t0 >= 0.4
