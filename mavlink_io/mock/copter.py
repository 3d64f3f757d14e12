"""`MockCopter`: a simulated ArduCopter speaking MAVLink, a sans-IO machine like the others.

`handle(msg, now)` takes decoded messages; `poll(now)` advances the flight to `now` (in
`tick_s` steps) and returns what the vehicle sends (polled late, every streamed sample that fell
due meanwhile, each as of its own tick); `next_deadline()` says when to poll again.
Behaviour ground stations notice (see `CopterConfig`): 1 Hz heartbeat with ArduCopter custom
modes (GUIDED, AUTO, LOITER, RTL, LAND), streamed GLOBAL_POSITION_INT, LOCAL_POSITION_NED,
SYS_STATUS and MISSION_CURRENT (SET_MESSAGE_INTERVAL / REQUEST_DATA_STREAM change the rates),
arming refused with "PreArm: Need Position Estimate" until the estimate is ready, auto-disarm
on the ground, missions flown kinematically with MISSION_ITEM_REACHED per item.
Faults: `stop_heartbeats`, `reboot`, `refuse_missions`, `battery_failsafe`; link faults are
the transport's (see `memory.LossyWire` and `runner`).

`CopterConfig.px4()` speaks PX4 instead: autopilot PX4, main/sub modes on the wire (AUTO.MISSION,
AUTO.LOITER, AUTO.RTL, AUTO.LAND, and OFFBOARD for what ArduCopter calls GUIDED), item 0 a real
item, _INT requests and atomic uploads.

Mission items: with `item0_is_home` (ArduPilot) item 0 is home and flying starts at item 1. DO_* items
take effect and are reached at once. NAV_LOITER_UNLIM is reported reached on arrival and holds
until the current item is moved past it (DO_SET_MISSION_CURRENT or MISSION_SET_CURRENT).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from mavlink_io.codec import Message, mavlink
from mavlink_io.command import Command, CommandServer
from mavlink_io.enums import CopterMode, MavModeFlag, MavResult, MavSeverity, MavState, MavType
from mavlink_io.heartbeat import HeartbeatEmitter
from mavlink_io.mission import MissionServer, ServerQuirks
from mavlink_io.mission_item import MavCmd, MissionItem, MissionType
from mavlink_io.mock.flavours import FLAVOURS
from mavlink_io.mock.flight import Body, Geo

# Default stream rates (Hz) by message id.
DEFAULT_RATES_HZ = {
    33: 4.0,  # GLOBAL_POSITION_INT
    32: 4.0,  # LOCAL_POSITION_NED
    1: 1.0,  # SYS_STATUS
    42: 1.0,  # MISSION_CURRENT
}
# REQUEST_DATA_STREAM stream ids -> message ids (0 = all).
_DATA_STREAMS = {2: (1, 42), 6: (33, 32)}
_ARMABLE = (CopterMode.GUIDED, CopterMode.LOITER, CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.POSHOLD)
_FORCE_DISARM = 21196


@dataclass(frozen=True)
class CopterConfig:
    """One mock vehicle. The realism switches default to ArduCopter's behaviour; `fast()` turns
    them off for quick tests."""

    sysid: int = 1
    compid: int = 1
    firmware: str = "ardupilot"  # or "px4": PX4 modes on the wire
    home_lat_deg: float = -35.363262
    home_lon_deg: float = 149.165237
    home_alt_msl_m: float = 584.0
    speed_m_s: float = 5.0
    climb_m_s: float = 2.5
    descent_m_s: float = 1.5
    land_speed_m_s: float = 0.5
    accept_radius_m: float = 0.3  # like sitl_configs (WP_RADIUS_M 0.3): indoor plans need it
    rtl_alt_m: float = 15.0
    tick_s: float = 0.1
    rates_hz: dict[int, float] = field(default_factory=lambda: dict(DEFAULT_RATES_HZ))
    battery_drain_pct_per_min: float = 2.0
    battery_failsafe_pct: int = 15
    # realism switches
    legacy_mission_requests: bool = True
    item0_is_home: bool = True
    drop_waypoint_param2: bool = True
    refuse_upload_after_boot_s: float = 1.0
    write_through_uploads: bool = True  # ArduPilot uploads are not atomic
    position_ready_after_s: float = 3.0
    auto_disarm_s: float = 10.0  # 0 disables
    allow_arming_in_auto: bool = True  # as with AUTO_OPTIONS bits 0 and 1 set
    set_current_command: bool = True  # False: DO_SET_MISSION_CURRENT answers UNSUPPORTED

    @classmethod
    def fast(cls, sysid: int = 1, **changes) -> CopterConfig:
        base: dict[str, Any] = dict(
            legacy_mission_requests=False,
            item0_is_home=False,
            drop_waypoint_param2=False,
            refuse_upload_after_boot_s=0.0,
            write_through_uploads=False,
            position_ready_after_s=0.0,
            auto_disarm_s=0.0,
        )
        base.update(changes)
        return cls(sysid=sysid, **base)

    @classmethod
    def px4(cls, sysid: int = 1, **changes) -> CopterConfig:
        """PX4's observable behaviour: item 0 is a real item, _INT requests, atomic uploads."""
        return cls.fast(sysid, **{"firmware": "px4", "position_ready_after_s": 3.0, **changes})


