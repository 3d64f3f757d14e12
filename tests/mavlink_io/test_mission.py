import pytest
from mavlink_io_helpers import GCS, VEHICLE, from_ground, from_vehicle, mavlink, pair, waypoints

from mavlink_io.enums import MavMissionResult, MavResult
from mavlink_io.errors import MissionAckError, MissionTimeout, MissionTransferError
from mavlink_io.mission import (
    MissionClear,
    MissionDownload,
    MissionServer,
    MissionTimeouts,
    MissionUpload,
    Phase,
    ServerQuirks,
    SetCurrent,
)
from mavlink_io.mission_item import MavCmd, MissionType


def plain_server(**kw):
    return MissionServer(*VEHICLE, quirks=ServerQuirks.none(), **kw)


# --- ground-side machines alone: transition tables -------------------------------------------


def test_upload_transitions():
    up = MissionUpload(VEHICLE, waypoints(2), own_sysid=255)
    assert up.phase is Phase.NEW and up.next_deadline() == float("-inf")
    (count,) = up.poll(0.0)
    assert count.get_type() == "MISSION_COUNT" and count.count == 2 and count.target_system == 1
    assert up.phase is Phase.WAIT_REQUEST and up.next_deadline() == pytest.approx(1.5)
    up.handle(from_vehicle(mavlink.MAVLink_mission_request_message(255, 190, 0, 0)), 0.1)
    (item0,) = up.poll(0.1)
    assert item0.get_type() == "MISSION_ITEM_INT" and item0.seq == 0
    assert up.next_deadline() == pytest.approx(0.35)
    up.handle(from_vehicle(mavlink.MAVLink_mission_request_int_message(255, 190, 1, 0)), 0.2)
    (item1,) = up.poll(0.2)
    assert item1.seq == 1 and item1.x == waypoints(2)[1].x
    # a request addressed to another ground station is not ours
    up.handle(from_vehicle(mavlink.MAVLink_mission_request_int_message(254, 190, 0, 0)), 0.25)
    assert up.poll(0.25) == []
    up.handle(from_vehicle(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), 0.3)
    assert up.phase is Phase.DONE and up.error is None and up.next_deadline() is None


@pytest.mark.parametrize(
    "code",
    [
        MavMissionResult.NO_SPACE,
        MavMissionResult.DENIED,
        MavMissionResult.INVALID_SEQUENCE,
        MavMissionResult.OPERATION_CANCELLED,
    ],
)
def test_upload_error_ack_carries_code(code):
    up = MissionUpload(VEHICLE, waypoints(3))
    up.poll(0.0)
    up.handle(from_vehicle(mavlink.MAVLink_mission_ack_message(255, 190, code, 0)), 0.1)
    assert up.phase is Phase.FAILED
    assert isinstance(up.error, MissionAckError) and up.error.code == code
    assert code.name in str(up.error)


def test_upload_early_accept_is_an_error():
    up = MissionUpload(VEHICLE, waypoints(3))
    up.poll(0.0)
    up.handle(from_vehicle(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), 0.1)
    assert isinstance(up.error, MissionTransferError) and not isinstance(up.error, MissionAckError)


def test_upload_retries_then_times_out_and_cancels():
    t = MissionTimeouts(default_s=1.0, item_s=0.1, retries=2)
    up = MissionUpload(VEHICLE, waypoints(1), timeouts=t)
    sent = [m.get_type() for m in up.poll(0.0)]
    assert up.poll(0.99) == []
    sent += [m.get_type() for m in up.poll(1.0)] + [m.get_type() for m in up.poll(2.0)]
    assert sent == ["MISSION_COUNT"] * 3 and not up.done
    (cancel,) = up.poll(3.0)
    assert cancel.get_type() == "MISSION_ACK" and cancel.type == MavMissionResult.OPERATION_CANCELLED
    assert isinstance(up.error, MissionTimeout) and up.error.retries == 2


