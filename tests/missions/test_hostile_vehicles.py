"""Hostile vehicles against `upload_missions`: each ends in bounded time with one clear line,
and nothing half-written is left on the vehicle. Each vehicle is mavlink_io's own parts (a
PX4 heartbeat and the spec mission server, with one behaviour changed) on a real loopback
TCP socket, through the real codec."""

from __future__ import annotations

import math
import os
import time

import pytest
from px4_vehicle import Px4Vehicle

from mavlink_io.codec import mavlink
from mavlink_io.enums import MavMissionResult
from mavlink_io.mission import MissionServer, MissionTimeouts, ServerQuirks, item_from_msg, item_to_float_msg
from missions.export import write_missions
from missions.upload import Target, upload_missions

FAST = MissionTimeouts(default_s=0.3, item_s=0.15, retries=2)  # every wait short: the tests end soon
BOUND_S = 20.0  # three tries of each transfer with FAST timeouts, the clear and the heartbeat, with room


class NanReadback(MissionServer):
    """Answers downloads with legacy MISSION_ITEMs whose latitude, longitude and altitude are NaN."""

    def _reply(self, msg):
        if msg._type == "MISSION_ITEM_INT":
            legacy = item_to_float_msg(item_from_msg(msg), (msg.target_system, msg.target_component))
            legacy.x = legacy.y = legacy.z = math.nan
            msg = legacy
        super()._reply(msg)


class OtherMission(MissionServer):
    """Reads back a mission moved 1 m east of the one it was sent."""

    def readback(self, mission_type=0):
        from dataclasses import replace

        return [replace(it, y=it.y + 130) for it in super().readback(mission_type)]


class Nacks(MissionServer):
    """Refuses every upload with MAV_MISSION_ERROR."""

    def handle(self, msg, now):
        if msg._type == "MISSION_COUNT":
            return self._ack((msg._header.srcSystem, msg._header.srcComponent), MavMissionResult.ERROR, 0)
        return super().handle(msg, now)


class Stalls(MissionServer):
    """Asks for the first two items, then never for another (a transfer that hangs)."""

    def _request(self, rx, seq, now):
        if seq < 2:
            super()._request(rx, seq, now)
        else:
            rx.deadline = math.inf


class CancelsFirst(MissionServer):
    """Cancels its first upload halfway (its own timeout under loss), then behaves."""

    cancelled = False

    def _request(self, rx, seq, now):
        if seq == 3 and not self.cancelled:
            self.cancelled = True
            self._rx = None
            self._ack(rx.partner, MavMissionResult.OPERATION_CANCELLED, rx.mission_type)
            return
        super()._request(rx, seq, now)


class BeyondCount(MissionServer):
    """Asks for items past the count it was told."""

    def _request(self, rx, seq, now):
        cls = mavlink.MAVLink_mission_request_int_message
        self._reply(cls(rx.partner[0], rx.partner[1], rx.count + 5 + seq, rx.mission_type))
        rx.deadline = now + self.timeouts.item_s


class Silent(MissionServer):
    """Heartbeats, and not a word about missions."""

    def handle(self, msg, now):
        return None


class Vehicle(Px4Vehicle):
    """A PX4-flavoured vehicle on loopback TCP, served from a thread; `flood_hz` telemetry
    messages a second besides, `garbage` random bytes written between frames."""

    step_s = 0.005

    def __init__(self, server_class=MissionServer, *, flood_hz: float = 0.0, garbage: bool = False):
        super().__init__(1, server_class(1, 1, quirks=ServerQuirks.none(), timeouts=FAST))
        if garbage:
            send = self.transport.send

            def noisy(data: bytes) -> None:  # no MAVLink start byte in the noise: it must be skipped
                send(os.urandom(11).replace(b"\xfd", b"\x00").replace(b"\xfe", b"\x01") + data)

            self.transport.send = noisy  # type: ignore[method-assign]
        self.flood_hz = flood_hz
        self.flooded = 0
        self._t0: float | None = None

    def tick(self) -> None:
        self._t0 = time.monotonic() if self._t0 is None else self._t0
        due = int((time.monotonic() - self._t0) * self.flood_hz) - self.flooded
        burst = [
            mavlink.MAVLink_attitude_message(self.flooded + k, 0.1, 0.2, 0.3, 0, 0, 0) for k in range(min(due, 2000))
        ]
        self.link.send(burst, time.monotonic())
        self.flooded += len(burst)


@pytest.fixture
def outdir(make_plan, tmp_path):
    plan = make_plan()
    write_missions(plan, tmp_path, firmware="px4")
    return tmp_path


def _upload(outdir, vehicle, timeouts=FAST, bound_s=BOUND_S):
    t0 = time.monotonic()
    (result,) = upload_missions(outdir, [Target("d1", vehicle.connection)], heartbeat_timeout_s=3, timeouts=timeouts)
    elapsed = time.monotonic() - t0
    assert elapsed < bound_s
    assert "\n" not in result.detail
    return result


@pytest.fixture(autouse=True)
def one_drone(monkeypatch):
    """The plan has two drones; these tests talk to d1 only (check_targets wants both)."""
    from missions import upload

    monkeypatch.setattr(upload, "check_targets", lambda mission_map, targets: None)


@pytest.mark.parametrize(
    ("server", "expected"),
    [
        (NanReadback, "read-back differs: item 0 (NAV_TAKEOFF): position none (NaN or out of range)"),
        (OtherMission, "read-back differs: item 0 (NAV_TAKEOFF): position"),
        (Nacks, "vehicle refused the mission with ERROR"),
        (Stalls, "upload failed after 3 tries"),
        (BeyondCount, "upload failed after 3 tries"),
    ],
    ids=["nan-readback", "other-mission", "nacks", "stalls", "beyond-count"],
)
def test_hostile_vehicle_fails_cleanly_and_is_cleared(outdir, server, expected):
    with Vehicle(server) as v:
        result = _upload(outdir, v)
        stored = v.server.items()
    assert not result.ok
    assert expected in result.detail, result.detail
    assert "its mission was cleared" in result.detail
    assert stored == []  # nothing half-written left on the vehicle


def test_silent_vehicle(outdir):
    with Vehicle(Silent) as v:
        result = _upload(outdir, v)
    assert not result.ok and result.detail.startswith("upload failed: mission upload: no MISSION_REQUEST")
    assert "the vehicle stopped answering, so nothing was cleared: it may hold a partial mission" in result.detail


def test_a_cancelled_transfer_is_started_again(outdir):
    with Vehicle(CancelsFirst) as v:
        result = _upload(outdir, v)
        stored = v.server.items()
    assert result.ok, result.detail
    assert result.detail.endswith("; upload took 2 tries")
    assert len(stored) == 8


@pytest.mark.parametrize(("flood_hz", "garbage"), [(10_000, False), (0, True)], ids=["flood", "garbage"])
def test_noise_leaves_the_transfer_working(outdir, flood_hz, garbage):
    with Vehicle(flood_hz=flood_hz, garbage=garbage) as v:
        # the spec's timeouts: a flooded link (and a loaded CI machine) answers slower than FAST allows
        result = _upload(outdir, v, MissionTimeouts(), 60.0)
        stored = v.server.items()
        flooded = v.flooded
    assert result.ok, result.detail
    assert len(stored) == 8
    if flood_hz:
        assert flooded > 5_000  # the flood really ran (at least half a second of it)
