"""`fleet upload` end to end: real mock ArduCopters on loopback TCP/UDP sockets, real codec."""

import socket
import threading

import pytest
from px4_vehicle import Px4Vehicle

from fleet.cli import main
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.runner import Simulation, SimVehicle
from mavlink_io.transports import Endpoint
from missions.errors import MissionInputError
from missions.export import write_missions
from missions.upload import Target, upload_missions
from missions.wpl import read_wpl

HOME = (47.3977419, 8.545594, 488.0)


def _sim(n=2, **options) -> Simulation:
    vehicles = [
        SimVehicle(
            CopterConfig(sysid=i + 1, home_lat_deg=HOME[0], home_lon_deg=HOME[1], home_alt_msl_m=HOME[2]), tcp_port=0
        )
        for i in range(n)
    ]
    return Simulation(vehicles, **options)


def _vehicle_args(sim, ids=("d1", "d2")):
    out = []
    for drone, runner in zip(ids, sim.runners):
        host, port = runner.tcp_address
        out += ["--vehicle", f"{drone}={'tcp'}:{host}:{port}"]
    return out


def _flown(outdir, drone):
    """The items our file says the vehicle must fly (after ArduPilot's home item 0)."""
    from missions.mission import Firmware

    return read_wpl(outdir / "missions" / f"{drone}.waypoints", firmware=Firmware.ARDUPILOT).to_wire()[1:]


def _stored(runner):
    return runner.copter.mission[1:]


def _same_items(a, b):
    return [(i.seq, i.command, i.x, i.y, round(i.z, 3)) for i in a] == [
        (i.seq, i.command, i.x, i.y, round(i.z, 3)) for i in b
    ]


@pytest.fixture
def outdir(plan, tmp_path):
    write_missions(plan, tmp_path)
    return tmp_path


def test_clean_upload_of_two_vehicles(outdir, capsys):
    with _sim() as sim:
        code = main(["upload", str(outdir), *_vehicle_args(sim), "--heartbeat-timeout", "5"])
        out = capsys.readouterr().out
        assert code == 0, out
        assert "d1: OK: 8 mission items and home uploaded and verified" in out and "d2: OK" in out
        assert "all 2 vehicles hold their missions" in out
        for drone, runner in zip(("d1", "d2"), sim.runners):
            assert _same_items(_stored(runner), _flown(outdir, drone))


@pytest.mark.parametrize(
    "loss, seed, option",
    [(0.2, 7, ["--retries", "12"]), (0.3, 3, ["--tries", "6"])],
    ids=["20_percent_loss_retried", "30_percent_loss_starts_lost_transfers_again"],
)
def test_upload_through_packet_loss(outdir, capsys, loss, seed, option):
    """At 30 % loss each way a vehicle often cancels after its own timeouts (1 two-drone upload
    in 3 failed so); each lost transfer is started again and the line says how many tries."""
    with _sim(loss=loss, seed=seed) as sim:
        code = main(["upload", str(outdir), *_vehicle_args(sim), "--heartbeat-timeout", "10", *option])
        out = capsys.readouterr().out
        assert code == 0, out
        for drone, runner in zip(("d1", "d2"), sim.runners):
            assert _same_items(_stored(runner), _flown(outdir, drone))


def test_a_vehicle_rejecting_the_mission_fails_and_is_cleared(outdir):
    with _sim() as sim:
        targets = [
            Target("d1", f"tcp:127.0.0.1:{sim.runners[0].tcp_address[1]}"),
            Target("d2", f"tcp:127.0.0.1:{sim.runners[1].tcp_address[1]}"),
        ]
        first = upload_missions(outdir, targets, heartbeat_timeout_s=5)
        assert all(r.ok for r in first)
        assert _stored(sim.runners[1])  # d2 now holds a mission
        done = threading.Event()
        sim.runners[1].inject(lambda copter, now: (copter.refuse_missions(), done.set()))
        assert done.wait(5)
        results = upload_missions(outdir, targets, heartbeat_timeout_s=5, no_space_retries=1, retry_wait_s=0.2)
    d1, d2 = results
    assert d1.ok and not d2.ok
    assert "refused the mission with NO_SPACE after 2 tries" in d2.detail
    assert "its mission was cleared" in d2.detail
    assert sim.runners[1].copter.mission[1:] == []  # no stale mission left behind


def test_a_vehicle_that_never_answers(outdir, capsys):
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen(1)
    try:
        with _sim(1) as sim:
            args = _vehicle_args(sim, ("d1",)) + ["--vehicle", f"d2=tcp:127.0.0.1:{silent.getsockname()[1]}"]
            code = main(["upload", str(outdir), *args, "--heartbeat-timeout", "1"])
    finally:
        silent.close()
    out = capsys.readouterr().out
    assert code == 1
    assert "d1: OK" in out
    assert "d2: FAILED: no heartbeat within 1 s" in out and "nothing uploaded" in out
    assert "upload FAILED for 1 of 2 vehicles (d2)" in out and "do not fly" in out


def test_nobody_listening(outdir, capsys):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with _sim(1) as sim:
        code = main(
            [
                "upload",
                str(outdir),
                *_vehicle_args(sim, ("d1",)),
                "--vehicle",
                f"d2=tcp:127.0.0.1:{port}",
                "--heartbeat-timeout",
                "3",
            ]
        )
    out = capsys.readouterr().out
    assert code == 1 and "d2: FAILED: cannot connect" in out