def test_fence_download_takes_items_px4_labels_as_mission_and_no_other_list():
    """PX4 v1.12 SIH answers a fence download's requests with items of mission_type 0."""
    from dataclasses import replace

    from mavlink_io.mission import item_to_int_msg
    from mavlink_io.mission_item import MissionType

    dn = MissionDownload(VEHICLE, MissionType.FENCE, own_sysid=255)
    dn.poll(0.0)
    dn.handle(from_vehicle(mavlink.MAVLink_mission_count_message(255, 190, 1, MissionType.FENCE)), 0.1)
    dn.poll(0.1)
    item = replace(waypoints(1)[0], command=5001, param1=4.0)
    dn.handle(from_vehicle(item_to_int_msg(replace(item, mission_type=MissionType.RALLY), GCS)), 0.15)
    assert not dn.done  # another list's item
    dn.handle(from_vehicle(item_to_int_msg(item, GCS)), 0.2)  # mission_type 0, as PX4 sends it
    assert dn.done and dn.result[0].command == 5001


def test_download_transitions_ignore_duplicates_and_reack():
    dn = MissionDownload(VEHICLE, own_sysid=255)
    (req_list,) = dn.poll(0.0)
    assert req_list.get_type() == "MISSION_REQUEST_LIST"
    dn.handle(from_vehicle(mavlink.MAVLink_mission_count_message(255, 190, 2, 0)), 0.1)
    (r0,) = dn.poll(0.1)
    assert (r0.get_type(), r0.seq) == ("MISSION_REQUEST_INT", 0)
    wp = waypoints(2)
    from mavlink_io.mission import item_to_float_msg, item_to_int_msg

    dn.handle(from_vehicle(item_to_int_msg(wp[1], GCS)), 0.15)  # out of order: ignored
    assert dn.poll(0.15) == []
    dn.handle(from_vehicle(item_to_float_msg(wp[0], GCS)), 0.2)  # legacy form accepted
    (r1,) = dn.poll(0.2)
    assert r1.seq == 1
    dn.handle(from_vehicle(item_to_int_msg(wp[1], GCS)), 0.3)
    (ack,) = dn.poll(0.3)
    assert ack.get_type() == "MISSION_ACK" and dn.result[1] == wp[1]
    assert abs(dn.result[0].x - wp[0].x) <= 20  # float32 degrees on the legacy form
    dn.handle(from_vehicle(item_to_int_msg(wp[1], GCS)), 0.6)  # our ACK was lost: ack again
    assert [m.get_type() for m in dn.poll(0.6)] == ["MISSION_ACK"]


def test_clear_transitions():
    cl = MissionClear(VEHICLE, MissionType.FENCE)
    (msg,) = cl.poll(0.0)
    assert msg.get_type() == "MISSION_CLEAR_ALL" and msg.mission_type == MissionType.FENCE
    cl.handle(from_vehicle(mavlink.MAVLink_mission_ack_message(255, 190, 0, MissionType.MISSION)), 0.1)
    assert not cl.done  # an ACK for another mission type
    cl.handle(from_vehicle(mavlink.MAVLink_mission_ack_message(255, 190, 0, MissionType.FENCE)), 0.1)
    assert cl.phase is Phase.DONE


def test_set_current_falls_back_to_message_on_unsupported():
    sc = SetCurrent(VEHICLE, 4)
    (cmd,) = sc.poll(0.0)
    assert cmd.get_type() == "COMMAND_LONG" and cmd.command == MavCmd.DO_SET_MISSION_CURRENT and cmd.param1 == 4
    sc.handle(
        from_vehicle(
            mavlink.MAVLink_command_ack_message(MavCmd.DO_SET_MISSION_CURRENT, MavResult.UNSUPPORTED, 0, 0, 255, 190)
        ),
        0.1,
    )
    (msg,) = sc.poll(0.1)
    assert msg.get_type() == "MISSION_SET_CURRENT" and msg.seq == 4
    sc.handle(from_vehicle(mavlink.MAVLink_mission_current_message(3)), 0.2)
    assert not sc.done
    sc.handle(from_vehicle(mavlink.MAVLink_mission_current_message(4)), 0.3)
    assert sc.phase is Phase.DONE


