"""The mock's PX4 against our ground machines, in memory, in virtual time: each test is a
behaviour measured on PX4 v1.12 SIH (sitl_configs/px4/README.md lists them)."""

import math

import pytest
from mavlink_io_helpers import VEHICLE, pair
from test_mock_copter import command, mission, run

from mavlink_io.command import CommandSender
from mavlink_io.enums import MavMissionResult, MavResult
from mavlink_io.firmware import Px4
from mavlink_io.heartbeat import HeartbeatEmitter, gcs_heartbeat
from mavlink_io.mission import MissionUpload, SetCurrent
from mavlink_io.mission_item import MavCmd, MavFrame, MissionItem
from mavlink_io.mock.copter import CopterConfig
from mavlink_io.mock.flight import Geo
from mavlink_io.mock.px4 import Px4Copter, make_copter
from mavlink_io.params import ParamRead
from mavlink_io.telemetry import Tracker

PX4 = Px4()
HOME_ALT = 212.0


class Heard:
    """Ground-side record of the message types the vehicle sent, in order."""

    def __init__(self):
        self.types: list[str] = []

    def handle(self, msg, now):
        self.types.append(msg._type)

    def poll(self, now):
        return []

    def next_deadline(self):
        return None


def setup(**changes):
    cfg = CopterConfig.px4(home_alt_msl_m=HOME_ALT, **changes)
    copter = make_copter(cfg, 0.0)
    assert isinstance(copter, Px4Copter)
    tracker, heard = Tracker(), Heard()
    ground, vehicle, link = pair([copter])
    ground.add(tracker)
    ground.add(heard)
    return copter, tracker, heard, ground, link


def mode(ground, link, name):
    return command(ground, link, MavCmd.DO_SET_MODE, *PX4.mode_args(name))


def texts(tracker):
    return [t.text for t in tracker.state(1).statustexts]


def airborne(ground, link, tracker, alt=1.5):
    """Hold, armed, taken off to `alt` (AMSL in param7, as PX4 wants it)."""
    link.run_until(lambda: tracker.state(1) is not None and tracker.state(1).mode == "AUTO.LOITER", until_s=20)
    assert mode(ground, link, "AUTO.LOITER").error is None
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error is None
    takeoff = (0, 0, 0, math.nan, math.nan, math.nan, HOME_ALT + alt)
    assert command(ground, link, MavCmd.NAV_TAKEOFF, *takeoff).error is None
    link.run_for(alt / 0.6 + 1.0)


def test_heartbeat_boot_modes_and_position_timing():
    """PX4 12 / quadrotor, MANUAL and STANDBY at boot; no position before ~7 s; then Hold by
    itself (no RC) and a streamed HOME_POSITION."""
    copter, tracker, heard, ground, link = setup()
    link.run_for(2.0)
    s = tracker.state(1)
    assert (s.autopilot, s.vehicle_type, s.firmware, s.mode, s.system_status) == (12, 2, "px4", "MANUAL", 3)
    assert "GLOBAL_POSITION_INT" not in heard.types and s.home_lat_deg is None
    assert mode(ground, link, "AUTO.LOITER").error.result == MavResult.TEMPORARILY_REJECTED
    link.run_until(lambda: link.now >= 11.0, until_s=20)
    s = tracker.state(1)
    assert s.mode == "AUTO.LOITER" and s.lat_deg is not None and s.home_alt_msl_m == HOME_ALT
    assert heard.types.count("HOME_POSITION") >= 2  # streamed at 0.5 Hz, not sent once


def test_do_set_mode_takes_main_and_sub_apart():
    """param2 main, param3 sub: a packed custom_mode in param2 is cast to main mode 0, ACCEPTED
    and ignored (how `fleet run` once "switched" PX4 to AUTO); OFFBOARD without setpoints and an
    empty mission are refused."""
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0)
    link.run_for(1.0)
    assert command(ground, link, MavCmd.DO_SET_MODE, 1, (3 << 16)).error is None
    link.run_for(1.5)
    assert tracker.state(1).mode == "AUTO.LOITER"
    assert mode(ground, link, "POSCTL").error is None
    link.run_for(1.5)
    assert tracker.state(1).mode == "POSCTL"
    assert mode(ground, link, "OFFBOARD").error.result == MavResult.TEMPORARILY_REJECTED
    assert mode(ground, link, "AUTO.MISSION").error.result == MavResult.TEMPORARILY_REJECTED


def test_arming_before_a_position_is_accepted_and_manual_without_rc_fails_safe():
    copter, tracker, heard, ground, link = setup()
    link.run_for(1.0)
    assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error is None
    link.run_for(1.5)
    assert "Failsafe enabled: No manual control stick input" in texts(tracker)
    assert tracker.state(1).mode == "AUTO.LAND"


