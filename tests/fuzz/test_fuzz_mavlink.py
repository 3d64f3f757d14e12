"""MAVLink fuzzing, both sides: random bytes, truncated and corrupted frames, and valid frames
with hostile field values (NaN, inf, seq and count up to 65535, unknown commands and mission
types) go into the codec, every ground-side machine and the vehicle side (mission server,
mock copter). No exception may escape, and each ground operation still ends (DONE or
FAILED) within its bounded time once the vehicle falls silent: no machine wedges."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from mavlink_io.codec import Codec, mavlink
from mavlink_io.command import CommandSender
from mavlink_io.mission import MissionClear, MissionDownload, MissionServer, MissionTimeouts, MissionUpload, SetCurrent
from mavlink_io.mission_item import MavCmd, MissionItem
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.telemetry import Tracker

VEHICLE, GROUND = (1, 1), (255, 190)
TIMEOUTS = MissionTimeouts(default_s=1.0, item_s=0.2, retries=3)
WEDGE_S = (TIMEOUTS.retries + 1) * 2 * (TIMEOUTS.default_s + TIMEOUTS.item_s) + 10.0  # far past any machine's end

floats = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e38, -1e38, 3.4e38]),
    st.floats(allow_nan=True, allow_infinity=True, width=32),
)
u16 = st.one_of(st.sampled_from([0, 1, 2, 3, 65534, 65535]), st.integers(0, 65535))
u8 = st.integers(0, 255)
i32 = st.one_of(st.sampled_from([0, 2**31 - 1, -(2**31)]), st.integers(-(2**31), 2**31 - 1))
commands = st.one_of(st.sampled_from([int(c) for c in MavCmd]), u16)
targets = st.sampled_from([VEHICLE, GROUND, (0, 0), (2, 1), (1, 0)])
mission_types = st.one_of(st.sampled_from([0, 1, 2, 255]), u8)


@st.composite
def messages(draw):
    t = draw(targets)
    kind = draw(st.sampled_from(range(12)))
    mt = draw(mission_types)
    if kind == 0:
        return mavlink.MAVLink_mission_count_message(*t, draw(u16), mt)
    if kind == 1:
        return mavlink.MAVLink_mission_request_int_message(*t, draw(u16), mt)
    if kind == 2:
        return mavlink.MAVLink_mission_request_message(*t, draw(u16), mt)
    if kind == 3:
        return mavlink.MAVLink_mission_ack_message(*t, draw(u8), mt)
    if kind == 4:
        return mavlink.MAVLink_mission_item_int_message(
            *t, draw(u16), draw(u8), draw(commands), draw(u8), draw(u8), *[draw(floats) for _ in range(4)],
            draw(i32), draw(i32), draw(floats), mt,
        )  # fmt: skip
    if kind == 5:
        return mavlink.MAVLink_mission_item_message(
            *t, draw(u16), draw(u8), draw(commands), draw(u8), draw(u8), *[draw(floats) for _ in range(7)], mt
        )
    if kind == 6:
        return mavlink.MAVLink_command_long_message(*t, draw(commands), draw(u8), *[draw(floats) for _ in range(7)])
    if kind == 7:
        return mavlink.MAVLink_command_ack_message(draw(commands), draw(u8), draw(u8), draw(i32), *t)
    if kind == 8:
        return mavlink.MAVLink_heartbeat_message(draw(u8), draw(u8), draw(u8), draw(i32) & 0xFFFFFFFF, draw(u8), 3)
    if kind == 9:
        return mavlink.MAVLink_mission_current_message(draw(u16))
    if kind == 10:
        return mavlink.MAVLink_global_position_int_message(
            draw(i32) & 0xFFFFFFFF, draw(i32), draw(i32), draw(i32), draw(i32), 0, 0, 0, draw(u16)
        )
    return mavlink.MAVLink_mission_clear_all_message(*t, mt)


def _items(n: int) -> list[MissionItem]:
    return [MissionItem.at(i, MavCmd.NAV_WAYPOINT, 47.0 + i * 1e-5, 8.0, 10.0) for i in range(n)]


def _ground_machines():
    return [
        MissionUpload(VEHICLE, _items(4), timeouts=TIMEOUTS, own_sysid=255),
        MissionDownload(VEHICLE, timeouts=TIMEOUTS, own_sysid=255),
        MissionDownload(VEHICLE, timeouts=TIMEOUTS, legacy_requests=True, own_sysid=255),
        MissionClear(VEHICLE, timeouts=TIMEOUTS, own_sysid=255),
        SetCurrent(VEHICLE, 2, TIMEOUTS, own_sysid=255),
        CommandSender(VEHICLE, 400, (1,), timeout_s=1.0, retries=3, own_sysid=255),
    ]


def _wire(codec: Codec, msg) -> object:
    """The message as the other side decodes it (its fields packed and unpacked for real)."""
    (back,) = Codec(9, 9).decode(codec.encode(msg))
    return back


@given(st.lists(st.tuples(messages(), st.floats(0, 0.7), st.booleans()), max_size=60))
def test_machines_take_any_valid_frame_and_never_wedge(script):
    vehicle_codec, ground_codec = Codec(*VEHICLE), Codec(*GROUND)
    ground = _ground_machines()
    vehicle = [MissionServer(1, 1, timeouts=TIMEOUTS), MockCopter(CopterConfig(), 0.0)]
    tracker = Tracker()
    now = 0.0
    for m in ground + vehicle:
        m.poll(now)
    for msg, dt, from_vehicle in script:
        now += dt
        wire = _wire(vehicle_codec if from_vehicle else ground_codec, msg)
        for m in ground + vehicle:
            m.handle(wire, now)
            assert isinstance(m.poll(now), list)
        tracker.handle(wire, now, "link")
    end = now + WEDGE_S
    while now < end and not all(m.done for m in ground):
        deadlines = [d for m in ground if (d := m.next_deadline()) is not None]
        now = max(now, min(deadlines, default=end))
        for m in ground:
            m.poll(now)
    assert all(m.done for m in ground), [type(m).__name__ for m in ground if not m.done]


@given(st.lists(messages(), min_size=1, max_size=30), st.data())
def test_codec_takes_cut_and_corrupted_streams(msgs, data):
    stream = bytearray(b"".join(Codec(*VEHICLE).encode(m) for m in msgs))
    for _ in range(data.draw(st.integers(0, 8))):
        if stream:
            stream[data.draw(st.integers(0, len(stream) - 1))] = data.draw(u8)
    cut = data.draw(st.integers(0, len(stream)))
    rx = Codec(*GROUND)
    decoded = rx.decode(bytes(stream[:cut])) + rx.decode(bytes(stream[cut:]))
    assert len(decoded) <= len(msgs) + 2
    vehicle = [MissionServer(1, 1), MockCopter(CopterConfig(), 0.0)]
    for i, msg in enumerate(decoded):
        for m in vehicle + _ground_machines():
            m.handle(msg, float(i))
            m.poll(float(i))


@given(st.binary(max_size=2048))
def test_codec_takes_random_bytes(noise):
    rx = Codec(*GROUND)
    for msg in rx.decode(noise):
        MissionServer(1, 1).handle(msg, 0.0)
    clean = Codec(*VEHICLE).encode(mavlink.MAVLink_mission_count_message(255, 190, 3, 0))
    assert [m.get_type() for m in Codec(*GROUND).decode(noise.replace(b"\xfd", b"").replace(b"\xfe", b"") + clean)] == [
        "MISSION_COUNT"
    ]


def test_mock_copter_refuses_commands_with_nan_or_inf_where_a_number_goes():
    """Found by this fuzzer: REQUEST_MESSAGE and SET_MESSAGE_INTERVAL with NaN or inf raised
    out of the mock (int() of the parameter); now they are answered."""
    copter = MockCopter(CopterConfig(), 0.0)
    ground = Codec(*GROUND)
    for command, params in [
        (512, (math.nan,)),
        (512, (math.inf,)),
        (511, (math.inf, 1e6)),
        (511, (33, math.nan)),
        (176, (1, math.nan)),
        (224, (math.inf,)),
        (300, (math.nan,)),
    ]:
        msg = mavlink.MAVLink_command_long_message(1, 1, command, 0, *params, *[0.0] * (7 - len(params)))
        copter.handle(_wire(ground, msg), 1.0)
        acks = [m for m in copter.poll(1.0) if m.get_type() == "COMMAND_ACK" and m.command == command]
        assert acks and acks[-1].result != 0, (command, params)  # not ACCEPTED