def test_set_current_denied_is_an_error():
    sc = SetCurrent(VEHICLE, 4)
    sc.poll(0.0)
    sc.handle(
        from_vehicle(
            mavlink.MAVLink_command_ack_message(MavCmd.DO_SET_MISSION_CURRENT, MavResult.DENIED, 0, 0, 255, 190)
        ),
        0.1,
    )
    assert sc.phase is Phase.FAILED and sc.error.result == MavResult.DENIED


# --- vehicle side alone -----------------------------------------------------------------------


@pytest.mark.parametrize(("px4", "second"), [(False, "MISSION_REQUEST"), (True, "MISSION_REQUEST_INT")])
def test_server_requests_legacy_arducopter_always_px4_until_uploader_uses_int(px4, second):
    """ArduCopter 4.8 SITL asks every item with MISSION_REQUEST; PX4 v1.12 switches after a MISSION_ITEM_INT."""
    quirks = ServerQuirks(refuse_upload_after_boot_s=0, int_requests_after_int_item=px4)
    srv = MissionServer(*VEHICLE, quirks=quirks)
    srv.handle(from_ground(mavlink.MAVLink_mission_count_message(1, 1, 2, 0)), 0.0)
    (r0,) = srv.poll(0.0)
    assert r0.get_type() == "MISSION_REQUEST" and r0.target_system == 255
    from mavlink_io.mission import item_to_int_msg

    srv.handle(from_ground(item_to_int_msg(waypoints(1)[0], VEHICLE)), 0.1)
    (r1,) = srv.poll(0.1)
    assert r1.get_type() == second and r1.seq == 1


def test_server_refuses_upload_right_after_boot():
    srv = MissionServer(*VEHICLE, boot_s=10.0)
    srv.handle(from_ground(mavlink.MAVLink_mission_count_message(1, 1, 2, 0)), 10.5)
    (ack,) = srv.poll(10.5)
    assert ack.get_type() == "MISSION_ACK" and ack.type == MavMissionResult.NO_SPACE
    srv.handle(from_ground(mavlink.MAVLink_mission_count_message(1, 1, 2, 0)), 11.1)
    assert srv.poll(11.1)[0].get_type() == "MISSION_REQUEST"


def test_server_ignores_other_targets():
    srv = plain_server()
    srv.handle(from_ground(mavlink.MAVLink_mission_count_message(2, 1, 2, 0)), 0.0)
    assert srv.poll(0.0) == [] and srv.next_deadline() is None


def test_server_cancels_a_stalled_upload():
    srv = plain_server(timeouts=MissionTimeouts(default_s=1, item_s=0.25, retries=1))
    srv.handle(from_ground(mavlink.MAVLink_mission_count_message(1, 1, 2, 0)), 0.0)
    assert srv.poll(0.0)[0].seq == 0
    assert srv.poll(1.0)[0].get_type() == "MISSION_REQUEST_INT"
    (ack,) = srv.poll(2.0)
    assert ack.type == MavMissionResult.OPERATION_CANCELLED and srv.next_deadline() is None


# --- ground against vehicle in memory ---------------------------------------------------------