def test_mission_requests_and_the_rtl_frame():
    """Item 0 is asked with MISSION_REQUEST, the rest with MISSION_REQUEST_INT once our
    MISSION_ITEM_INT came, and every item of a later upload with _INT; RTL must be in
    MAV_FRAME_MISSION."""
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0)
    items = mission(copter.config, [(MavCmd.NAV_WAYPOINT, 2, 0, (0, 0, 0, 0))])
    assert run(ground, link, MissionUpload(VEHICLE, items)).error is None
    requests = [t for t in heard.types if t.startswith("MISSION_REQUEST")]
    assert requests == ["MISSION_REQUEST", "MISSION_REQUEST_INT"]
    del heard.types[:]
    rtl = MissionItem(0, MavFrame.GLOBAL_RELATIVE_ALT_INT, MavCmd.NAV_RETURN_TO_LAUNCH, 0, 1, 0, 0, 0, 0, 0, 0, 0)
    up = run(ground, link, MissionUpload(VEHICLE, [*items, rtl.with_seq(len(items))]))
    assert up.error.code == MavMissionResult.UNSUPPORTED
    assert {t for t in heard.types if t.startswith("MISSION_REQUEST")} == {"MISSION_REQUEST_INT"}
    link.run_for(0.5)
    assert "IGN MISSION_ITEM: Invalid item" in texts(tracker)
    rtl_ok = MissionItem(len(items), MavFrame.MISSION, MavCmd.NAV_RETURN_TO_LAUNCH, 0, 1, 0, 0, 0, 0, 0, 0, 0)
    assert run(ground, link, MissionUpload(VEHICLE, [*items, rtl_ok])).error is None


def test_takeoff_altitude_is_amsl_and_at_least_mis_takeoff_alt():
    """With PX4's own MIS_TAKEOFF_ALT (2.5 m) a take-off to 1.5 m climbs to 2.5 m and says so;
    with the launcher's (1.0 m) it stops at 1.5 m. AUTO.TAKEOFF while climbing, Hold after."""
    for params, expect_m in (({}, 2.5), (None, 1.5)):
        changes = {} if params is None else {"params": params}
        copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0, **changes)
        link.run_for(1.0)
        assert mode(ground, link, "AUTO.LOITER").error is None
        assert command(ground, link, MavCmd.COMPONENT_ARM_DISARM, 1).error is None
        takeoff = (0, 0, 0, math.nan, math.nan, math.nan, HOME_ALT + 1.5)
        assert command(ground, link, MavCmd.NAV_TAKEOFF, *takeoff).error is None
        link.run_for(1.05)  # a heartbeat in the first second of the climb (0.7 m at 0.6 m/s)
        assert tracker.state(1).mode == "AUTO.TAKEOFF"
        link.run_for(6.0)
        s = tracker.state(1)
        assert s.mode == "AUTO.LOITER" and abs(s.alt_rel_m - expect_m) < 0.05
        assert ("Using minimum takeoff altitude: 2.50 m" in texts(tracker)) is (params == {})


def test_infeasible_takeoff_rejected_by_statustext_and_auto_refused():
    """PX4's defaults (NAV_ACC_RAD 2 m): a mission taking off to 1.5 m is accepted by the
    transfer, then rejected in a STATUSTEXT, and AUTO.MISSION is TEMPORARILY_REJECTED."""
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0, params={"MIS_TAKEOFF_ALT": 1.0})
    items = mission(copter.config, [(MavCmd.NAV_WAYPOINT, 2, 0, (0, 0, 0, 0))], alt=1.5)
    assert run(ground, link, MissionUpload(VEHICLE, items)).error is None
    link.run_for(0.5)
    rejection = [t for t in tracker.state(1).statustexts if PX4.rejects_mission(t.text)]
    assert [(t.text, t.severity) for t in rejection] == [("Mission rejected: Takeoff altitude too low!", 2)]
    airborne(ground, link, tracker)
    assert mode(ground, link, "AUTO.MISSION").error.result == MavResult.TEMPORARILY_REJECTED
    assert texts(tracker).count("Mission rejected: Takeoff altitude too low!") == 2  # again at take-off


