import pytest

from mavlink_io.codec import Codec, mavlink
from mavlink_io.errors import SigningKeyError
from mavlink_io.signing import Signing, ground_signing, vehicle_signing

KEY = bytes(range(32))
OTHER_KEY = bytes(32)


def heartbeat():
    return mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3)


def arm():
    return mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)


def types(msgs):
    return [m.get_type() for m in msgs]


def test_round_trip_byte_by_byte_and_sequence_numbers():
    tx, rx = Codec(7, 1), Codec(255, 190)
    data = tx.encode(heartbeat()) + tx.encode(arm())
    got = []
    for i in range(len(data)):
        got += rx.decode(data[i : i + 1])
    assert types(got) == ["HEARTBEAT", "COMMAND_LONG"]
    assert [m.get_seq() for m in got] == [0, 1] and got[0].get_srcSystem() == 7


def test_garbage_is_dropped_not_raised():
    rx = Codec(255, 190)
    good = Codec(1, 1).encode(heartbeat())
    corrupted = bytearray(good)
    corrupted[12] ^= 0xFF
    assert rx.decode(b"\x00\x01garbage" + bytes(corrupted)) == []
    assert types(rx.decode(good)) == ["HEARTBEAT"] and rx.dropped > 0


def test_signing_vehicle_accepts_signed_refuses_unsigned_commands():
    vehicle = Codec(1, 1, signing=vehicle_signing(KEY))
    signed_gcs = Codec(255, 190, signing=ground_signing(KEY))
    plain_gcs = Codec(254, 190)
    wrong_gcs = Codec(253, 190, signing=ground_signing(OTHER_KEY))
    assert types(vehicle.decode(signed_gcs.encode(heartbeat()) + signed_gcs.encode(arm()))) == [
        "HEARTBEAT",
        "COMMAND_LONG",
    ]
    assert types(vehicle.decode(plain_gcs.encode(heartbeat()) + plain_gcs.encode(arm()))) == ["HEARTBEAT"]
    assert types(vehicle.decode(wrong_gcs.encode(arm()))) == []
    assert vehicle.rejected_unsigned == 2


def test_signed_messages_are_marked_and_ground_can_refuse_unsigned_telemetry():
    strict = Codec(255, 190, signing=ground_signing(KEY, require_signed_telemetry=True))
    lenient = Codec(255, 190, signing=ground_signing(KEY))
    signed_vehicle = Codec(1, 1, signing=vehicle_signing(KEY))
    plain_vehicle = Codec(2, 1)
    (m,) = strict.decode(signed_vehicle.encode(heartbeat()))
    assert m._signed
    assert strict.decode(plain_vehicle.encode(heartbeat())) == []
    (m,) = lenient.decode(plain_vehicle.encode(heartbeat()))
    assert not m._signed


def test_replayed_signed_packet_is_refused():
    vehicle = Codec(1, 1, signing=vehicle_signing(KEY))
    packet = Codec(255, 190, signing=ground_signing(KEY)).encode(arm())
    assert types(vehicle.decode(packet)) == ["COMMAND_LONG"]
    assert vehicle.decode(packet) == []


@pytest.mark.parametrize("text", ["", "00" * 31, "zz" * 32, "00" * 33])
def test_bad_keys_are_input_errors(text):
    with pytest.raises(SigningKeyError) as info:
        Signing.from_hex(text)
    assert info.value.exit_code == 2


def test_key_never_in_repr():
    s = Signing.from_hex(KEY.hex())
    assert KEY.hex() not in repr(s) and str(KEY) not in repr(s) and "key" not in repr(s)
