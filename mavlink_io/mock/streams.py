"""What the mock streams, and at what rate on each of its ports (channels).

ArduCopter streams nothing on any port until a ground station asks there
(SET_MESSAGE_INTERVAL, or REQUEST_DATA_STREAM for a group); `ChannelStreams` keeps the rates of
one port. `telemetry(msg_id, v)` builds each streamed message from the vehicle's state `v`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol

from mavlink_io.codec import Message, mavlink
from mavlink_io.mock.flight import Body, Geo

SYS_STATUS, GPS_RAW_INT, ATTITUDE, LOCAL_POSITION_NED, GLOBAL_POSITION_INT = 1, 24, 30, 32, 33
MISSION_CURRENT, VFR_HUD, BATTERY_STATUS, EKF_STATUS_REPORT = 42, 74, 147, 193
SIMSTATE = 164  # ardupilotmega: SITL's simulated true position (SITL only, in EXTRA1)
# What SITL sends of the ALL stream that ground stations read, and a default rate for each.
STREAMED_HZ: Mapping[int, float] = {
    SYS_STATUS: 1.0,
    GPS_RAW_INT: 1.0,
    ATTITUDE: 4.0,
    LOCAL_POSITION_NED: 4.0,
    GLOBAL_POSITION_INT: 4.0,
    MISSION_CURRENT: 1.0,
    VFR_HUD: 4.0,
    BATTERY_STATUS: 1.0,
    EKF_STATUS_REPORT: 1.0,
    SIMSTATE: 4.0,
}
# REQUEST_DATA_STREAM groups as ArduPilot fills them (0: all)
DATA_STREAMS: Mapping[int, tuple[int, ...]] = {
    0: tuple(STREAMED_HZ),
    2: (SYS_STATUS, GPS_RAW_INT, MISSION_CURRENT),  # EXTENDED_STATUS
    6: (GLOBAL_POSITION_INT, LOCAL_POSITION_NED),  # POSITION
    10: (ATTITUDE, SIMSTATE),  # EXTRA1
    11: (VFR_HUD,),  # EXTRA2
    12: (BATTERY_STATUS, EKF_STATUS_REPORT),  # EXTRA3
}
_PREARM_CHECK = 0x10000000  # MAV_SYS_STATUS_PREARM_CHECK
_SENSORS = 0x20000F  # gyro, accel, mag, baro, battery
_GEOFENCE = 0x100000  # MAV_SYS_STATUS_GEOFENCE


class ChannelStreams:
    """The stream rates of one port: message id -> Hz, and when each is next due."""

    def __init__(self, rates_hz: Mapping[int, float], now: float):
        self.rates_hz = dict(rates_hz)
        self.due = {mid: now for mid in self.rates_hz}

    def set_rate(self, msg_id: int, hz: float, now: float) -> None:
        if hz > 0:
            self.rates_hz[msg_id] = hz
            self.due[msg_id] = now
        else:
            self.rates_hz.pop(msg_id, None)
            self.due.pop(msg_id, None)

    def take_due(self, t: float) -> list[int]:
        """The message ids due by `t` (at most one of each), rescheduled."""
        out = []
        for mid, due in self.due.items():
            if t >= due:
                out.append(mid)
                self.due[mid] = max(due + 1.0 / self.rates_hz[mid], t)
        return out


class Source(Protocol):
    """What `telemetry` reads of the vehicle."""

    @property
    def body(self) -> Body: ...

    @property
    def geo(self) -> Geo: ...

    @property
    def armed(self) -> bool: ...

    @property
    def battery_pct(self) -> float: ...

    @property
    def current_seq(self) -> int: ...

    @property
    def home_alt_msl_m(self) -> float: ...

    @property
    def since_boot_s(self) -> float: ...

    @property
    def mission_count(self) -> int: ...

    @property
    def gps_fix_type(self) -> int: ...

    @property
    def has_position(self) -> bool: ...

    @property
    def ekf_flags(self) -> int: ...

    @property
    def prearm_ok(self) -> bool: ...

    @property
    def true_offset_m(self) -> tuple[float, float]: ...

    @property
    def geofence(self) -> tuple[bool, bool, bool]:
        """SYS_STATUS's geofence bit: present, enabled, healthy (not breached)."""
        ...