def test_mission_flown_from_hold_without_reached_for_the_hold():
    """With the launcher's parameters: reposition in Hold, then the mission from item 0 (its
    take-off already done); NAV_LOITER_UNLIM is never reported reached, MISSION_CURRENT stays on
    it until MISSION_SET_CURRENT moves it on."""
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0)
    geo = Geo(copter.config.home_lat_deg, copter.config.home_lon_deg)
    items = mission(
        copter.config,
        [
            (MavCmd.NAV_WAYPOINT, 0, 0, (0, 0, 0, 0)),
            (MavCmd.NAV_WAYPOINT, 3, 0, (1, 0, 0, 0)),
            (MavCmd.NAV_LOITER_UNLIM, 3, 0, (0, 0, 0, 0)),
            (MavCmd.NAV_WAYPOINT, 3, 3, (1, 0, 0, 0)),
        ],
        alt=1.5,
    )
    assert run(ground, link, MissionUpload(VEHICLE, items)).error is None
    airborne(ground, link, tracker)
    lat, lon = geo.to_latlon(1.0, -1.0)
    reposition = CommandSender(
        VEHICLE,
        MavCmd.DO_REPOSITION,
        (-1, 1, 0, math.nan, round(lat * 1e7), round(lon * 1e7), HOME_ALT + 1.5),
        use_int=True,
        frame=MavFrame.GLOBAL,
    )
    assert run(ground, link, reposition).error is None
    link.run_for(5)
    s = tracker.state(1)
    assert s.mode == "AUTO.LOITER" and math.dist(geo.to_ne(s.lat_deg, s.lon_deg), (1.0, -1.0)) < 0.05
    assert run(ground, link, SetCurrent(VEHICLE, 0)).error is None
    assert mode(ground, link, "AUTO.MISSION").error is None
    link.run_for(15)
    s = tracker.state(1)
    assert s.mission_seq == 3 and 3 not in s.items_reached and 2 in s.items_reached
    assert run(ground, link, SetCurrent(VEHICLE, 4)).error is None
    link.run_for(10)
    assert 4 in tracker.state(1).items_reached


def test_parameters_read_bytewise():
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0)
    names = ("NAV_ACC_RAD", "COM_DL_LOSS_T", "MIS_TAKEOFF_ALT", "NO_SUCH_PARAM")
    read = run(ground, link, ParamRead(VEHICLE, names, bytewise=PX4.param_bytewise, timeout_s=0.5, retries=1))
    assert read.values == {"NAV_ACC_RAD": pytest.approx(0.3), "COM_DL_LOSS_T": 10.0, "MIS_TAKEOFF_ALT": 1.0}
    assert read.missing == ("NO_SUCH_PARAM",)
    wrong = run(ground, link, ParamRead(VEHICLE, ["COM_DL_LOSS_T"], bytewise=False))
    assert 0 < wrong.values["COM_DL_LOSS_T"] < 1e-40  # ArduPilot's encoding misreads PX4's integers


@pytest.mark.parametrize(("params", "action"), [({}, "AUTO.RTL"), (None, "AUTO.LAND")])
def test_datalink_loss_in_hold_takes_the_rc_loss_action_and_is_regained(params, action):
    """No ground-station heartbeat for COM_DL_LOSS_T (10 s) while flying, no RC ever: NAV_RCL_ACT,
    PX4's 2 (return) or the launcher's 3 (land)."""
    changes = {} if params is None else {"params": params}
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0, **changes)
    beat = ground.add(HeartbeatEmitter(gcs_heartbeat))
    airborne(ground, link, tracker)
    beat.enabled = False
    link.run_for(9.0)
    assert tracker.state(1).mode == "AUTO.LOITER"
    link.run_for(2.5)
    assert tracker.state(1).mode == action
    beat.enabled = True
    link.run_for(2.0)
    assert "Data link regained" in texts(tracker)


def test_streams_and_message_intervals():
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0)
    link.run_for(2.0)
    assert "MISSION_CURRENT" not in heard.types  # no mission, no MISSION_CURRENT
    assert 80 < heard.types.count("GLOBAL_POSITION_INT") < 120  # 50 Hz
    assert command(ground, link, MavCmd.SET_MESSAGE_INTERVAL, 33, 1e5).error is None
    assert command(ground, link, MavCmd.SET_MESSAGE_INTERVAL, 42, 1e6).error.result == MavResult.FAILED
    assert command(ground, link, MavCmd.SET_MESSAGE_INTERVAL, 999, 1e6).error.result == MavResult.FAILED
    del heard.types[:]
    link.run_for(2.0)
    assert 15 <= heard.types.count("GLOBAL_POSITION_INT") <= 25


@pytest.mark.parametrize(("params", "action"), [({}, "AUTO.LOITER"), (None, "AUTO.LAND")])
def test_low_battery_takes_com_low_bat_act(params, action):
    """PX4's 0 only warns; the launcher's 2 lands."""
    changes = {} if params is None else {"params": params}
    copter, tracker, heard, ground, link = setup(position_ready_after_s=0.0, **changes)
    ground.add(HeartbeatEmitter(gcs_heartbeat))
    airborne(ground, link, tracker)
    copter.battery_failsafe(link.now)
    link.run_for(1.0)
    assert tracker.state(1).mode == action
