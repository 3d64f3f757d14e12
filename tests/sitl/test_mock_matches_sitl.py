"""The mock against real ArduCopter SITL: one probe, written with pymavlink alone (none of our
ground code), run against both at speed-up 5 from boot, must see the same firmware behaviour:

- a port streams no telemetry until a ground station asks, then what it asked for;
- arming right after boot is refused (FAILED) with "Arm: Need Position Estimate", and accepted
  once the estimator has a position (SITL: about 41 s of its time);
- in the air with no RC, BRAKE holds its altitude and LOITER comes down."""

from __future__ import annotations

import socket
import time
from collections import Counter, deque
from collections.abc import Iterator

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.runner import SimVehicle, VehicleRunner

SPEEDUP = 5.0
GUIDED, LOITER, BRAKE = 4, 5, 17  # ArduCopter custom modes
# what SITL streams once asked (and SYS_STATUS, which it also sends once on connecting)
_STREAMS = {"GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD", "GPS_RAW_INT", "BATTERY_STATUS", "EKF_STATUS_REPORT"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Probe:
    """A ground station of a few lines over TCP: pymavlink's codec, sysid 255."""

    def __init__(self, port: int, timeout_s: float = 10.0):
        end = time.monotonic() + timeout_s
        while True:
            try:
                self.sock = socket.create_connection(("127.0.0.1", port), timeout=1.0)
                break
            except ConnectionRefusedError:
                if time.monotonic() > end:
                    raise
                time.sleep(0.1)
        self.sock.settimeout(0.05)
        self.mav = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self.mav.robust_parsing = True
        self.target = 1
        self._beat = 0.0
        self._pending: deque = deque()

    def send(self, msg) -> None:
        self.sock.sendall(msg.pack(self.mav))

    def read(self, seconds: float) -> Iterator:
        """Messages for `seconds` of wall time, with a ground heartbeat every second."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if time.monotonic() - self._beat > 1.0:
                self._beat = time.monotonic()
                self.send(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
            if not self._pending:
                try:
                    data = self.sock.recv(4096)
                except TimeoutError:
                    continue
                self._pending.extend(m for m in self.mav.parse_buffer(data) or [] if m.get_type() != "BAD_DATA")
            while self._pending and time.monotonic() < end:
                yield self._pending.popleft()  # the rest stays for the next read

    def command(self, command: int, *params: float, wait_s: float = 5.0):
        p = list(params) + [0.0] * (7 - len(params))
        self.send(mav.MAVLink_command_long_message(self.target, 1, command, 0, *p))
        texts = []
        for msg in self.read(wait_s):
            if msg.get_type() == "STATUSTEXT":
                texts.append(msg.text)
            if msg.get_type() == "COMMAND_ACK" and msg.command == command:
                return msg.result, texts
        return None, texts

    def mode(self, custom_mode: int) -> int | None:
        return self.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode)[0]

    def altitude_m(self, seconds: float = 2.0) -> float:
        """The last relative altitude heard in `seconds` (GLOBAL_POSITION_INT, streamed on request)."""
        alt = None
        for msg in self.read(seconds):
            if msg.get_type() == "GLOBAL_POSITION_INT":
                alt = msg.relative_alt / 1000.0
        assert alt is not None, "no GLOBAL_POSITION_INT"
        return alt

    def ask(self, msg_id: int, hz: float) -> None:
        self.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz, wait_s=2.0)


@pytest.fixture(params=["mock", "sitl"])
def copter(request, tmp_path):
    """(main port, SERIAL1 port) of one copter booting now, at speed-up 5."""
    if request.param == "mock":
        main, serial1 = _free_port(), _free_port()
        vehicle = SimVehicle(CopterConfig(), main, extra_ports=(serial1,))  # SITL's warm-up by default
        runner = VehicleRunner(vehicle, speedup=SPEEDUP).start()
        yield main, serial1
        runner.stop()
    else:
        launch = request.getfixturevalue("sitl")
        fleet = launch(["p1"])
        main = int(fleet.targets[0].connection.rsplit(":", 1)[1])
        yield main, main + 2


def test_the_mock_behaves_as_arducopter_sitl(copter):
    main_port, serial1_port = copter
    ground = Probe(main_port)
    watcher = Probe(serial1_port)

    # 1. nothing streamed unasked, on either port (SITL says a few things once: SYS_STATUS on
    # connecting, HOME_POSITION and GPS_GLOBAL_ORIGIN when the origin is set); then what was
    # asked, on the port that asked
    heard = Counter(m.get_type() for m in watcher.read(3.0)) + Counter(m.get_type() for m in ground.read(1.0))
    assert heard["HEARTBEAT"] >= 4 and heard["SYS_STATUS"] <= 2 and not _STREAMS & set(heard), heard
    ground.ask(mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0)
    assert "GLOBAL_POSITION_INT" in {m.get_type() for m in ground.read(2.0)}

    # 2. arming before the estimator has a position: refused, in the firmware's words
    assert ground.mode(GUIDED) == mav.MAV_RESULT_ACCEPTED
    result, texts = ground.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert result == mav.MAV_RESULT_FAILED
    texts += [m.text for m in ground.read(1.0) if m.get_type() == "STATUSTEXT"]
    assert any("Need Position Estimate" in t for t in texts), texts
    t0 = time.monotonic()
    while ground.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0] != mav.MAV_RESULT_ACCEPTED:
        assert time.monotonic() - t0 < 40.0, "never ready to arm"
        time.sleep(1.0)
    ready_s = (time.monotonic() - t0) * SPEEDUP  # after the first refusal, in the copter's time
    assert ready_s < 60.0

    # 3. take off to 3 m; BRAKE holds there, LOITER without RC comes down
    assert ground.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0)[0] == mav.MAV_RESULT_ACCEPTED
    t0 = time.monotonic()
    while ground.altitude_m(0.5) < 2.7:
        assert time.monotonic() - t0 < 20.0, "never reached 3 m"
    assert ground.mode(BRAKE) == mav.MAV_RESULT_ACCEPTED
    held = ground.altitude_m(1.0)
    assert abs(ground.altitude_m(2.0) - held) < 0.3  # 10 s of its time
    assert ground.mode(LOITER) == mav.MAV_RESULT_ACCEPTED
    assert ground.altitude_m(2.0) < held - 0.5