@pytest.mark.parametrize("n", [0, 1, 100, 700])
def test_round_trip(n):
    srv = plain_server()
    ground, _, link = pair([srv])
    items = waypoints(n)
    up = ground.add(MissionUpload(VEHICLE, items, own_sysid=255))
    assert link.run_until(lambda: up.done, until_s=60) and up.error is None
    assert srv.items() == items
    dn = ground.add(MissionDownload(VEHICLE, own_sysid=255))
    assert link.run_until(lambda: dn.done, until_s=120) and dn.result == items


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_round_trip_under_loss_reordering_and_duplicates(seed):
    srv = plain_server()
    ground, _, link = pair([srv], loss=0.2, duplicate=0.1, jitter_s=0.08, seed=seed)
    items = waypoints(300)
    t = MissionTimeouts(retries=12)
    up = ground.add(MissionUpload(VEHICLE, items, timeouts=t, own_sysid=255))
    assert link.run_until(lambda: up.done, until_s=600) and up.error is None
    assert srv.items() == items
    dn = ground.add(MissionDownload(VEHICLE, timeouts=t, own_sysid=255))
    assert link.run_until(lambda: dn.done, until_s=1200) and dn.error is None
    assert dn.result == items
    sent = sum(w.sent for w in link.wires.values())
    lost = sum(w.lost for w in link.wires.values())
    assert 0.15 * sent < lost < 0.3 * sent  # the loss really happened


@pytest.mark.parametrize("legacy", [False, True])
def test_both_request_forms_round_trip(legacy):
    quirks = ServerQuirks(
        item0_is_home=False, drop_waypoint_param2=False, refuse_upload_after_boot_s=0, int_requests_after_int_item=True
    )
    srv = MissionServer(*VEHICLE, quirks=quirks)
    ground, vehicle, link = pair([srv])
    ground.keep_received = vehicle.keep_received = True
    items = waypoints(5)
    up = ground.add(MissionUpload(VEHICLE, items))
    assert link.run_until(lambda: up.done, until_s=30) and up.error is None
    requests = [m.get_type() for m in ground.received if m.get_type().startswith("MISSION_REQUEST")]
    assert requests == ["MISSION_REQUEST"] + ["MISSION_REQUEST_INT"] * 4
    dn = ground.add(MissionDownload(VEHICLE, legacy_requests=legacy))
    assert link.run_until(lambda: dn.done, until_s=30)
    kinds = {m.get_type() for m in ground.received if m.get_type().startswith("MISSION_ITEM")}
    assert kinds == ({"MISSION_ITEM"} if legacy else {"MISSION_ITEM_INT"})
    # the legacy float form keeps latitude to float32 precision (half an ulp is 19e-7 deg at 47 N)
    assert [(i.command, i.seq) for i in dn.result] == [(i.command, i.seq) for i in items]
    tolerance = 20 if legacy else 0
    assert all(abs(a.x - b.x) <= tolerance and abs(a.y - b.y) <= tolerance for a, b in zip(dn.result, items))


def test_ardupilot_readback_quirks():
    srv = MissionServer(
        *VEHICLE, quirks=ServerQuirks(refuse_upload_after_boot_s=0), home=lambda: (473977420, 85455940, 488.0)
    )
    ground, _, link = pair([srv])
    items = waypoints(3)
    up = ground.add(MissionUpload(VEHICLE, items))
    link.run_until(lambda: up.done, until_s=30)
    dn = ground.add(MissionDownload(VEHICLE))
    link.run_until(lambda: dn.done, until_s=30)
    home, *rest = dn.result
    assert (home.x, home.y, home.z) == (473977420, 85455940, 488.0)
    assert [i.param2 for i in rest] == [0.0, 0.0] and [i.param1 for i in rest] == [1.0, 2.0]


def test_refused_upload_raises_no_space_and_keeps_old_mission():
    srv = plain_server()
    ground, _, link = pair([srv])
    first = ground.add(MissionUpload(VEHICLE, waypoints(2)))
    link.run_until(lambda: first.done, until_s=10)
    srv.refuse_uploads = True
    up = ground.add(MissionUpload(VEHICLE, waypoints(4)))
    link.run_until(lambda: up.done, until_s=10)
    assert isinstance(up.error, MissionAckError) and up.error.code == MavMissionResult.NO_SPACE
    assert srv.items() == waypoints(2)


