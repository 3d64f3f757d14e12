"""The mock ArduCopter against our ground machines, in memory, in virtual time."""

import pytest
from mavlink_io_helpers import VEHICLE, Once, from_ground, mavlink, pair

from mavlink_io.command import CommandSender
from mavlink_io.enums import CopterMode, MavMissionResult, MavResult
from mavlink_io.errors import MissionAckError
from mavlink_io.heartbeat import LinkEventKind
from mavlink_io.mission import MissionDownload, MissionUpload, SetCurrent
from mavlink_io.mission_item import MavCmd, MissionItem
from mavlink_io.mock.copter import CopterConfig, MockCopter
from mavlink_io.mock.flight import Geo
from mavlink_io.mock.warmup import EKF_CONST_POS, EKF_READY
from mavlink_io.streams import StreamRequester
from mavlink_io.telemetry import Tracker


def setup(config=None, *, ask=True, **wire):
    """A mock and a ground side that asks for streams (`ask`), as every ground station of ours does."""
    config = config or CopterConfig.fast()
    copter = MockCopter(config, 0.0)
    tracker = Tracker()
    ground, vehicle, link = pair([copter], **wire)
    ground.add(tracker)
    if ask:
        ground.add(StreamRequester())
    return copter, tracker, ground, link


def run(ground, link, op, until=60):
    ground.add(op)
    assert link.run_until(lambda: op.done, until_s=link.now + until)
    return op


def command(ground, link, cmd, *params):
    return run(ground, link, CommandSender(VEHICLE, cmd, params))


def mission(config, legs_ne, *, alt=10.0, extra=()):
    geo = Geo(config.home_lat_deg, config.home_lon_deg)
    items = (
        [MissionItem.at(0, MavCmd.NAV_WAYPOINT, config.home_lat_deg, config.home_lon_deg, 0)]
        if config.item0_is_home
        else []
    )
    items.append(MissionItem.at(0, MavCmd.NAV_TAKEOFF, 0, 0, alt))
    for cmd, n, e, params in legs_ne:
        items.append(MissionItem.at(0, cmd, *geo.to_latlon(n, e), alt, params=params))
    items += list(extra)
    return [it.with_seq(i) for i, it in enumerate(items)]


def texts(tracker):
    return [t.text for t in tracker.state(1).statustexts]


def test_arming_refused_through_the_warmup_with_the_failing_check_then_auto_disarm():
    # SITL's boot scaled to 3 s: attitude at 0.45 s, GPS at 0.72 s, home at 1.44 s, position at 3 s
    cfg = CopterConfig(position_ready_after_s=3.0, auto_disarm_s=10.0)
    copter, tracker, ground, link = setup(cfg)
    assert command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED).error is None
    refused = command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1)
    assert refused.error.result == MavResult.FAILED
    link.run_for(0.2)
    assert texts(tracker)[-1] == "Arm: EKF attitude is bad"
    link.run_until(lambda: link.now >= 2.0, until_s=10)
    state = tracker.state(1)
    assert state.home_lat_deg is not None and state.gps_fix_type == 6 and state.lat_deg is not None
    assert state.ekf_flags == EKF_CONST_POS and state.prearm_ok is False  # GUIDED needs a position estimate
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error.result == MavResult.FAILED
    assert command(ground, link, 401).error is None  # MAV_CMD_RUN_PREARM_CHECKS
    link.run_for(0.2)
    assert texts(tracker)[-2:] == ["Arm: Need Position Estimate", "PreArm: Need Position Estimate"]
    assert command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.STABILIZE).error is None
    link.run_for(1.1)
    assert tracker.state(1).prearm_ok is True  # STABILIZE's checks need no position: the bit says ready
    assert command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED).error is None
    link.run_until(lambda: link.now >= 3.2, until_s=10)
    home = tracker.state(1)
    assert (home.home_lat_deg, home.home_lon_deg, home.home_alt_msl_m) == pytest.approx(
        (cfg.home_lat_deg, cfg.home_lon_deg, cfg.home_alt_msl_m)
    )
    armed_at = link.now
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error is None
    link.run_until(lambda: tracker.state(1).armed, until_s=link.now + 2)
    assert tracker.state(1).ekf_flags == EKF_READY and tracker.state(1).prearm_ok
    link.run_until(lambda: not copter.armed, until_s=link.now + 20)
    assert 9.5 <= link.now - armed_at <= 11.5
    link.run_for(1.5)
    assert not tracker.state(1).armed