def telemetry(msg_id: int, v: Source) -> Message:
    b = v.body
    t_ms = int(v.since_boot_s * 1000) & 0xFFFFFFFF
    if msg_id == GLOBAL_POSITION_INT:
        lat, lon = v.geo.to_latlon(b.north_m, b.east_m) if v.has_position else (0.0, 0.0)
        return mavlink.MAVLink_global_position_int_message(
            t_ms,
            round(lat * 1e7),
            round(lon * 1e7),
            int((v.home_alt_msl_m + b.up_m) * 1000),
            int(b.up_m * 1000),
            int(b.vn_m_s * 100),
            int(b.ve_m_s * 100),
            int(-b.vu_m_s * 100),
            int(b.heading_deg() * 100),
        )
    if msg_id == SIMSTATE:  # where the copter really is: its estimate (the body) off by the true offset
        dn, de = v.true_offset_m
        lat, lon = v.geo.to_latlon(b.north_m + dn, b.east_m + de)
        yaw = math.radians(b.heading_deg())
        lat_e7, lon_e7 = round(lat * 1e7), round(lon * 1e7)
        return mavlink.MAVLink_simstate_message(0.0, 0.0, yaw, 0.0, 0.0, -9.81, 0.0, 0.0, 0.0, lat_e7, lon_e7)
    if msg_id == LOCAL_POSITION_NED:
        return mavlink.MAVLink_local_position_ned_message(
            t_ms, b.north_m, b.east_m, -b.up_m, b.vn_m_s, b.ve_m_s, -b.vu_m_s
        )
    if msg_id == SYS_STATUS:
        present, enabled, healthy = (_GEOFENCE if bit else 0 for bit in v.geofence)
        health = _SENSORS | (_PREARM_CHECK if v.prearm_ok else 0) | healthy
        return mavlink.MAVLink_sys_status_message(
            _SENSORS | _PREARM_CHECK | present,
            _SENSORS | _PREARM_CHECK | enabled,
            health,
            200,
            int(_volts(v) * 1000),
            _current_ca(v),
            int(v.battery_pct),
            0,
            0,
            0,
            0,
            0,
            0,
        )
    if msg_id == MISSION_CURRENT:
        return mavlink.MAVLink_mission_current_message(v.current_seq, v.mission_count)
    if msg_id == GPS_RAW_INT:
        lat, lon = v.geo.to_latlon(b.north_m, b.east_m) if v.has_position else (0.0, 0.0)
        sats = 10 if v.gps_fix_type else 0
        return mavlink.MAVLink_gps_raw_int_message(
            t_ms * 1000,
            v.gps_fix_type,
            round(lat * 1e7),
            round(lon * 1e7),
            int(v.home_alt_msl_m * 1000),
            121,
            65535,
            int(math.hypot(b.vn_m_s, b.ve_m_s) * 100),
            int(b.heading_deg() * 100),
            sats,
        )
    if msg_id == ATTITUDE:
        return mavlink.MAVLink_attitude_message(t_ms, 0.0, 0.0, math.radians(b.heading_deg()), 0.0, 0.0, 0.0)
    if msg_id == VFR_HUD:
        speed = math.hypot(b.vn_m_s, b.ve_m_s)
        throttle = 39 if v.armed else 0  # SITL copter.parm: MOT_THST_HOVER 0.39
        return mavlink.MAVLink_vfr_hud_message(
            speed, speed, int(b.heading_deg()), throttle, v.home_alt_msl_m + b.up_m, b.vu_m_s
        )
    if msg_id == BATTERY_STATUS:
        cells = [int(_volts(v) * 1000)] + [65535] * 9
        return mavlink.MAVLink_battery_status_message(0, 0, 3, 32767, cells, _current_ca(v), -1, -1, int(v.battery_pct))
    if msg_id == EKF_STATUS_REPORT:
        return mavlink.MAVLink_ekf_status_report_message(v.ekf_flags, 0.01, 0.01, 0.01, 0.0, 0.0)
    raise ValueError(f"no stream for message id {msg_id}")


def _volts(v: Source) -> float:
    return 10.5 + 2.1 * v.battery_pct / 100


def _current_ca(v: Source) -> int:
    return 1500 if v.armed else 50
