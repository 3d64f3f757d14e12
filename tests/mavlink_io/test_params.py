"""The parameter protocol: `ParamRead` and `ParamWrite` against `ParamServer`, in memory, lossy or not."""

import pytest
from mavlink_io_helpers import VEHICLE, from_ground, pair

from mavlink_io.codec import mavlink
from mavlink_io.enums import MavParamType
from mavlink_io.params import ParamRead, ParamServer, ParamWrite, decode_value, encode_value

TABLE = {"NAV_ACC_RAD": (0.3, MavParamType.REAL32), "COM_DL_LOSS_T": (10, MavParamType.INT32)}


@pytest.mark.parametrize("ptype", [t for t in MavParamType if t not in (7, 8, 9, 10)])
@pytest.mark.parametrize("value", [0, 1, 2, 100])
def test_integer_values_survive_both_encodings(ptype, value):
    for bytewise in (True, False):
        assert decode_value(encode_value(value, ptype, bytewise=bytewise), ptype, bytewise=bytewise) == value
    assert encode_value(2, MavParamType.INT32, bytewise=True) == pytest.approx(2.8e-45, rel=0.01)


@pytest.mark.parametrize("loss", [0.0, 0.3])
def test_read_over_a_lossy_link_names_what_never_came(loss):
    server = ParamServer(*VEHICLE, TABLE, bytewise=True)
    ground, vehicle, link = pair([server], loss=loss, seed=4)
    read = ground.add(ParamRead(VEHICLE, ["NAV_ACC_RAD", "COM_DL_LOSS_T", "NOPE"], bytewise=True, retries=6))
    assert link.run_until(lambda: read.done, until_s=30)
    assert read.values == {"NAV_ACC_RAD": pytest.approx(0.3), "COM_DL_LOSS_T": 10.0}
    assert read.missing == ("NOPE",)
    assert read.next_deadline() is None and read.poll(link.now) == []


def test_server_answers_by_index_list_and_set():
    server = ParamServer(*VEHICLE, TABLE, bytewise=True)
    server.handle(from_ground(mavlink.MAVLink_param_request_read_message(*VEHICLE, b"", 1)), 0.0)
    server.handle(from_ground(mavlink.MAVLink_param_request_list_message(*VEHICLE)), 0.0)
    value = encode_value(30, MavParamType.INT32, bytewise=True)
    server.handle(from_ground(mavlink.MAVLink_param_set_message(*VEHICLE, b"COM_DL_LOSS_T", value, 6)), 0.0)
    server.handle(from_ground(mavlink.MAVLink_param_set_message(*VEHICLE, b"UNKNOWN", 1.0, 9)), 0.0)
    server.handle(from_ground(mavlink.MAVLink_param_request_read_message(2, 1, b"NAV_ACC_RAD", -1)), 0.0)
    out = server.poll(0.0)
    assert [(m.param_id, m.param_index, m.param_count) for m in out] == [
        ("COM_DL_LOSS_T", 1, 2),
        ("NAV_ACC_RAD", 0, 2),
        ("COM_DL_LOSS_T", 1, 2),
        ("COM_DL_LOSS_T", 1, 2),
    ]
    assert server.get("COM_DL_LOSS_T") == 30 and server.get("UNKNOWN") is None


@pytest.mark.parametrize("loss", [0.0, 0.3])
def test_write_over_a_lossy_link_is_confirmed_by_its_echo(loss):
    server = ParamServer(*VEHICLE, TABLE, bytewise=True)
    ground, vehicle, link = pair([server], loss=loss, seed=4)
    wanted = {"COM_DL_LOSS_T": (3, MavParamType.INT32), "NOPE": (1, MavParamType.INT32)}
    write = ground.add(ParamWrite(VEHICLE, wanted, bytewise=True, retries=6))
    assert link.run_until(lambda: write.done, until_s=30)
    assert server.get("COM_DL_LOSS_T") == 3 and write.echoed == {"COM_DL_LOSS_T": 3.0}
    assert write.unconfirmed == ("NOPE",)
    assert write.next_deadline() is None and write.poll(link.now) == []
