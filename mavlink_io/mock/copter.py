"""`MockCopter`: a simulated ArduCopter speaking MAVLink, a sans-IO machine like the others.

`handle(msg, now)` takes decoded messages; `poll(now)` advances the flight to `now` (in
`tick_s` steps) and returns what the vehicle sends (polled late, every streamed sample that fell
due meanwhile, each as of its own tick); `next_deadline()` says when to poll again. A vehicle
with several ports (`channels`, like SITL's SERIAL0..2) takes `channel=k` in all three: stream
requests apply to the port they came in on, everything else goes out on every port.
Behaviour ground stations notice (see `CopterConfig`; each default is what ArduCopter 4.8 SITL
was seen to do): 1 Hz heartbeat with ArduCopter custom modes (GUIDED, AUTO, LOITER, BRAKE, RTL,
LAND); nothing streamed until asked on that port (SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM;
`mock.streams`: SYS_STATUS, GPS_RAW_INT, ATTITUDE, GLOBAL_POSITION_INT, LOCAL_POSITION_NED,
MISSION_CURRENT, VFR_HUD, BATTERY_STATUS, EKF_STATUS_REPORT); a boot warm-up (`mock.warmup`)
during which arming is refused with the failing check ("Arm: Need Position Estimate"),
reported every 30 s and on MAV_CMD_RUN_PREARM_CHECKS ("PreArm: ..."); LOITER, a pilot mode,
descends without RC, BRAKE holds; auto-disarm on the ground; missions flown kinematically
with MISSION_ITEM_REACHED per item, except NAV_TAKEOFF and NAV_LOITER_UNLIM (never completes).
Faults: `stop_heartbeats`, `reboot`, `refuse_missions`, `battery_failsafe` (the action
BATT_FS_LOW_ACT says: SITL's 0 none, the launcher's 1 land, 2 RTL); link faults are the
transport's (see `memory.LossyWire` and `runner`).

Geofence, as ArduCopter 4.8 SITL showed it: polygons uploaded as MAV_MISSION_TYPE_FENCE (the
mission server checks them as AC_PolyFence_loader does, 70 items at most); with FENCE_ENABLE 1
and FENCE_TYPE's polygon bit, leaving an inclusion or entering an exclusion is a breach:
FENCE_STATUS (breach count, type 3 boundary), in the air "Polygon fence breached" (NOTICE) and
the mode FENCE_ACTION says (1 RTL, 2 land, 4 brake), SYS_STATUS's geofence bit unhealthy until
back inside.

`CopterConfig.px4()` with `mock.px4.Px4Copter` (the subclass `mock.px4.make_copter` picks for it)
is PX4 instead: main/sub modes on the wire, item 0 a real item, atomic uploads, PX4's take-off,
reposition, mission check, streams and failsafes (see that module).

Mission items: with `item0_is_home` (ArduPilot) item 0 is home and flying starts at item 1. DO_* items
take effect and are reached at once. NAV_LOITER_UNLIM holds until the current item is moved past
it (DO_SET_MISSION_CURRENT or MISSION_SET_CURRENT); with `reached_on_arrival` (`fast()`) it is
reported reached on arrival, and NAV_TAKEOFF when done.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from mavlink_io.codec import Message, mavlink
from mavlink_io.command import Command, CommandServer
from mavlink_io.enums import CopterMode, MavModeFlag, MavParamType, MavResult, MavSeverity, MavState, MavType
from mavlink_io.heartbeat import HeartbeatEmitter
from mavlink_io.mission import MissionServer, ServerQuirks
from mavlink_io.mission_item import MavCmd, MissionItem, MissionType
from mavlink_io.mock.config import CopterConfig
from mavlink_io.mock.flavours import FLAVOURS, ArduCopterFlavour
from mavlink_io.mock.flight import Body, Geo
from mavlink_io.mock.streams import DATA_STREAMS, MISSION_CURRENT, STREAMED_HZ, ChannelStreams, telemetry
from mavlink_io.mock.warmup import Warmup
from mavlink_io.params import ParamServer

_ARMABLE = (CopterMode.GUIDED, CopterMode.LOITER, CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.POSHOLD)
_FORCE_DISARM = 21196


@dataclass
class _Nav:
    """Progress through the current mission item."""

    seq: int
    arrived: bool = False
    hold_until: float = 0.0  # set on arrival
    target: tuple[float, float, float] | None = None
    landing: bool = False


# BATT_FS_LOW_ACT: 1 land, 2 RTL, 7 brake or land (SmartRTL and terminate are not modelled).
_BATTERY_ACTIONS = {1: CopterMode.LAND, 2: CopterMode.RTL, 7: CopterMode.BRAKE}
# FENCE_ACTION (AC_Fence::Action): RTL_AND_LAND, ALWAYS_LAND, BRAKE (or land); SmartRTL not modelled
_FENCE_ACTIONS = {1: CopterMode.RTL, 2: CopterMode.LAND, 4: CopterMode.BRAKE}
_POLYGON_FENCE = 4  # FENCE_TYPE bit
_FENCE_BREACH_BOUNDARY = 3


def _inside(ring: list[tuple[float, float]], p: tuple[float, float]) -> bool:
    """Whether `p` is inside the polygon `ring` (even-odd rule)."""
    x, y = p
    inside = False
    for (x1, y1), (x2, y2) in zip(ring, ring[1:] + ring[:1]):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _whole(param: float) -> int | None:
    """A command parameter read as a whole number (an id, a seq, a mode); None for NaN or
    infinity, which ArduPilot refuses there."""
    return int(param) if math.isfinite(param) else None


def ardupilot_params(config: CopterConfig) -> ParamServer:
    """ArduCopter 4.8's parameters the ground reads: WP_RADIUS_M (metres, float; before 4.7
    WPNAV_RADIUS in centimetres), MAV_SYSID, the failsafe actions and the fence's (SITL's defaults), over
    `config.params`."""
    table = {
        "WP_RADIUS_M": (config.accept_radius_m, MavParamType.REAL32),
        "MAV_SYSID": (config.sysid, MavParamType.INT16),
        **ArduCopterFlavour.DEFAULT_PARAMS,
        # the fence parameters as stock ArduCopter 4.8 SITL boots (AC_Fence.cpp defaults)
        "FENCE_ENABLE": (0, MavParamType.INT8),
        "FENCE_TYPE": (7, MavParamType.INT8),
        "FENCE_ACTION": (1, MavParamType.INT8),
    }
    for name, value in config.params.items():
        table[name] = (value, table.get(name, (0.0, MavParamType.REAL32))[1])
    return ParamServer(config.sysid, config.compid, table, bytewise=False)


class MockCopter:
    def __init__(self, config: CopterConfig, now: float, *, channels: int = 1, params: ParamServer | None = None):
        self.config = config
        self.params = params if params is not None else ardupilot_params(config)
        self.true_offset_m = config.true_offset_m
        self.flavour = FLAVOURS[config.firmware]
        self.geo = Geo(config.home_lat_deg, config.home_lon_deg)
        self.warmup = Warmup(config.position_ready_after_s)
        self.home_alt_msl_m = config.home_alt_msl_m
        self._channel_count = channels
        self.heartbeat = HeartbeatEmitter(self._heartbeat_msg)
        quirks = ServerQuirks(
            config.legacy_mission_requests,
            config.item0_is_home,
            config.drop_waypoint_param2,
            config.refuse_upload_after_boot_s,
            config.write_through_uploads,
            ardupilot_fence=config.firmware != "px4",
            fence_capacity=60 if config.firmware == "px4" else 70,  # PX4 v1.12 SIH: 64 was NO_SPACE
            int_requests_after_int_item=config.firmware == "px4",
            px4_fence_readback=config.firmware == "px4",
            land_yaw_as_direction=config.firmware != "px4",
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
        self.battery_pct = self.config.battery_start_pct
        self.speed_m_s = self.config.speed_m_s
        self.nav: _Nav | None = None
        self.current_seq = 0
        self.mission_complete = False
        self.hold_target: tuple[float, float, float] | None = None
        self._failsafe = False
        self.fence_breaches = 0  # FENCE_STATUS's breach count (a reboot starts again)
        self.fence_breached = False
        self._pending_reboot = False
        self._idle_since: float | None = None
        self._t = now
        self._next_tick = now
        self._next_report = now + self.config.prearm_report_s
        # each port's stream rates (a reboot forgets what was asked); what goes out on each port
        self._streams = [
            ChannelStreams(self.config.unasked_rates_hz if k == 0 else {}, now) for k in range(self._channel_count)
        ]
        self._queues: list[list[Message]] = [[] for _ in range(self._channel_count)]
        self._channel = 0  # the port the message being handled came in on
        self._out: list[Message] = []  # for every port

    # --- what the streams read (`mock.streams.Source`) ------------------------------------

    @property
    def waypoint_radius_m(self) -> float:
        """Where a waypoint counts as reached: ArduCopter's WP_RADIUS_M (PX4's mock keeps the
        config's radius)."""
        value = self.params.get("WP_RADIUS_M")
        return self.config.accept_radius_m if value is None else value

    @property
    def since_boot_s(self) -> float:
        return self._t - self.boot_s

    @property
    def has_position(self) -> bool:
        return self.warmup.has_position(self.since_boot_s)

    @property
    def gps_fix_type(self) -> int:
        return self.warmup.gps_fix_type(self.since_boot_s)

    @property
    def ekf_flags(self) -> int:
        return self.warmup.ekf_flags(self.since_boot_s)

    @property
    def prearm_ok(self) -> bool:
        return self.warmup.failing_check(self.since_boot_s, self.mode) is None

    @property
    def mission_count(self) -> int:
        """MISSION_CURRENT's total: the mission's items, home excluded (as ArduCopter and MAVLink say)."""
        return max(0, len(self.mission) - self._first_item())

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

    # --- geofence ---------------------------------------------------------------------------

    @property
    def fence_enabled(self) -> bool:
        """FENCE_ENABLE with the polygon fences in FENCE_TYPE (ArduCopter's; PX4's mock has none)."""
        return bool(self.params.get("FENCE_ENABLE")) and int(self.params.get("FENCE_TYPE") or 0) & _POLYGON_FENCE > 0

    @property
    def geofence(self) -> tuple[bool, bool, bool]:
        """As ArduCopter 4.8 SITL's SYS_STATUS: present with a fence type, enabled, healthy until breached."""
        return (bool(self.params.get("FENCE_TYPE")), self.fence_enabled, not self.fence_breached)

    def _outside_fence(self) -> bool:
        """Outside an inclusion polygon or inside an exclusion one (AC_PolyFence_loader::breached)."""
        polygons: list[tuple[int, list[tuple[float, float]]]] = []
        size = 0  # the vertex count the polygon being read gave (each vertex's param1)
        for it in self.missions.items(MissionType.FENCE):
            if not polygons or len(polygons[-1][1]) == size:
                polygons.append((it.command, []))
                size = int(it.param1)
            polygons[-1][1].append(self.geo.to_ne(it.lat_deg, it.lon_deg))
        here = (self.body.north_m, self.body.east_m)
        return any(_inside(ring, here) != (cmd == MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION) for cmd, ring in polygons)

    def _check_fence(self, now: float) -> None:
        """Copter::fence_check: a new breach in the air is told and acted on (FENCE_ACTION)."""
        breached = self.fence_enabled and self._outside_fence()
        if breached and not self.fence_breached:
            self.fence_breaches += 1
            t_ms = int(self.since_boot_s * 1000)
            self._out.append(mavlink.MAVLink_fence_status_message(1, self.fence_breaches, _FENCE_BREACH_BOUNDARY, t_ms))
            if self.armed and not self.landed:
                self._text("Polygon fence breached", MavSeverity.NOTICE)
                mode = _FENCE_ACTIONS.get(int(self.params.get("FENCE_ACTION") or 0))
                if mode is not None:
                    self._change_mode(mode, now)
        self.fence_breached = breached

    # --- faults -----------------------------------------------------------------------------

    def stop_heartbeats(self) -> None:
        self.heartbeat.enabled = False

    def resume_heartbeats(self) -> None:
        self.heartbeat.enabled = True

    def refuse_missions(self, refuse: bool = True) -> None:
        self.missions.refuse_uploads = refuse

    def reboot(self, now: float) -> None:
        """Power cycle: disarmed on the ground at home, mission kept, transfers forgotten; its
        first heartbeat, at once, says it is booting."""
        self.missions.reset(now)
        self.heartbeat.reset()
        self._boot(now)

    def _battery_failsafe_mode(self) -> CopterMode | None:
        """The mode BATT_FS_LOW_ACT asks for (None: none, or an action not modelled)."""
        return _BATTERY_ACTIONS.get(int(self.params.get("BATT_FS_LOW_ACT") or 0))

    def battery_failsafe(self, now: float) -> None:
        self.battery_pct = min(self.battery_pct, self.config.battery_failsafe_pct - 1)

    # --- incoming ---------------------------------------------------------------------------

    def handle(self, msg: Message, now: float, channel: int = 0) -> None:
        self._channel = channel
        self.missions.handle(msg, now)
        self.commands.handle(msg, now)
        self.params.handle(msg, now)
        handler = _MESSAGE_TABLE.get(msg._type)
        if handler is not None and getattr(msg, "target_system", self.config.sysid) == self.config.sysid:
            handler(self, msg, now)

    def _on_set_mode(self, msg: Message, now: float) -> None:
        mode = self.flavour.mode_from(msg.custom_mode)
        if mode is not None:
            self._change_mode(mode, now)

    def _on_request_data_stream(self, msg: Message, now: float) -> None:
        for mid in DATA_STREAMS.get(msg.req_stream_id, ()):
            self._streams[self._channel].set_rate(mid, msg.req_message_rate if msg.start_stop else 0.0, now)

    def _on_position_target(self, msg: Message, now: float) -> None:
        if self.mode == CopterMode.GUIDED and self.armed and not self.landed:
            n, e = self.geo.to_ne(msg.lat_int / 1e7, msg.lon_int / 1e7)
            self.hold_target = (n, e, msg.alt)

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
        failing = self.warmup.failing_check(self.since_boot_s, self.mode)
        if failing is not None:
            self._text(self.flavour.refusal(failing, arming=True), MavSeverity.CRITICAL)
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
        custom = _whole(cmd.params[1])
        mode = None if custom is None else self.flavour.mode_from(custom)
        return MavResult.DENIED if mode is None else self._change_mode(mode, now)

    def _cmd_takeoff(self, cmd: Command, now: float) -> int:
        if self.mode != CopterMode.GUIDED or not self.armed or not self.landed:
            return MavResult.FAILED
        if not math.isfinite(cmd.params[6]):
            return MavResult.DENIED
        self.landed = False
        self.hold_target = (self.body.north_m, self.body.east_m, cmd.params[6])
        return MavResult.ACCEPTED

    def _cmd_set_current(self, cmd: Command, now: float) -> int:
        if not self.config.set_current_command:
            return MavResult.UNSUPPORTED
        seq = _whole(cmd.params[0])
        return MavResult.ACCEPTED if seq is not None and self._set_current(seq) else MavResult.DENIED

    def _cmd_mission_start(self, cmd: Command, now: float) -> int:
        if self.mode != CopterMode.AUTO or not self.armed:
            return MavResult.DENIED
        first = _whole(cmd.params[0])
        if first is None:
            return MavResult.DENIED
        self._start_mission(now, first if first > 0 else None)
        return MavResult.ACCEPTED

    def _cmd_message_interval(self, cmd: Command, now: float) -> int:
        msg_id, interval_us = _whole(cmd.params[0]), cmd.params[1]
        if msg_id is None or msg_id not in STREAMED_HZ:
            return MavResult.UNSUPPORTED
        if math.isnan(interval_us):
            return MavResult.DENIED
        if interval_us == 0:
            hz = STREAMED_HZ[msg_id]
        else:
            hz = 0.0 if interval_us < 0 else 1e6 / interval_us
        self._streams[self._channel].set_rate(msg_id, hz, now)
        return MavResult.ACCEPTED

    def _cmd_run_prearm_checks(self, cmd: Command, now: float) -> int:
        self._report_prearm()
        return MavResult.ACCEPTED

    def _report_prearm(self) -> None:
        failing = self.warmup.failing_check(self.since_boot_s, self.mode)
        if failing is not None and not self.armed:
            self._text(self.flavour.refusal(failing, arming=False), MavSeverity.CRITICAL)

    def _cmd_request_message(self, cmd: Command, now: float) -> int:
        msg_id = _whole(cmd.params[0])
        if msg_id == 242:  # HOME_POSITION
            if not self.home_set:
                return MavResult.FAILED
            self._send_home()
            return MavResult.ACCEPTED
        if msg_id is not None and msg_id in STREAMED_HZ:
            self._queues[self._channel].append(telemetry(msg_id, self))
            return MavResult.ACCEPTED
        return MavResult.UNSUPPORTED

    def _send_home(self) -> None:
        self._out.append(self._home_msg())

    def _home_msg(self) -> Message:
        lat, lon, alt = self._home_item()
        return mavlink.MAVLink_home_position_message(lat, lon, int(alt * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)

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
        # LOITER flies the pilot's sticks: with no RC the throttle is low and it comes down
        descends = mode == CopterMode.LOITER and self.config.loiter_needs_rc
        self.hold_target = (self.body.north_m, self.body.east_m, 0.0 if descends else self.body.up_m)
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
        self.nav = _Nav(seq) if self.mode == CopterMode.AUTO and self.armed else None

    def _set_current(self, seq: int) -> bool:
        if not 0 <= seq < len(self.mission):
            return False
        self._begin_item(max(seq, self._first_item()), self._t)
        # ArduCopter says MISSION_CURRENT unasked only here, not as the mission moves on
        self._out.append(telemetry(MISSION_CURRENT, self))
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
        self.current_seq = 0  # ArduCopter's MISSION_CURRENT goes back to 0 on disarming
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
        if not self.home_set and self.warmup.home_set(self.since_boot_s):
            self.home_set = True
            self._send_home()
        if c.prearm_report_s and now >= self._next_report:
            self._next_report = now + c.prearm_report_s
            self._report_prearm()
        if self._pending_reboot:
            self._pending_reboot = False
            self.reboot(now)
            return
        if self.armed:
            self.battery_pct = max(0.0, self.battery_pct - c.battery_drain_pct_per_min * dt / 60)
            if not self._failsafe and self.battery_pct < c.battery_failsafe_pct:
                self._failsafe = True
                self._text("Battery Failsafe", MavSeverity.CRITICAL)
                mode = self._battery_failsafe_mode()
                if not self.landed and mode is not None:
                    self._change_mode(mode, now)
        if not self.armed:
            self.body.hold()
            return
        self._check_fence(now)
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
            if self.hold_target[2] <= 0 and self.body.up_m <= 0:  # came down (LOITER without RC)
                self.landed = True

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
                if c.reached_on_arrival:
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
            radius = item.param2 if cmd == MavCmd.NAV_WAYPOINT and item.param2 > 0 else self.waypoint_radius_m
            if b.distance_to(nav.target) > radius:
                return
            nav.arrived = True
            if cmd == MavCmd.NAV_LOITER_UNLIM and c.reached_on_arrival:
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
        elif self.armed and not self.landed:
            status = MavState.ACTIVE
        else:
            status = MavState.BOOT if self.warmup.booting(self.since_boot_s) else MavState.STANDBY
        return mavlink.MAVLink_heartbeat_message(
            MavType.QUADROTOR, self.flavour.autopilot, int(base), self.flavour.custom_mode(self.mode), int(status), 3
        )

    def poll(self, now: float, channel: int = 0) -> list[Message]:
        self._catch_up(now)
        out, self._queues[channel] = self._queues[channel], []
        return out

    def _catch_up(self, now: float) -> None:
        """Flies to `now` and queues what every port is due (a no-op if done for `now`)."""
        streamed: list[list[Message]] = [[] for _ in self._streams]
        while self._next_tick <= now:
            self._step(self.config.tick_s, self._next_tick)
            self._next_tick += self.config.tick_s
            if self._next_tick <= now:  # polled late: the samples due by this tick, as they were then
                for k, ch in enumerate(self._streams):
                    streamed[k] += self._telemetry(ch.take_due(self._t))
        self._t = now
        out = self.heartbeat.poll(now) + self.missions.poll(now) + self.commands.poll(now) + self.params.poll(now)
        for k, ch in enumerate(self._streams):
            self._queues[k] += out + streamed[k] + self._telemetry(ch.take_due(now)) + self._out
        self._out = []

    def _telemetry(self, msg_ids: list[int]) -> list[Message]:
        """The streamed messages due (a firmware may hold some back, or stream more kinds)."""
        return [telemetry(mid, self) for mid in msg_ids]

    def next_deadline(self, channel: int = 0) -> float | None:
        if self._out or self._queues[channel]:
            return float("-inf")
        times = [self._next_tick, *self._streams[channel].due.values()]
        for m in (self.heartbeat, self.missions, self.commands, self.params):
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
    MavCmd.RUN_PREARM_CHECKS: MockCopter._cmd_run_prearm_checks,
}