def test_prearm_report_every_30_s_while_a_check_fails():
    copter, tracker, ground, link = setup(CopterConfig())  # SITL's warm-up: 41.5 s
    command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED)
    link.run_for(45)
    reports = [t for t in tracker.state(1).statustexts if t.text.startswith("PreArm:")]
    assert [t.text for t in reports] == ["PreArm: Need Position Estimate"]  # at 30 s (the 0 s one had no GCS)
    assert 29.5 < reports[0].at_s < 31


def test_nothing_streamed_until_asked_and_then_only_on_that_port():
    copter = MockCopter(CopterConfig(position_ready_after_s=1.0), 0.0, channels=2)
    out0, out1 = [], []
    for t in range(1, 31):
        out0 += copter.poll(t / 10, 0)
        out1 += copter.poll(t / 10, 1)
    assert {m.get_type() for m in out0} == {m.get_type() for m in out1} == {"HEARTBEAT", "HOME_POSITION"}
    ask = mavlink.MAVLink_command_long_message(1, 1, MavCmd.SET_MESSAGE_INTERVAL, 0, 33, 250_000, 0, 0, 0, 0, 0)
    ask.pack(mavlink.MAVLink(None, 255, 190))
    copter.handle(from_ground(ask), 3.0, 1)
    out0, out1 = [], []
    for t in range(31, 61):
        out0 += copter.poll(t / 10, 0)
        out1 += copter.poll(t / 10, 1)
    assert {m.get_type() for m in out0} == {"HEARTBEAT", "COMMAND_ACK"}  # the ACK goes out everywhere
    assert sum(m.get_type() == "GLOBAL_POSITION_INT" for m in out1) in (12, 13)  # 4 Hz for 3 s


@pytest.mark.parametrize("mode,alt_after_m", [(CopterMode.LOITER, 0.0), (CopterMode.BRAKE, 5.0)])
def test_loiter_without_rc_descends_brake_holds(mode, alt_after_m):
    copter, tracker, ground, link = setup(CopterConfig(position_ready_after_s=0.5, battery_drain_pct_per_min=0))
    link.run_for(0.6)
    command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED)
    command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1)
    command(ground, link, MavCmd.NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)
    link.run_for(4)
    assert command(ground, link, MavCmd.DO_SET_MODE, 1, mode).error is None
    link.run_for(8)
    assert copter.body.up_m == pytest.approx(alt_after_m) and copter.armed
    link.run_for(12)
    assert copter.armed is (mode == CopterMode.BRAKE)  # LOITER: landed, then disarmed on the ground


def test_upload_in_first_second_after_boot_is_refused_no_space():
    cfg = CopterConfig.fast(refuse_upload_after_boot_s=1.0)
    copter, tracker, ground, link = setup(cfg)
    up = run(ground, link, MissionUpload(VEHICLE, mission(cfg, [])))
    assert isinstance(up.error, MissionAckError) and up.error.code == MavMissionResult.NO_SPACE
    link.run_for(1.0)
    assert run(ground, link, MissionUpload(VEHICLE, mission(cfg, []))).error is None