@dataclass
class _Nav:
    """Progress through the current mission item."""

    seq: int
    arrived: bool = False
    hold_until: float = 0.0  # set on arrival
    target: tuple[float, float, float] | None = None
    landing: bool = False


class MockCopter:
    def __init__(self, config: CopterConfig, now: float):
        self.config = config
        self.flavour = FLAVOURS[config.firmware]
        self.geo = Geo(config.home_lat_deg, config.home_lon_deg)
        self.heartbeat = HeartbeatEmitter(self._heartbeat_msg)
        quirks = ServerQuirks(
            config.legacy_mission_requests,
            config.item0_is_home,
            config.drop_waypoint_param2,
            config.refuse_upload_after_boot_s,
            config.write_through_uploads,
        )
        self.missions = MissionServer(
            config.sysid,
            config.compid,
            quirks=quirks,
            boot_s=now,
            home=self._home_item,
            set_current=self._set_current,
            on_change=self._mission_changed,
        )
        self.commands = CommandServer(config.sysid, config.compid, self._command)
        self._boot(now)

    # --- state ----------------------------------------------------------------------------

    def _boot(self, now: float) -> None:
        self.boot_s = now
        self.body = Body()
        self.armed = False
        self.landed = True
        self.mode = CopterMode.STABILIZE
        self.home_set = False
        self.battery_pct = 100.0
        self.speed_m_s = self.config.speed_m_s
        self.nav: _Nav | None = None
        self.current_seq = 0
        self.mission_complete = False
        self.hold_target: tuple[float, float, float] | None = None
        self._failsafe = False
        self._pending_reboot = False
        self._idle_since: float | None = None
        self._t = now
        self._next_tick = now
        self._rates = dict(self.config.rates_hz)
        self._stream_due = {mid: now for mid in self._rates}
        self._out: list[Message] = []

    @property
    def position_ready(self) -> bool:
        return self._t - self.boot_s >= self.config.position_ready_after_s

    def _text(self, text: str, severity: int = MavSeverity.INFO) -> None:
        self._out.append(mavlink.MAVLink_statustext_message(severity, text.encode()[:50]))

    def _home_item(self) -> tuple[int, int, float]:
        if not self.home_set:
            return (0, 0, 0.0)
        c = self.config
        return (round(c.home_lat_deg * 1e7), round(c.home_lon_deg * 1e7), c.home_alt_msl_m)

    @property
    def mission(self) -> list[MissionItem]:
        return self.missions.items(MissionType.MISSION)

    # --- faults -----------------------------------------------------------------------------

    def stop_heartbeats(self) -> None:
        self.heartbeat.enabled = False

    def resume_heartbeats(self) -> None:
        self.heartbeat.enabled = True

    def refuse_missions(self, refuse: bool = True) -> None:
        self.missions.refuse_uploads = refuse

    def reboot(self, now: float) -> None:
        """Power cycle: disarmed on the ground at home, mission kept, transfers forgotten."""
        self.missions.reset(now)
        self._boot(now)

    def battery_failsafe(self, now: float) -> None:
        self.battery_pct = min(self.battery_pct, self.config.battery_failsafe_pct - 1)

    # --- incoming ---------------------------------------------------------------------------

    def handle(self, msg: Message, now: float) -> None:
        self.missions.handle(msg, now)
        self.commands.handle(msg, now)
        handler = _MESSAGE_TABLE.get(msg._type)
        if handler is not None and getattr(msg, "target_system", self.config.sysid) == self.config.sysid:
            handler(self, msg, now)

    def _on_set_mode(self, msg: Message, now: float) -> None:
        mode = self.flavour.mode_from(msg.custom_mode)
        if mode is not None:
            self._change_mode(mode, now)

    def _on_request_data_stream(self, msg: Message, now: float) -> None:
        ids = _DATA_STREAMS.get(msg.req_stream_id, tuple(DEFAULT_RATES_HZ) if msg.req_stream_id == 0 else ())
        for mid in ids:
            self._set_rate(mid, msg.req_message_rate if msg.start_stop else 0.0, now)

    def _on_position_target(self, msg: Message, now: float) -> None:
        if self.mode == CopterMode.GUIDED and self.armed and not self.landed:
            n, e = self.geo.to_ne(msg.lat_int / 1e7, msg.lon_int / 1e7)
            self.hold_target = (n, e, msg.alt)

    def _set_rate(self, msg_id: int, hz: float, now: float) -> None:
        if hz > 0:
            self._rates[msg_id] = hz
            self._stream_due[msg_id] = now
        else:
            self._rates.pop(msg_id, None)
            self._stream_due.pop(msg_id, None)

    # --- commands ---------------------------------------------------------------------------

    def _command(self, cmd: Command, now: float) -> int:
        handler = _COMMAND_TABLE.get(cmd.command)
        if handler is None:
            return MavResult.UNSUPPORTED
        return handler(self, cmd, now)

    def _cmd_arm(self, cmd: Command, now: float) -> int:
        if cmd.params[0] == 0:
            if not self.landed and cmd.params[1] != _FORCE_DISARM:
                self._text("Disarm: not landed", MavSeverity.WARNING)
                return MavResult.FAILED
            self._disarm("Disarming motors")
            return MavResult.ACCEPTED
        if self.armed:
            return MavResult.ACCEPTED
        if not self.position_ready:
            self._text(self.flavour.prearm_text, MavSeverity.CRITICAL)
            return MavResult.FAILED
        if self.mode not in _ARMABLE and not (self.mode == CopterMode.AUTO and self.config.allow_arming_in_auto):
            self._text("Arm: Mode not armable", MavSeverity.CRITICAL)
            return MavResult.FAILED
        self.armed = True
        self._idle_since = now
        self._text("Arming motors")
        if self.mode == CopterMode.AUTO:
            self._start_mission(now)
        return MavResult.ACCEPTED

    def _cmd_set_mode(self, cmd: Command, now: float) -> int:
        mode = self.flavour.mode_from(int(cmd.params[1]))
        return MavResult.DENIED if mode is None else self._change_mode(mode, now)

    def _cmd_takeoff(self, cmd: Command, now: float) -> int:
        if self.mode != CopterMode.GUIDED or not self.armed or not self.landed:
            return MavResult.FAILED
        self.landed = False
        self.hold_target = (self.body.north_m, self.body.east_m, cmd.params[6])
        return MavResult.ACCEPTED

    def _cmd_set_current(self, cmd: Command, now: float) -> int:
        if not self.config.set_current_command:
            return MavResult.UNSUPPORTED
        return MavResult.ACCEPTED if self._set_current(int(cmd.params[0])) else MavResult.DENIED

    def _cmd_mission_start(self, cmd: Command, now: float) -> int:
        if self.mode != CopterMode.AUTO or not self.armed:
            return MavResult.DENIED
        first = int(cmd.params[0])
        self._start_mission(now, first if first > 0 else None)
        return MavResult.ACCEPTED

    def _cmd_message_interval(self, cmd: Command, now: float) -> int:
        msg_id, interval_us = int(cmd.params[0]), cmd.params[1]
        if msg_id not in DEFAULT_RATES_HZ:
            return MavResult.UNSUPPORTED
        if interval_us == 0:
            hz = DEFAULT_RATES_HZ.get(msg_id, 0.0)
        else:
            hz = 0.0 if interval_us < 0 else 1e6 / interval_us
        self._set_rate(msg_id, hz, now)
        return MavResult.ACCEPTED

    def _cmd_request_message(self, cmd: Command, now: float) -> int:
        if int(cmd.params[0]) == 242:  # HOME_POSITION
            if not self.home_set:
                return MavResult.FAILED
            self._send_home()
            return MavResult.ACCEPTED
        if int(cmd.params[0]) in DEFAULT_RATES_HZ:
            self._out.append(self._stream_msg(int(cmd.params[0])))
            return MavResult.ACCEPTED
        return MavResult.UNSUPPORTED

    def _send_home(self) -> None:
        lat, lon, alt = self._home_item()
        self._out.append(
            mavlink.MAVLink_home_position_message(lat, lon, int(alt * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)
        )

    def _cmd_reboot(self, cmd: Command, now: float) -> int:
        if self.armed:
            return MavResult.DENIED
        self._pending_reboot = True
        return MavResult.ACCEPTED

    # --- modes and mission ------------------------------------------------------------------

    def _change_mode(self, mode: CopterMode, now: float) -> int:
        if mode not in (
            CopterMode.GUIDED,
            CopterMode.AUTO,
            CopterMode.LOITER,
            CopterMode.BRAKE,
            CopterMode.RTL,
            CopterMode.LAND,
            CopterMode.STABILIZE,
        ):
            return MavResult.UNSUPPORTED
        if mode == CopterMode.AUTO and len(self.mission) <= (1 if self.config.item0_is_home else 0):
            self._text("Mission empty", MavSeverity.WARNING)
            return MavResult.FAILED
        self.mode = mode
        self.hold_target = (self.body.north_m, self.body.east_m, self.body.up_m)
        self.nav = None
        if mode == CopterMode.AUTO and self.armed:
            self._start_mission(now)
        return MavResult.ACCEPTED

    def _first_item(self) -> int:
        return 1 if self.config.item0_is_home else 0

    def _start_mission(self, now: float, seq: int | None = None) -> None:
        """Resumes at the current item, or restarts a completed mission from its first item."""
        if seq is None:
            seq = self._first_item() if self.mission_complete else max(self.current_seq, self._first_item())
        self.mission_complete = False
        self._begin_item(seq, now)

    def _begin_item(self, seq: int, now: float) -> None:
        self.current_seq = seq
        self._out.append(self._stream_msg(42))
        self.nav = _Nav(seq) if self.mode == CopterMode.AUTO and self.armed else None

    def _set_current(self, seq: int) -> bool:
        if not 0 <= seq < len(self.mission):
            return False
        self._begin_item(max(seq, self._first_item()), self._t)
        return True

    def _mission_changed(self, mission_type: int) -> None:
        if mission_type == MissionType.MISSION and self.current_seq >= len(self.mission):
            self.current_seq = 0
            self.nav = None

    def _reached(self, seq: int) -> None:
        self._out.append(mavlink.MAVLink_mission_item_reached_message(seq))

    def _complete(self) -> None:
        self.nav = None
        self.mission_complete = True

    def _disarm(self, text: str) -> None:
        self.armed = False
        self.body.hold()
        self._text(text)

    def _touchdown(self, now: float) -> None:
        self.body.up_m = 0.0
        self.body.hold()
        self.landed = True
        self._disarm("Land complete, disarming")
        if self.mode in (CopterMode.LAND, CopterMode.RTL):
            self.nav = None

    # --- flight -----------------------------------------------------------------------------

    def _step(self, dt: float, now: float) -> None:
        c = self.config
        self._t = now
        if not self.home_set and self.position_ready:
            self.home_set = True
            self._send_home()
        if self._pending_reboot:
            self._pending_reboot = False
            self.reboot(now)
            return
        if self.armed:
            self.battery_pct = max(0.0, self.battery_pct - c.battery_drain_pct_per_min * dt / 60)
            if not self._failsafe and self.battery_pct < c.battery_failsafe_pct:
                self._failsafe = True
                self._text("Battery Failsafe", MavSeverity.CRITICAL)
                if not self.landed:
                    self._change_mode(CopterMode.RTL, now)
        if not self.armed:
            self.body.hold()
            return
        if self.landed and self.nav is None and (self.hold_target is None or self.hold_target[2] <= 0):
            if c.auto_disarm_s and self._idle_since is not None and now - self._idle_since >= c.auto_disarm_s:
                self._disarm("Disarming motors")
            return
        self._idle_since = now
        if self.mode == CopterMode.AUTO and self.nav is not None:
            self._fly_mission(dt, now)
        elif self.mode == CopterMode.RTL:
            self._fly_rtl(dt, now)
        elif self.mode == CopterMode.LAND:
            self._fly_land(dt, now, (self.body.north_m, self.body.east_m))
        elif self.hold_target is not None:
            self.landed = False
            self.body.move_toward(self.hold_target, self.speed_m_s, c.climb_m_s, c.descent_m_s, dt)

    def _fly_land(self, dt: float, now: float, at_ne: tuple[float, float]) -> bool:
        """Descends over `at_ne` (flying there first); True on touchdown."""
        c = self.config
        b = self.body
        if (b.north_m, b.east_m) != at_ne:
            b.move_toward((*at_ne, b.up_m), self.speed_m_s, c.climb_m_s, c.descent_m_s, dt)
            return False
        speed = c.land_speed_m_s if b.up_m < 10 else c.descent_m_s
        b.move_toward((*at_ne, 0.0), self.speed_m_s, c.climb_m_s, speed, dt)
        if b.up_m <= 0.0:
            self._touchdown(now)
            return True
        return False

    def _fly_rtl(self, dt: float, now: float) -> bool:
        c = self.config
        b = self.body
        if (b.north_m, b.east_m) != (0.0, 0.0):
            if b.up_m < c.rtl_alt_m - 0.01:
                b.move_toward((b.north_m, b.east_m, c.rtl_alt_m), self.speed_m_s, c.climb_m_s, c.descent_m_s, dt)
                return False
            b.move_toward((0.0, 0.0, max(b.up_m, c.rtl_alt_m)), self.speed_m_s, c.climb_m_s, c.descent_m_s, dt)
            return False
        return self._fly_land(dt, now, (0.0, 0.0))

    def _item_target(self, item: MissionItem) -> tuple[float, float, float]:
        if item.x == 0 and item.y == 0:
            n, e = self.body.north_m, self.body.east_m
        else:
            n, e = self.geo.to_ne(item.lat_deg, item.lon_deg)
        return (n, e, item.z)

    def _advance(self, now: float) -> None:
        nav = self.nav
        assert nav is not None  # only called while flying a mission item
        nxt = nav.seq + 1
        if nxt < len(self.mission):
            self._begin_item(nxt, now)
        else:  # mission complete: stop at the last target and loiter there
            self._complete()
            self.hold_target = nav.target or (self.body.north_m, self.body.east_m, self.body.up_m)

    def _fly_mission(self, dt: float, now: float) -> None:
        c = self.config
        nav = self.nav
        assert nav is not None  # only called while flying a mission item
        items = self.mission
        if nav.seq >= len(items):
            self._complete()
            return
        item = items[nav.seq]
        cmd = item.command
        b = self.body
        if cmd == MavCmd.DO_CHANGE_SPEED:
            if item.param2 > 0:
                self.speed_m_s = item.param2
            self._reached(nav.seq)
            return self._advance(now)
        if cmd == MavCmd.NAV_TAKEOFF:
            self.landed = False
            b.move_toward((b.north_m, b.east_m, item.z), self.speed_m_s, c.climb_m_s, c.descent_m_s, dt)
            if b.up_m >= item.z - 0.05:
                self._reached(nav.seq)
                self._advance(now)
            return
        if cmd == MavCmd.NAV_RETURN_TO_LAUNCH:
            if self._fly_rtl(dt, now):
                self._reached(nav.seq)
                self._complete()
            return
        if cmd == MavCmd.NAV_LAND:
            if nav.target is None:
                nav.target = self._item_target(item)
            if self._fly_land(dt, now, nav.target[:2]):
                self._reached(nav.seq)
                self._complete()
            return
        if not (MavCmd.NAV_WAYPOINT <= cmd <= MavCmd.NAV_TAKEOFF):
            self._reached(nav.seq)  # other DO_ / CONDITION_ items: nothing to fly
            return self._advance(now)
        if nav.target is None:
            nav.target = self._item_target(item)
        if not nav.arrived:
            self.landed = False
            b.move_toward(nav.target, self.speed_m_s, c.climb_m_s, c.descent_m_s, dt)
            radius = item.param2 if cmd == MavCmd.NAV_WAYPOINT and item.param2 > 0 else c.accept_radius_m
            if b.distance_to(nav.target) > radius:
                return
            nav.arrived = True
            if cmd == MavCmd.NAV_LOITER_UNLIM:
                self._reached(nav.seq)
            hold = item.param1 if cmd in (MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_TIME) else 0.0
            nav.hold_until = now + hold
        b.move_toward(nav.target, self.speed_m_s, c.climb_m_s, c.descent_m_s, dt)
        if cmd == MavCmd.NAV_LOITER_UNLIM or now < nav.hold_until:
            return
        self._reached(nav.seq)
        self._advance(now)

    # --- outgoing ---------------------------------------------------------------------------

    def _heartbeat_msg(self) -> Message:
        base = MavModeFlag.CUSTOM_MODE_ENABLED | MavModeFlag.STABILIZE_ENABLED
        if self.mode in (
            CopterMode.GUIDED,
            CopterMode.AUTO,
            CopterMode.RTL,
            CopterMode.LAND,
            CopterMode.LOITER,
            CopterMode.BRAKE,
        ):
            base |= MavModeFlag.GUIDED_ENABLED
        if self.mode == CopterMode.AUTO:
            base |= MavModeFlag.AUTO_ENABLED
        if self.armed:
            base |= MavModeFlag.SAFETY_ARMED
        if self._failsafe:
            status = MavState.CRITICAL
        elif self.armed:
            status = MavState.ACTIVE
        else:
            status = MavState.STANDBY if self.position_ready else MavState.BOOT
        return mavlink.MAVLink_heartbeat_message(
            MavType.QUADROTOR, self.flavour.autopilot, int(base), self.flavour.custom_mode(self.mode), int(status), 3
        )

    def _stream_msg(self, msg_id: int) -> Message:
        c = self.config
        b = self.body
        t_ms = int((self._t - self.boot_s) * 1000) & 0xFFFFFFFF
        if msg_id == 33:
            lat, lon = self.geo.to_latlon(b.north_m, b.east_m)
            return mavlink.MAVLink_global_position_int_message(
                t_ms,
                round(lat * 1e7),
                round(lon * 1e7),
                int((c.home_alt_msl_m + b.up_m) * 1000),
                int(b.up_m * 1000),
                int(b.vn_m_s * 100),
                int(b.ve_m_s * 100),
                int(-b.vu_m_s * 100),
                int(b.heading_deg() * 100),
            )
        if msg_id == 32:
            return mavlink.MAVLink_local_position_ned_message(
                t_ms, b.north_m, b.east_m, -b.up_m, b.vn_m_s, b.ve_m_s, -b.vu_m_s
            )
        if msg_id == 1:
            volts = 10.5 + 2.1 * self.battery_pct / 100
            current = 1500 if self.armed else 50
            return mavlink.MAVLink_sys_status_message(
                0x20000F, 0x20000F, 0x20000F, 200, int(volts * 1000), current, int(self.battery_pct), 0, 0, 0, 0, 0, 0
            )
        if msg_id == 42:
            total = len(self.mission)
            return mavlink.MAVLink_mission_current_message(self.current_seq, total)
        raise ValueError(f"no stream for message id {msg_id}")

    def poll(self, now: float) -> list[Message]:
        streamed: list[Message] = []
        while self._next_tick <= now:
            self._step(self.config.tick_s, self._next_tick)
            self._next_tick += self.config.tick_s
            if self._next_tick <= now:  # polled late: the samples due by this tick, as they were then
                streamed += self._streams_due(self._t)
        self._t = now
        out = self.heartbeat.poll(now) + self.missions.poll(now) + self.commands.poll(now)
        out += streamed + self._streams_due(now) + self._out
        self._out = []
        return out

    def _streams_due(self, t: float) -> list[Message]:
        """The streamed messages due by `t` (at most one of each: the state changes by ticks),
        reading the state now."""
        out = []
        for mid, due in list(self._stream_due.items()):
            if t >= due:
                out.append(self._stream_msg(mid))
                self._stream_due[mid] = max(due + 1.0 / self._rates[mid], t)
        return out

    def next_deadline(self) -> float | None:
        if self._out:
            return float("-inf")
        times = [self._next_tick, *self._stream_due.values()]
        for m in (self.heartbeat, self.missions, self.commands):
            t = m.next_deadline()
            if t is not None:
                times.append(t)
        return min(times)


_MESSAGE_TABLE = {
    "SET_MODE": MockCopter._on_set_mode,
    "REQUEST_DATA_STREAM": MockCopter._on_request_data_stream,
    "SET_POSITION_TARGET_GLOBAL_INT": MockCopter._on_position_target,
}
_COMMAND_TABLE: dict[int, Callable[[MockCopter, Command, float], int]] = {
    MavCmd.COMPONENT_ARM_DISARM: MockCopter._cmd_arm,
    MavCmd.DO_SET_MODE: MockCopter._cmd_set_mode,
    MavCmd.NAV_TAKEOFF: MockCopter._cmd_takeoff,
    MavCmd.DO_SET_MISSION_CURRENT: MockCopter._cmd_set_current,
    MavCmd.MISSION_START: MockCopter._cmd_mission_start,
    MavCmd.SET_MESSAGE_INTERVAL: MockCopter._cmd_message_interval,
    MavCmd.REQUEST_MESSAGE: MockCopter._cmd_request_message,
    MavCmd.PREFLIGHT_REBOOT_SHUTDOWN: MockCopter._cmd_reboot,
}
