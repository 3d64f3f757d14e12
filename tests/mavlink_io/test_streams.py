"""`StreamRequester`: every autopilot heard is asked for the telemetry we read, again when it
stops coming (a reboot forgets), with REQUEST_DATA_STREAM for firmware that refuses
SET_MESSAGE_INTERVAL; against the mock (which, like ArduCopter, streams nothing unasked)."""

from __future__ import annotations

from mavlink_io_helpers import from_vehicle, mavlink, pair

from mavlink_io.enums import MavAutopilot, MavResult, MavType
from mavlink_io.mission_item import MavCmd
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.streams import DEFAULT_RATES_HZ, GLOBAL_POSITION_INT, MISSION_CURRENT, SYS_STATUS, StreamRequester
from mavlink_io.telemetry import Tracker

HB = mavlink.MAVLink_heartbeat_message(MavType.QUADROTOR, MavAutopilot.ARDUPILOTMEGA, 81, 0, 3, 3)


def _asked(out):
    return sorted(int(m.param1) for m in out if m.get_type() == "COMMAND_LONG" and m.command == 511)


def test_a_new_vehicle_is_asked_for_each_message_once_then_again_only_when_it_stops():
    req = StreamRequester({SYS_STATUS: 1.0, GLOBAL_POSITION_INT: 4.0})
    assert req.poll(0.0) == [] and req.next_deadline() is None  # nobody heard yet
    req.handle(from_vehicle(HB), 0.0)
    out = req.poll(0.0)
    assert _asked(out) == [SYS_STATUS, GLOBAL_POSITION_INT]
    assert out[0].target_system == 1 and out[0].param2 == 1e6  # 1 Hz: an interval of 1 s in microseconds
    position = mavlink.MAVLink_global_position_int_message(0, 1, 1, 0, 0, 0, 0, 0, 0)
    status = mavlink.MAVLink_sys_status_message(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    for t in (0.5, 1.0, 1.5, 2.0, 2.5):
        req.handle(from_vehicle(HB), t)
        req.handle(from_vehicle(position), t)
        req.handle(from_vehicle(status), t)
        assert req.poll(t) == []  # it comes: nothing to ask
    req.handle(from_vehicle(HB), 5.2)  # positions stopped (a reboot), the heartbeat goes on
    req.handle(from_vehicle(status), 5.2)
    assert _asked(req.poll(5.2)) == [GLOBAL_POSITION_INT]


def test_a_silent_vehicle_is_not_asked_and_a_message_it_lacks_is_asked_ever_less_often():
    req = StreamRequester({GLOBAL_POSITION_INT: 4.0})
    asks = []
    t = 0.0
    while t < 80.0:
        req.handle(from_vehicle(HB), t)
        asks += [(t, m.get_type()) for m in req.poll(t)]
        t = round(t + 0.1, 1)
    times = [a for a, _ in asks]
    assert [b - a for a, b in zip(times, times[1:])] == [2.0, 4.0, 8.0, 16.0, 32.0]  # backing off
    # never answered: after 3 tries, asked the older way
    assert [k for _, k in asks] == ["COMMAND_LONG"] * 3 + ["REQUEST_DATA_STREAM"] * 3
    assert req.poll(200.0) == []  # no heartbeat for long: not asked


def test_firmware_refusing_set_message_interval_is_asked_with_request_data_stream():
    req = StreamRequester({SYS_STATUS: 1.0, GLOBAL_POSITION_INT: 4.0})
    req.handle(from_vehicle(HB), 0.0)
    req.poll(0.0)
    refused = mavlink.MAVLink_command_ack_message(MavCmd.SET_MESSAGE_INTERVAL, MavResult.UNSUPPORTED, 0, 0, 255, 190)
    req.handle(from_vehicle(refused), 0.1)
    req.handle(from_vehicle(HB), 2.1)
    out = req.poll(2.1)
    streams = sorted((m.req_stream_id, m.req_message_rate, m.start_stop) for m in out)
    assert streams == [(2, 1, 1), (6, 4, 1)]  # EXTENDED_STATUS (SYS_STATUS), POSITION


def test_against_the_mock_the_tracker_gets_position_battery_and_mission_item():
    copter = MockCopter(CopterConfig(position_ready_after_s=2.0), 0.0)
    tracker = Tracker()
    ground, _, link = pair([copter])
    ground.add(tracker)
    link.run_for(3.0)
    state = tracker.state(1)
    assert state.lat_deg is None and state.battery_remaining_pct is None  # nothing unasked
    ground.add(StreamRequester())
    link.run_for(3.0)
    state = tracker.state(1)
    assert state.lat_deg is not None and state.battery_remaining_pct == 100 and state.mission_seq == 0
    assert set(DEFAULT_RATES_HZ) >= {SYS_STATUS, GLOBAL_POSITION_INT, MISSION_CURRENT}
