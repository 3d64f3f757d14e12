import pytest
from mavlink_io_helpers import VEHICLE, from_ground, from_vehicle, mavlink, pair

from mavlink_io.command import CommandSender, CommandServer
from mavlink_io.enums import MavResult
from mavlink_io.errors import CommandRejected, CommandTimeout
from mavlink_io.mission_item import MavCmd


def ack(command, result, progress=0, target=(255, 190), sysid=1):
    return from_vehicle(mavlink.MAVLink_command_ack_message(command, result, progress, 0, *target), sysid)


def test_sender_retries_with_increasing_confirmation_then_times_out():
    s = CommandSender(VEHICLE, MavCmd.COMPONENT_ARM_DISARM, (1,), timeout_s=1.0, retries=3)
    sent = s.poll(0.0) + s.poll(0.5) + s.poll(1.0) + s.poll(2.0) + s.poll(3.0)
    assert [m.confirmation for m in sent] == [0, 1, 2, 3]
    assert all(m.param1 == 1 and m.target_system == 1 for m in sent)
    assert s.poll(4.0) == [] and isinstance(s.error, CommandTimeout) and s.done


def test_sender_in_progress_waits_without_resending():
    s = CommandSender(VEHICLE, MavCmd.NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 10), timeout_s=1.0, in_progress_timeout_s=5.0)
    s.poll(0.0)
    s.handle(ack(MavCmd.NAV_TAKEOFF, MavResult.IN_PROGRESS, 40), 0.5)
    assert s.progress == 40 and s.poll(1.2) == [] and s.next_deadline() == 5.5
    s.handle(ack(MavCmd.NAV_TAKEOFF, MavResult.ACCEPTED), 3.0)
    assert s.done and s.error is None and s.result.result == MavResult.ACCEPTED


@pytest.mark.parametrize(
    "result", [MavResult.DENIED, MavResult.UNSUPPORTED, MavResult.FAILED, MavResult.TEMPORARILY_REJECTED]
)
def test_sender_rejection_carries_result(result):
    s = CommandSender(VEHICLE, MavCmd.DO_SET_MODE, (1, 4))
    s.poll(0.0)
    s.handle(ack(MavCmd.DO_SET_MODE, result), 0.1)
    assert isinstance(s.error, CommandRejected) and s.error.result == result


def test_sender_ignores_other_commands_vehicles_and_ground_stations():
    s = CommandSender(VEHICLE, MavCmd.DO_SET_MODE, (1, 4), own_sysid=255)
    s.poll(0.0)
    s.handle(ack(MavCmd.COMPONENT_ARM_DISARM, MavResult.ACCEPTED), 0.1)
    s.handle(ack(MavCmd.DO_SET_MODE, MavResult.ACCEPTED, sysid=2), 0.1)
    s.handle(ack(MavCmd.DO_SET_MODE, MavResult.ACCEPTED, target=(254, 190)), 0.1)
    assert not s.done


def test_command_int_form():
    s = CommandSender(VEHICLE, 192, (0, 0, 0, 0, 473977420, 85455940, 20), use_int=True)
    (m,) = s.poll(0.0)
    assert m.get_type() == "COMMAND_INT" and m.x == 473977420 and m.z == 20


def test_server_answers_retransmission_without_rerunning():
    calls = []
    srv = CommandServer(1, 1, lambda cmd, now: calls.append(cmd) or MavResult.ACCEPTED)

    def long(conf):
        return from_ground(mavlink.MAVLink_command_long_message(1, 1, 400, conf, 1, 0, 0, 0, 0, 0, 0))

    srv.handle(long(0), 0.0)
    srv.handle(long(1), 1.5)
    srv.handle(from_ground(mavlink.MAVLink_command_long_message(2, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)), 2.0)
    acks = srv.poll(2.0)
    assert len(calls) == 1 and calls[0].source == (255, 190) and calls[0].params[0] == 1
    assert [(a.command, a.result, a.target_system) for a in acks] == [(400, 0, 255)] * 2


def test_sender_against_server_under_loss():
    srv = CommandServer(1, 1, lambda cmd, now: MavResult.ACCEPTED if cmd.params[0] == 1 else MavResult.DENIED)
    ground, _, link = pair([srv], loss=0.3, seed=5)
    ok = ground.add(CommandSender(VEHICLE, 400, (1,), retries=10))
    assert link.run_until(lambda: ok.done, until_s=60) and ok.error is None
    bad = ground.add(CommandSender(VEHICLE, 400, (0,), retries=10))
    assert link.run_until(lambda: bad.done, until_s=60) and bad.error.result == MavResult.DENIED
