"""Telemetry into a typed vehicle state, per (sysid, compid), for every vehicle on a link.

`Tracker.handle(msg, now)` dispatches on the message type through one table; `state(sysid)`
returns a frozen `VehicleState` snapshot. Link liveness comes from the embedded `LinkMonitor`.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

from mavlink_io.codec import Message
from mavlink_io.enums import MavModeFlag, MavType
from mavlink_io.firmware import Autopilot, firmware_for
from mavlink_io.heartbeat import LinkEvent, LinkMonitor


@dataclass(frozen=True)
class StatusText:
    severity: int
    text: str
    at_s: float


@dataclass(frozen=True)
class VehicleState:
    sysid: int
    compid: int
    firmware: str
    autopilot: int
    vehicle_type: int
    mode: str
    base_mode: int
    custom_mode: int
    armed: bool
    system_status: int
    link_ok: bool
    last_heartbeat_s: float | None
    heartbeat_age_s: float | None
    lat_deg: float | None
    lon_deg: float | None
    alt_msl_m: float | None
    alt_rel_m: float | None
    heading_deg: float | None
    vn_m_s: float | None
    ve_m_s: float | None
    vd_m_s: float | None
    local_north_m: float | None
    local_east_m: float | None
    local_down_m: float | None
    battery_voltage_v: float | None
    battery_current_a: float | None
    battery_remaining_pct: int | None
    home_lat_deg: float | None
    home_lon_deg: float | None
    home_alt_msl_m: float | None
    mission_seq: int | None
    mission_total: int | None
    items_reached: tuple[int, ...]
    statustexts: tuple[StatusText, ...]
    signed: bool
    # readiness: GPS_RAW_INT fix_type, EKF_STATUS_REPORT flags, SYS_STATUS's pre-arm check bit
    # (None: not reported; ArduPilot's bit follows the checks of the current mode)
    gps_fix_type: int | None = None
    ekf_flags: int | None = None
    prearm_ok: bool | None = None


class _Track:
    """Mutable per-vehicle record behind the snapshots (kept cheap to update)."""

    __slots__ = (
        "sysid",
        "compid",
        "firmware",
        "autopilot",
        "vehicle_type",
        "base_mode",
        "custom_mode",
        "system_status",
        "lat_e7",
        "lon_e7",
        "alt_mm",
        "rel_mm",
        "hdg_cdeg",
        "vx",
        "vy",
        "vz",
        "local",
        "volt_mv",
        "curr_ca",
        "remaining",
        "home",
        "mission_seq",
        "mission_total",
        "reached",
        "texts",
        "signed",
        "has_heartbeat",
        "gps_fix",
        "ekf_flags",
        "prearm_ok",
    )

    def __init__(self, sysid: int, compid: int):
        self.sysid, self.compid = sysid, compid
        self.firmware: Autopilot = firmware_for(0)
        self.autopilot = self.vehicle_type = self.base_mode = self.custom_mode = self.system_status = 0
        self.lat_e7 = self.lon_e7 = self.alt_mm = self.rel_mm = self.hdg_cdeg = None
        self.vx = self.vy = self.vz = None
        self.local: tuple[float, float, float] | None = None
        self.volt_mv: int | None = None
        self.curr_ca: int | None = None
        self.remaining: int | None = None
        self.home: tuple[int, int, int] | None = None
        self.mission_seq: int | None = None
        self.mission_total: int | None = None
        self.reached: list[int] = []
        self.texts: list[StatusText] = []
        self.signed = False
        self.has_heartbeat = False
        self.gps_fix: int | None = None
        self.ekf_flags: int | None = None
        self.prearm_ok: bool | None = None


def _heartbeat(t: _Track, m: Message, now: float) -> None:
    if not t.has_heartbeat or m.autopilot != t.autopilot:
        t.firmware = firmware_for(m.autopilot)
    t.has_heartbeat = True
    t.autopilot, t.vehicle_type = m.autopilot, m.type
    t.base_mode, t.custom_mode, t.system_status = m.base_mode, m.custom_mode, m.system_status


def _global_position(t: _Track, m: Message, now: float) -> None:
    if m.lat == 0 and m.lon == 0:  # ArduPilot before its first GPS fix: no position yet
        return
    t.lat_e7, t.lon_e7, t.alt_mm, t.rel_mm = m.lat, m.lon, m.alt, m.relative_alt
    t.vx, t.vy, t.vz, t.hdg_cdeg = m.vx, m.vy, m.vz, m.hdg


def _local_position(t: _Track, m: Message, now: float) -> None:
    t.local = (m.x, m.y, m.z)


_PREARM_CHECK = 0x10000000  # MAV_SYS_STATUS_PREARM_CHECK


def _sys_status(t: _Track, m: Message, now: float) -> None:
    t.volt_mv, t.curr_ca, t.remaining = m.voltage_battery, m.current_battery, m.battery_remaining
    if m.onboard_control_sensors_present & _PREARM_CHECK:
        t.prearm_ok = bool(m.onboard_control_sensors_health & _PREARM_CHECK)


def _gps_raw(t: _Track, m: Message, now: float) -> None:
    t.gps_fix = m.fix_type


def _ekf_status(t: _Track, m: Message, now: float) -> None:
    t.ekf_flags = m.flags


def _battery_status(t: _Track, m: Message, now: float) -> None:
    if m.id == 0:
        t.curr_ca, t.remaining = m.current_battery, m.battery_remaining
        cells = [v for v in m.voltages if v != 65535]
        if cells:
            t.volt_mv = sum(cells)


def _home_position(t: _Track, m: Message, now: float) -> None:
    t.home = (m.latitude, m.longitude, m.altitude)


def _mission_current(t: _Track, m: Message, now: float) -> None:
    t.mission_seq = m.seq
    total = getattr(m, "total", 0)
    if total and total != 65535:
        t.mission_total = total


def _item_reached(t: _Track, m: Message, now: float) -> None:
    t.reached.append(m.seq)
    if len(t.reached) > 1000:
        del t.reached[:500]


def _statustext(t: _Track, m: Message, now: float) -> None:
    text = m.text if isinstance(m.text, str) else m.text.decode("utf-8", "replace")
    t.texts.append(StatusText(m.severity, text, now))
    if len(t.texts) > 200:
        del t.texts[:100]


_HANDLERS = {
    "HEARTBEAT": _heartbeat,
    "GLOBAL_POSITION_INT": _global_position,
    "LOCAL_POSITION_NED": _local_position,
    "SYS_STATUS": _sys_status,
    "GPS_RAW_INT": _gps_raw,
    "EKF_STATUS_REPORT": _ekf_status,
    "BATTERY_STATUS": _battery_status,
    "HOME_POSITION": _home_position,
    "MISSION_CURRENT": _mission_current,
    "MISSION_ITEM_REACHED": _item_reached,
    "STATUSTEXT": _statustext,
}
# Types we deliberately do not track here (the mission and command machines consume them).
IGNORED = frozenset(
    {
        "MISSION_ACK",
        "MISSION_COUNT",
        "MISSION_ITEM",
        "MISSION_ITEM_INT",
        "MISSION_REQUEST",
        "MISSION_REQUEST_INT",
        "COMMAND_ACK",
        "COMMAND_LONG",
        "COMMAND_INT",
        "ATTITUDE",
        "VFR_HUD",
        "PARAM_VALUE",
        "TIMESYNC",
        "SYSTEM_TIME",
        "RADIO_STATUS",
    }
)


def _opt(v, scale):
    return None if v is None else v * scale


class Tracker:
    """Vehicle state of every non-GCS system heard on one link."""

    def __init__(self, link_timeout_s: float = 3.5):
        self.link = LinkMonitor(link_timeout_s)
        self._tracks: dict[tuple[int, int], _Track] = {}

    def handle(self, msg: Message, now: float, origin: Hashable = None) -> None:
        handler = _HANDLERS.get(msg._type)
        if handler is None:
            return
        h = msg._header
        key = (h.srcSystem, h.srcComponent)
        track = self._tracks.get(key)
        if track is None:
            if msg._type != "HEARTBEAT" or msg.type == MavType.GCS:
                return
            track = self._tracks[key] = _Track(*key)
        if msg._type == "HEARTBEAT":
            self.link.handle(msg, now, origin)
        track.signed = msg._signed
        handler(track, msg, now)

    def poll(self, now: float) -> list[Message]:
        return self.link.poll(now)

    def next_deadline(self) -> float | None:
        return self.link.next_deadline()

    def events(self) -> list[LinkEvent]:
        return self.link.events()

    def systems(self) -> list[tuple[int, int]]:
        return sorted(self._tracks)

    def firmware(self, sysid: int, compid: int = 1) -> Autopilot:
        track = self._tracks.get((sysid, compid))
        return track.firmware if track else firmware_for(0)

    def state(self, sysid: int, compid: int = 1, now: float | None = None) -> VehicleState | None:
        t = self._tracks.get((sysid, compid))
        if t is None:
            return None
        last = self.link.last_heard_s(sysid, compid)
        local = t.local or (None, None, None)
        home = t.home or (None, None, None)
        return VehicleState(
            sysid=sysid,
            compid=compid,
            firmware=t.firmware.name,
            autopilot=t.autopilot,
            vehicle_type=t.vehicle_type,
            mode=t.firmware.mode_name(t.base_mode, t.custom_mode),
            base_mode=t.base_mode,
            custom_mode=t.custom_mode,
            armed=bool(t.base_mode & MavModeFlag.SAFETY_ARMED),
            system_status=t.system_status,
            link_ok=self.link.alive(sysid, compid),
            last_heartbeat_s=last,
            heartbeat_age_s=None if last is None or now is None else now - last,
            lat_deg=_opt(t.lat_e7, 1e-7),
            lon_deg=_opt(t.lon_e7, 1e-7),
            alt_msl_m=_opt(t.alt_mm, 1e-3),
            alt_rel_m=_opt(t.rel_mm, 1e-3),
            heading_deg=None if t.hdg_cdeg in (None, 65535) else t.hdg_cdeg / 100,
            vn_m_s=_opt(t.vx, 0.01),
            ve_m_s=_opt(t.vy, 0.01),
            vd_m_s=_opt(t.vz, 0.01),
            local_north_m=local[0],
            local_east_m=local[1],
            local_down_m=local[2],
            battery_voltage_v=None if t.volt_mv in (None, 65535) else t.volt_mv / 1000,
            battery_current_a=None if t.curr_ca in (None, -1) else t.curr_ca / 100,
            battery_remaining_pct=None if t.remaining in (None, -1) else t.remaining,
            home_lat_deg=_opt(home[0], 1e-7),
            home_lon_deg=_opt(home[1], 1e-7),
            home_alt_msl_m=_opt(home[2], 1e-3),
            mission_seq=t.mission_seq,
            mission_total=t.mission_total,
            items_reached=tuple(t.reached),
            statustexts=tuple(t.texts),
            signed=t.signed,
            gps_fix_type=t.gps_fix,
            ekf_flags=t.ekf_flags,
            prearm_ok=t.prearm_ok,
        )