def test_flies_mission_reporting_each_item_and_lands():
    cfg = CopterConfig(position_ready_after_s=3.0)  # ArduCopter realism, a short warm-up
    copter, tracker, ground, link = setup(cfg)
    link.run_for(3.5)
    items = mission(
        cfg,
        [(MavCmd.NAV_WAYPOINT, 30, 0, (0, 2, 0, 0)), (MavCmd.NAV_LOITER_TIME, 30, 30, (4, 0, 0, 0))],
        extra=[
            MissionItem.at(0, MavCmd.DO_CHANGE_SPEED, 0, 0, 0, params=(1, 10, -1, 0)),
            MissionItem.at(0, MavCmd.NAV_LAND, 0, 0, 0),
        ],
    )
    assert run(ground, link, MissionUpload(VEHICLE, items)).error is None
    dn = run(ground, link, MissionDownload(VEHICLE))
    assert (dn.result[0].x, dn.result[0].y) == (round(cfg.home_lat_deg * 1e7), round(cfg.home_lon_deg * 1e7))
    assert dn.result[2].param2 == 0.0  # ArduCopter does not store a waypoint's acceptance radius
    link.run_for(1.0)
    assert tracker.state(1).mission_total == len(items) - 1  # MISSION_CURRENT's total excludes home
    assert command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.AUTO).error is None
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error is None
    t0 = link.now
    link.run_until(lambda: not copter.armed, until_s=t0 + 200)
    link.run_for(1.0)
    state = tracker.state(1)
    # ArduCopter sends no MISSION_ITEM_REACHED for NAV_TAKEOFF
    assert state.items_reached == (2, 3, 4, 5) and state.mode == "AUTO" and not copter.armed
    # takeoff 10 m at 2.5 m/s, 30 m + 30 m at 5 m/s, 4 s loiter, back ~42 m at 10 m/s, land 10 m
    assert 25 < link.now - t0 < 45
    # NAV_LAND at 0/0 lands where the copter is: at the loiter point
    assert copter.body.up_m == 0.0 and abs(copter.body.north_m - 30) < 0.1 and abs(copter.body.east_m - 30) < 0.1
    assert state.lat_deg == pytest.approx(Geo(cfg.home_lat_deg, cfg.home_lon_deg).to_latlon(30, 30)[0], abs=1e-6)
    # arming again restarts the completed mission from its first item (the takeoff)
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error is None
    link.run_for(2.0)
    assert tracker.state(1).mission_seq == 1 and copter.body.up_m > 2.0


@pytest.mark.parametrize("command_supported", [True, False])
def test_loiter_unlim_holds_until_current_moves_past(command_supported):
    cfg = CopterConfig.fast(set_current_command=command_supported, reached_on_arrival=False)
    copter, tracker, ground, link = setup(cfg)
    items = mission(cfg, [(MavCmd.NAV_LOITER_UNLIM, 10, 0, (0, 0, 0, 0)), (MavCmd.NAV_WAYPOINT, 10, 10, (0, 0, 0, 0))])
    run(ground, link, MissionUpload(VEHICLE, items))
    command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.AUTO)
    command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1)
    link.run_for(60)
    # ArduCopter: no MISSION_ITEM_REACHED for the take-off nor for the hold, which never completes
    assert tracker.state(1).items_reached == () and tracker.state(1).mission_seq == 1
    assert abs(copter.body.north_m - 10) < 0.1
    sc = run(ground, link, SetCurrent(VEHICLE, 2))
    assert sc.error is None
    link.run_for(10)
    assert tracker.state(1).items_reached == (2,) and abs(copter.body.east_m - 10) < 0.1


@pytest.mark.parametrize(
    ("params", "mode"),
    [({"BATT_FS_LOW_ACT": 2}, "RTL"), (None, "LAND"), ({}, "GUIDED")],
    ids=["rtl", "launcher-land", "stock-none"],
)
def test_guided_takeoff_and_battery_failsafe_as_batt_fs_low_act_says(params, mode):
    cfg = CopterConfig.fast(battery_drain_pct_per_min=0.0, **({} if params is None else {"params": params}))
    copter, tracker, ground, link = setup(cfg)
    command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED)
    command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1)
    assert command(ground, link, MavCmd.NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 8).error is None
    link.run_for(5)
    assert copter.body.up_m == pytest.approx(8.0)
    copter.battery_failsafe(link.now)
    link.run_for(2)
    state = tracker.state(1)
    assert state.mode == mode and "Battery Failsafe" in [t.text for t in state.statustexts]
    assert state.battery_remaining_pct < cfg.battery_failsafe_pct
    if mode != "GUIDED":
        link.run_until(lambda: not copter.armed, until_s=link.now + 60)
        assert copter.landed and copter.body.up_m == 0.0


def test_disarm_refused_in_flight_and_mode_not_armable():
    copter, tracker, ground, link = setup()
    command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.RTL)
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error.result == MavResult.FAILED
    command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED)
    command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1)
    command(ground, link, MavCmd.NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)
    link.run_for(3)
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 0).error.result == MavResult.FAILED
    assert command(ground, link, 31337).error.result == MavResult.UNSUPPORTED


