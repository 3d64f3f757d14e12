"""Interoperability with MAVSDK (C++ MAVLink implementation, `mavsdk` on PyPI): MAVSDK as a
ground station against our mock autopilot, and our ground station against MAVSDK as autopilot."""

import dataclasses
import socket
import time

import pytest

mavsdk = pytest.importorskip("mavsdk")
from mavlink_io_helpers import waypoints  # noqa: E402
from mavsdk import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.plugins.mission_raw import MissionItem as RawItem  # noqa: E402
from mavsdk.plugins.mission_raw import MissionRaw  # noqa: E402
from mavsdk.plugins.mission_raw_server import MissionRawServer  # noqa: E402
from mavsdk.plugins.telemetry import Telemetry  # noqa: E402
from mavsdk.plugins.telemetry_server import Heading, Position, TelemetryServer, VelocityNed  # noqa: E402

from mavlink_io.client import GroundSession  # noqa: E402
from mavlink_io.mock.copter import CopterConfig  # noqa: E402
from mavlink_io.mock.runner import Simulation, SimVehicle  # noqa: E402


def free_tcp_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def raw(item):
    return RawItem(*dataclasses.astuple(item))  # MissionItem's fields are MAVSDK RawItem's, in order


def wait(predicate, timeout_s=5.0):
    end = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < end:
        time.sleep(0.05)
    return predicate()


def test_mavsdk_ground_station_flies_our_mock_autopilot():
    cfg = CopterConfig(sysid=1, position_ready_after_s=0.5)  # ArduCopter realism on
    with Simulation([SimVehicle(cfg, 0)]) as sim:
        started = time.monotonic()
        gcs = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            gcs.add_any_connection(f"tcpout://127.0.0.1:{sim.runners[0].tcp_address[1]}")
            system = gcs.first_autopilot(5.0)
            assert system is not None and system.get_system_id() == 1
            telemetry = Telemetry(system)
            # like ArduCopter, the mock streams nothing until a ground station asks for it
            telemetry.set_rate_position(4.0)
            telemetry.set_rate_battery(1.0)
            assert wait(lambda: telemetry.position().latitude_deg == pytest.approx(cfg.home_lat_deg, abs=1e-6))
            assert telemetry.position().absolute_altitude_m == pytest.approx(cfg.home_alt_msl_m, abs=0.01)
            assert wait(lambda: telemetry.battery().remaining_percent == pytest.approx(100.0))
            assert not telemetry.armed()
            time.sleep(max(0.0, 1.2 - (time.monotonic() - started)))  # NO_SPACE in the first second
            items = waypoints(12)
            items[0] = dataclasses.replace(items[0], current=1)  # MAVSDK wants exactly one current item
            MissionRaw(system).upload_mission([raw(i) for i in items])
            assert sim.runners[0].copter.mission == items
            back = MissionRaw(system).download_mission()
            assert len(back) == 12
            assert (back[0].x, back[0].y) == (round(cfg.home_lat_deg * 1e7), round(cfg.home_lon_deg * 1e7))
            assert [(b.x, b.y, b.command, b.param2) for b in back[1:]] == [
                (i.x, i.y, i.command, 0.0) for i in items[1:]
            ]
        finally:
            gcs.destroy()


def test_our_ground_station_against_mavsdk_autopilot():
    port = free_tcp_port()
    autopilot = Mavsdk(Configuration.create_manual(1, 1, True))
    try:
        autopilot.add_any_connection(f"tcpin://127.0.0.1:{port}")
        component = autopilot.server_component(0)
        incoming = []
        server = MissionRawServer(component)
        server.subscribe_incoming_mission(lambda result, plan, _ud: incoming.append(len(plan.mission_items)))
        telemetry = TelemetryServer(component)
        with GroundSession(f"tcp:127.0.0.1:{port}") as gcs:
            gcs.wait_heartbeat(1, 5)
            for _ in range(5):
                telemetry.publish_position(
                    Position(47.397742, 8.545594, 488.0, 12.5), VelocityNed(1.0, 0.0, 0.0), Heading(90.0)
                )
                gcs.pump(0.1)
            state = gcs.state(1)
            assert (state.lat_deg, state.lon_deg, state.alt_rel_m) == pytest.approx((47.397742, 8.545594, 12.5))
            items = waypoints(30)
            gcs.upload_mission(1, items)
            gcs.pump(0.2)
            assert incoming == [30]
            assert gcs.download_mission(1) == items
    finally:
        autopilot.destroy()
