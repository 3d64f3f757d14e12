import pytest
from mavlink_io_helpers import from_vehicle, mavlink

from mavlink_io.enums import CopterMode, MavAutopilot, MavModeFlag
from mavlink_io.errors import MavlinkInputError
from mavlink_io.firmware import ArduPilot, Intent, Px4, firmware_for
from mavlink_io.telemetry import Tracker

ARMED_CUSTOM = int(MavModeFlag.SAFETY_ARMED | MavModeFlag.CUSTOM_MODE_ENABLED)


def hb(custom_mode, autopilot=MavAutopilot.ARDUPILOTMEGA, base=ARMED_CUSTOM, sysid=1):
    return from_vehicle(mavlink.MAVLink_heartbeat_message(2, autopilot, base, custom_mode, 4, 3), sysid)


@pytest.mark.parametrize("mode", ["GUIDED", "AUTO", "LOITER", "RTL", "LAND"])
def test_ardupilot_modes_by_name_round_trip(mode):
    base, custom = ArduPilot().mode_args(mode)
    assert ArduPilot().mode_name(base, custom) == mode and custom == CopterMode[mode]


@pytest.mark.parametrize(
    "name,main,sub",
    [("POSCTL", 3, 0), ("AUTO.MISSION", 4, 4), ("AUTO.LOITER", 4, 3), ("OFFBOARD", 6, 0)],
)
def test_px4_main_and_sub_modes(name, main, sub):
    """HEARTBEAT packs them in custom_mode; DO_SET_MODE takes them apart (param2 main, param3 sub),
    as PX4's commander reads them: a packed custom_mode there is cast to main mode 0 and ignored."""
    assert Px4().mode_name(1, (main << 16) | (sub << 24)) == name
    assert Px4().mode_args(name) == (1, main, sub)


def test_unknown_mode_names_are_input_errors():
    with pytest.raises(MavlinkInputError):
        ArduPilot().mode_args("HOVER")
    assert firmware_for(99).name == "generic" and firmware_for(12).name == "px4"


def test_tracker_builds_typed_state_for_each_vehicle():
    t = Tracker()
    t.handle(from_vehicle(mavlink.MAVLink_global_position_int_message(1, 1, 2, 3, 4, 0, 0, 0, 0)), 0.0)
    assert t.state(1) is None  # nothing before a heartbeat
    t.handle(hb(CopterMode.GUIDED), 0.0)
    t.handle(hb((4 << 16) | (4 << 24), MavAutopilot.PX4, sysid=2), 0.0)
    t.handle(
        from_vehicle(
            mavlink.MAVLink_global_position_int_message(1000, 473977420, 85455940, 500500, 12000, 150, -20, 30, 9000)
        ),
        0.1,
    )
    t.handle(from_vehicle(mavlink.MAVLink_local_position_ned_message(1000, 1.5, -2.0, -12.0, 0, 0, 0)), 0.1)
    t.handle(from_vehicle(mavlink.MAVLink_sys_status_message(0, 0, 0, 0, 12150, 1230, 77, 0, 0, 0, 0, 0, 0)), 0.1)
    t.handle(from_vehicle(mavlink.MAVLink_mission_current_message(3, 9)), 0.2)
    t.handle(from_vehicle(mavlink.MAVLink_mission_item_reached_message(2)), 0.2)
    t.handle(from_vehicle(mavlink.MAVLink_statustext_message(2, b"PreArm: Need Position Estimate")), 0.3)
    t.handle(
        from_vehicle(
            mavlink.MAVLink_battery_status_message(0, 0, 0, 0, [4000, 4000, 4100] + [65535] * 7, 900, 0, 0, 55), 2
        ),
        0.3,
    )
    s = t.state(1, now=1.0)
    assert (s.firmware, s.mode, s.armed, s.heartbeat_age_s, s.link_ok) == ("ardupilot", "GUIDED", True, 1.0, True)
    assert (s.lat_deg, s.lon_deg, s.alt_msl_m, s.alt_rel_m) == pytest.approx((47.397742, 8.545594, 500.5, 12.0))
    assert (s.vn_m_s, s.ve_m_s, s.vd_m_s, s.heading_deg) == pytest.approx((1.5, -0.2, 0.3, 90.0))
    assert (s.local_north_m, s.local_east_m, s.local_down_m) == (1.5, -2.0, -12.0)
    assert (s.battery_voltage_v, s.battery_current_a, s.battery_remaining_pct) == pytest.approx((12.15, 12.3, 77))
    assert (s.mission_seq, s.mission_total, s.items_reached) == (3, 9, (2,))
    assert s.statustexts[0].text == "PreArm: Need Position Estimate" and s.statustexts[0].severity == 2
    px4 = t.state(2)
    assert (px4.firmware, px4.mode, px4.battery_voltage_v, px4.battery_remaining_pct) == (
        "px4",
        "AUTO.MISSION",
        12.1,
        55,
    )
    assert t.systems() == [(1, 1), (2, 1)]


def test_tracker_link_lost_and_duplicate_sysid():
    t = Tracker(link_timeout_s=3.5)
    t.handle(hb(CopterMode.AUTO), 0.0, "10.0.0.1")
    t.handle(hb(CopterMode.AUTO), 0.4, "10.0.0.2")
    t.poll(3.8)
    assert [e.kind.value for e in t.events()] == ["found", "duplicate"]
    t.poll(4.0)
    assert [e.kind.value for e in t.events()] == ["lost"] and not t.state(1).link_ok


@pytest.mark.parametrize(
    "firmware,intent,mode",
    [
        (ArduPilot(), Intent.HOLD, "BRAKE"),  # LOITER is a pilot mode: it descends without RC
        (ArduPilot(), Intent.GUIDED, "GUIDED"),
        (Px4(), Intent.HOLD, "AUTO.LOITER"),
        (Px4(), Intent.GUIDED, "AUTO.LOITER"),  # OFFBOARD needs a setpoint stream: Hold, then DO_REPOSITION
        (Px4(), Intent.AUTO, "AUTO.MISSION"),
    ],
)
def test_flight_intents_name_each_firmwares_mode(firmware, intent, mode):
    assert firmware.mode_for(intent) == mode
    firmware.mode_args(firmware.mode_for(intent))  # a mode the firmware knows