def test_second_uploader_is_denied_while_first_runs():
    from mavlink_io.codec import Codec
    from mavlink_io.memory import MemoryLink, Node

    srv = plain_server()
    a, b, v = Node(Codec(255, 190)), Node(Codec(254, 190)), Node(Codec(*VEHICLE), [srv])
    link = MemoryLink(a, b, v)
    up_a = a.add(MissionUpload(VEHICLE, waypoints(50), own_sysid=255))
    link.run_until(lambda: len(srv._rx.items) > 10 if srv._rx else False, until_s=10)
    up_b = b.add(MissionUpload(VEHICLE, waypoints(3), own_sysid=254))
    link.run_until(lambda: up_a.done and up_b.done, until_s=30)
    assert up_a.error is None and srv.items() == waypoints(50)
    assert isinstance(up_b.error, MissionAckError) and up_b.error.code == MavMissionResult.DENIED


def test_silent_vehicle_times_out_in_virtual_time():
    ground, _, link = pair([])
    up = ground.add(MissionUpload(VEHICLE, waypoints(3)))
    link.run_until(lambda: up.done, until_s=100)
    assert isinstance(up.error, MissionTimeout) and link.now == pytest.approx(1.5 * 6)


def test_clear_and_mission_types_are_separate():
    srv = plain_server()
    ground, _, link = pair([srv])
    fence = [i.with_seq(i.seq) for i in waypoints(4)]
    up_m = ground.add(MissionUpload(VEHICLE, waypoints(2)))
    up_f = ground.add(MissionUpload(VEHICLE, fence, MissionType.FENCE))
    link.run_until(lambda: up_m.done, until_s=10)
    link.run_until(lambda: up_f.done, until_s=10)
    assert len(srv.items(MissionType.FENCE)) == 4 and srv.items(MissionType.FENCE)[0].mission_type == 1
    cl = ground.add(MissionClear(VEHICLE, MissionType.MISSION))
    link.run_until(lambda: cl.done, until_s=10)
    assert cl.error is None and srv.items() == [] and len(srv.items(MissionType.FENCE)) == 4


@pytest.mark.parametrize("write_through", [True, False])
def test_interrupted_upload_atomic_or_not(write_through):
    quirks = ServerQuirks(False, False, False, 0.0, write_through)
    srv = MissionServer(*VEHICLE, quirks=quirks, timeouts=MissionTimeouts(default_s=0.5, item_s=0.1, retries=1))
    ground, vehicle, link = pair([srv])
    old, new = waypoints(6), waypoints(6, lat0=40.0)
    first = ground.add(MissionUpload(VEHICLE, old))
    link.run_until(lambda: first.done, until_s=10)
    second = ground.add(MissionUpload(VEHICLE, new))
    link.run_until(lambda: srv._rx is not None and len(srv._rx.items) == 3, until_s=20)
    ground.machines.remove(second)  # the ground station goes away mid-upload
    link.run_for(2.0)
    assert srv.next_deadline() is None  # the vehicle gave up (OPERATION_CANCELLED)
    assert srv.items() == (new[:3] + old[3:] if write_through else old)


def test_server_rerequests_when_the_previous_item_comes_again():
    from mavlink_io.mission import item_to_int_msg

    srv = plain_server()
    srv.handle(from_ground(mavlink.MAVLink_mission_count_message(1, 1, 3, 0)), 0.0)
    srv.poll(0.0)
    srv.handle(from_ground(item_to_int_msg(waypoints(1)[0], VEHICLE)), 0.1)
    assert srv.poll(0.1)[0].seq == 1
    srv.handle(from_ground(item_to_int_msg(waypoints(1)[0], VEHICLE)), 0.15)  # request 1 was lost
    (again,) = srv.poll(0.15)
    assert (again.get_type(), again.seq) == ("MISSION_REQUEST_INT", 1)