def test_shared_udp_link_with_sysids(outdir, capsys):
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    vehicles = [
        SimVehicle(
            CopterConfig(sysid=s, home_lat_deg=HOME[0], home_lon_deg=HOME[1]),
            tcp_port=None,
            udp_out=Endpoint("udpout", "127.0.0.1", port),
        )
        for s in (7, 3)
    ]
    with Simulation(vehicles) as sim:
        code = main(
            [
                "upload",
                str(outdir),
                "--connect",
                f"udpin:127.0.0.1:{port}",
                "--sysid",
                "d1=7,d2=3",
                "--heartbeat-timeout",
                "5",
            ]
        )
        out = capsys.readouterr().out
        assert code == 0, out
        assert "sysid 7" in out and "sysid 3" in out
        assert _same_items(_stored(sim.runners[0]), _flown(outdir, "d1"))
        assert _same_items(_stored(sim.runners[1]), _flown(outdir, "d2"))


def test_firmware_mismatch_uploads_nothing(plan, tmp_path):
    write_missions(plan, tmp_path, firmware="px4")
    with _sim() as sim:
        targets = [Target(d, f"tcp:127.0.0.1:{r.tcp_address[1]}") for d, r in zip(("d1", "d2"), sim.runners)]
        results = upload_missions(tmp_path, targets, heartbeat_timeout_s=5)
        assert not any(r.ok for r in results)
        assert "vehicle runs ardupilot but the missions were written for px4" in results[0].detail
        assert sim.runners[0].copter.mission == []


@pytest.mark.parametrize(
    "args, message",
    [
        (["--vehicle", "d1=tcp:127.0.0.1:5760"], "no vehicle for d2"),
        (["--vehicle", "d1=tcp:127.0.0.1:5760", "--vehicle", "d3=tcp:127.0.0.1:5770"], "drone 'd3' has no mission"),
        (["--vehicle", "d1=tcp:127.0.0.1:5760", "--vehicle", "d1=tcp:127.0.0.1:5770"], "given twice"),
        (["--vehicle", "d1"], "expected ID=VALUE"),
        (["--connect", "udpin:0.0.0.0:14550", "--sysid", "d1=1,d2=x"], "sysid must be 1..255"),
        (["--connect", "udpin:0.0.0.0:14550"], "--connect needs --sysid"),
        (["--sysid", "d1=1"], "--sysid needs --connect"),
        ([], "give --vehicle"),
        (["--vehicle", "d1=tcp:127.0.0.1:5760", "--vehicle", "d2=bogus:1"], "connection 'bogus:1'"),
    ],
)
def test_bad_arguments_send_nothing(outdir, capsys, args, message):
    assert main(["upload", str(outdir), *args]) == 2
    assert message in capsys.readouterr().err


def test_missing_or_inconsistent_files(outdir, tmp_path_factory, capsys):
    empty = tmp_path_factory.mktemp("empty")
    assert main(["upload", str(empty), "--vehicle", "d1=tcp:127.0.0.1:5760"]) == 2
    assert "mission_map.json: cannot read" in capsys.readouterr().err
    wpl = outdir / "missions" / "d2.waypoints"
    wpl.write_text("\n".join(wpl.read_text().splitlines()[:-1]) + "\n")  # drop the end item
    with pytest.raises(MissionInputError, match="mission_map.json says 9"):
        upload_missions(outdir, [Target("d1", "tcp:127.0.0.1:1"), Target("d2", "tcp:127.0.0.1:2")])


def test_px4_flavour_uploads_without_home(plan, tmp_path, capsys):
    write_missions(plan, tmp_path, firmware="px4")
    with Px4Vehicle(1) as v1, Px4Vehicle(2) as v2:
        code = main(
            [
                "upload",
                str(tmp_path),
                "--heartbeat-timeout",
                "5",
                "--vehicle",
                f"d1=tcp:127.0.0.1:{v1.transport.address[1]}",
                "--vehicle",
                f"d2=tcp:127.0.0.1:{v2.transport.address[1]}",
            ]
        )
        out = capsys.readouterr().out
        assert code == 0, out
        assert "d1: OK: 8 mission items uploaded and verified" in out
        from missions.mission import Firmware

        expected = read_wpl(tmp_path / "missions" / "d1.waypoints", firmware=Firmware.PX4).to_wire()
        stored = v1.server.items()
        assert stored == expected and stored[0].command == 22  # starts with NAV_TAKEOFF


def test_plan_file_edited_apart_from_the_waypoints_is_refused(outdir):
    import json

    path = outdir / "missions" / "d1.plan"
    doc = json.loads(path.read_text())
    doc["mission"]["items"][3]["params"][4] += 1e-5  # someone moved a waypoint in QGC
    path.write_text(json.dumps(doc))
    with pytest.raises(MissionInputError, match=r"d1\.plan: differs from d1\.waypoints"):
        upload_missions(outdir, [Target("d1", "tcp:127.0.0.1:1"), Target("d2", "tcp:127.0.0.1:2")])
    path.unlink()  # without a .plan the .waypoints rule
    with pytest.raises(MissionInputError, match="no vehicle for d2"):
        upload_missions(outdir, [Target("d1", "tcp:127.0.0.1:1")])


def test_waypoints_reordered_against_the_map_are_refused(outdir):
    path = outdir / "missions" / "d1.waypoints"
    lines = path.read_text().splitlines()
    # swap the hold (row 5) and the waypoint after it (row 6), renumbering INDEX
    a, b = lines[6].split("\t"), lines[7].split("\t")
    a[0], b[0] = b[0], a[0]
    lines[6], lines[7] = "\t".join(b), "\t".join(a)
    path.write_text("\n".join(lines) + "\n")
    (outdir / "missions" / "d1.plan").unlink()
    with pytest.raises(MissionInputError, match=r"item 6 is LoiterUnlimited, but mission_map.json d1.reach_seq\[2\]"):
        upload_missions(outdir, [Target("d1", "tcp:127.0.0.1:1"), Target("d2", "tcp:127.0.0.1:2")])