def test_heartbeat_loss_and_recovery_reboot_and_stream_rates():
    copter, tracker, ground, link = setup()
    link.run_for(2)
    tracker.events()
    copter.stop_heartbeats()
    link.run_for(5)
    copter.resume_heartbeats()
    link.run_for(2)
    assert [e.kind for e in tracker.events()] == [LinkEventKind.LOST, LinkEventKind.REGAINED]
    # 10 Hz GLOBAL_POSITION_INT on request
    ground.keep_received = True
    command(ground, link, MavCmd.SET_MESSAGE_INTERVAL, 33, 100_000)
    ground.received.clear()
    link.run_for(5)
    n = sum(1 for m in ground.received if m.get_type() == "GLOBAL_POSITION_INT")
    assert 48 <= n <= 52
    run(ground, link, MissionUpload(VEHICLE, mission(copter.config, [])))
    copter.reboot(link.now)
    assert copter.mission and not copter.armed and copter.boot_s == link.now


def test_refuse_missions_fault():
    copter, tracker, ground, link = setup()
    copter.refuse_missions()
    up = run(ground, link, MissionUpload(VEHICLE, mission(copter.config, [])))
    assert up.error.code == MavMissionResult.NO_SPACE


def test_reboot_command_keeps_mission_and_restarts_boot_checks():
    cfg = CopterConfig(refuse_upload_after_boot_s=1.0, position_ready_after_s=2.0)
    copter, tracker, ground, link = setup(cfg)
    link.run_for(2.5)
    assert run(ground, link, MissionUpload(VEHICLE, mission(cfg, []))).error is None
    assert command(ground, link, MavCmd.PREFLIGHT_REBOOT_SHUTDOWN, 1).error is None
    link.run_for(0.3)
    assert copter.boot_s > 2.5 and len(copter.mission) == 2
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error.result == MavResult.FAILED
    up = run(ground, link, MissionUpload(VEHICLE, mission(cfg, [])))
    assert up.error.code == MavMissionResult.NO_SPACE
    assert command(ground, link, MavCmd.SET_MESSAGE_INTERVAL, 999, 1000).error.result == MavResult.UNSUPPORTED


@pytest.mark.parametrize("ground_key,accepted", [(bytes(range(32)), True), (None, False), (bytes(32), False)])
def test_signing_vehicle_in_memory(ground_key, accepted):
    from mavlink_io.codec import Codec
    from mavlink_io.errors import MissionTimeout
    from mavlink_io.signing import ground_signing, vehicle_signing

    cfg = CopterConfig.fast()
    copter = MockCopter(cfg, 0.0)
    tracker = Tracker()
    ground_codec = Codec(255, 190, signing=None if ground_key is None else ground_signing(ground_key))
    ground, vehicle, link = pair(
        [copter], vehicle_codec=Codec(1, 1, signing=vehicle_signing(bytes(range(32)))), ground_codec=ground_codec
    )
    ground.add(tracker)
    link.run_for(1.5)
    assert tracker.state(1).link_ok  # telemetry is readable either way
    up = run(ground, link, MissionUpload(VEHICLE, mission(cfg, [])))
    if accepted:
        assert up.error is None and len(copter.mission) == 1 and tracker.state(1).signed
    else:
        assert isinstance(up.error, MissionTimeout) and copter.mission == []
        assert vehicle.codec.rejected_unsigned > 0


def test_guided_goto_and_legacy_stream_requests():
    copter, tracker, ground, link = setup(ask=False)  # fast(): streams unasked on its first port
    command(ground, link, MavCmd.DO_SET_MODE, 1, CopterMode.GUIDED)
    command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1)
    command(ground, link, MavCmd.NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 6)
    link.run_for(4)
    lat, lon = copter.geo.to_latlon(15.0, -5.0)

    ground.add(
        Once(
            mavlink.MAVLink_set_position_target_global_int_message(
                0, 1, 1, 6, 0b110111111000, round(lat * 1e7), round(lon * 1e7), 8.0, 0, 0, 0, 0, 0, 0, 0, 0
            )
        )
    )
    link.run_for(8)
    assert (copter.body.north_m, copter.body.east_m, copter.body.up_m) == pytest.approx((15.0, -5.0, 8.0), abs=0.01)
    ground.add(Once(mavlink.MAVLink_request_data_stream_message(1, 1, 2, 0, 0)))  # stop EXTENDED_STATUS
    link.run_for(0.5)
    ground.keep_received = True
    link.run_for(3)
    kinds = {m.get_type() for m in ground.received}
    assert "SYS_STATUS" not in kinds and "GLOBAL_POSITION_INT" in kinds
