"""Between MAVLink and the coordinator: telemetry into coordinator events (`Observer`) and
coordinator commands into MAVLink operations (`Executor`)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

from fleet.manager.events import (
    Arm,
    AutopilotText,
    Command,
    CommandDone,
    Event,
    FenceBreached,
    GoTo,
    ItemReached,
    MissionCurrent,
    Position,
    Rebooted,
    SetCurrent,
    SetMode,
    Status,
    Takeoff,
    TruePosition,
)
from fleet.manager.vehicles import Fleet
from fleet.manager.warmup import without_warmup
from mavlink_io.client import GroundSession
from mavlink_io.codec import Message, mavlink
from mavlink_io.command import CommandSender
from mavlink_io.enums import MavModeFlag, MavSeverity, MavState
from mavlink_io.errors import MavlinkIOError
from mavlink_io.firmware import Autopilot, firmware_for
from mavlink_io.mission import SetCurrent as SetCurrentOp
from mavlink_io.mission_item import MavCmd, MavFrame
from planner.floors.geodesy import LocalFrame

_POSITION_ONLY = 0b110111111000  # SET_POSITION_TARGET type_mask: use x, y, z only
_REPOSITION_CHANGE_MODE = 1  # MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
_GEOFENCE = 0x100000  # MAV_SYS_STATUS_GEOFENCE
_REBOOT_MS = 1000  # the vehicle's time since boot going back more than this: it restarted
_STILL_REPORT_S = 0.5  # an unchanged position is reported again after this long of the vehicle's time


# --- telemetry into events ------------------------------------------------------------------


class Observer:
    """A machine on one link turning its vehicles' messages into coordinator events."""

    def __init__(self, drones: dict[int, str], frame: LocalFrame, clock: Callable[[], float] = time.time):
        self.drones = drones
        self.frame = frame
        self.clock = clock  # the journal's clock: when each event was heard
        self.heard: list[tuple[float, Event]] = []
        self._status: dict[str, Status] = {}
        self._battery: dict[str, int | None] = {}
        self._position: dict[str, tuple[float, float, float, float]] = {}
        self._reported_s: dict[str, float] = {}  # vehicle time of the last Position
        self._true: dict[str, tuple[float, float]] = {}
        self._firmware: dict[str, Autopilot] = {}
        self._boot_ms: dict[str, int] = {}
        self._up: dict[str, bool] = {}  # its heartbeat said it was past booting
        self._fence_ok: dict[str, bool] = {}  # its enabled geofence's health bit

    def handle(self, msg: Message, now: float) -> None:
        handler = _OBSERVED.get(msg._type)
        drone = self.drones.get(msg._header.srcSystem)
        if handler is not None and drone is not None and msg._header.srcComponent == 1:
            handler(self, drone, msg)

    def poll(self, now: float) -> list[Message]:
        return []

    def next_deadline(self) -> float | None:
        return None

    def drain(self) -> list[tuple[float, Event]]:
        """The events since the last drain, each with when it was heard (`clock`)."""
        out, self.heard = self.heard, []
        return out

    def mission_uploaded(self) -> None:
        """The vehicles now hold our missions: what they said before was about older ones."""
        self.heard = [
            (t, replace(e, mission_rejected=False) if isinstance(e, AutopilotText) else e) for t, e in self.heard
        ]

    def forget_warmup(self) -> None:
        """The vehicles are ready: the pre-arm texts of their warm-up, told by `await_ready`, go."""
        kept = {id(e) for e in without_warmup([e for _, e in self.heard], self._firmware)}
        self.heard = [(t, e) for t, e in self.heard if id(e) in kept]

    def _emit(self, event: Event) -> None:
        self.heard.append((self.clock(), event))

    def _heartbeat(self, drone: str, m: Message) -> None:
        booting = m.system_status in (MavState.UNINIT, MavState.BOOT)
        if booting and self._up.get(drone):  # booting again: it restarted
            self._emit(Rebooted(drone))
        self._up[drone] = not booting
        firmware = self._firmware[drone] = firmware_for(m.autopilot)
        mode = firmware.mode_name(m.base_mode, m.custom_mode)
        self._emit_status(drone, mode, bool(m.base_mode & MavModeFlag.SAFETY_ARMED))

    def _sys_status(self, drone: str, m: Message) -> None:
        self._battery[drone] = None if m.battery_remaining == -1 else m.battery_remaining
        # ArduCopter 4.8 SITL: the geofence bit is enabled with FENCE_ENABLE and unhealthy from its breach
        ok = not m.onboard_control_sensors_enabled & _GEOFENCE or bool(m.onboard_control_sensors_health & _GEOFENCE)
        if not ok and self._fence_ok.get(drone, True):
            self._emit(FenceBreached(drone))
        self._fence_ok[drone] = ok
        s = self._status.get(drone)
        if s is not None:
            self._emit_status(drone, s.mode, s.armed)

    def _emit_status(self, drone: str, mode: str, armed: bool) -> None:
        s = Status(drone, mode, armed, self._battery.get(drone))
        if s != self._status.get(drone):
            self._status[drone] = s
            self._emit(s)

    def _global_position(self, drone: str, m: Message) -> None:
        if m.time_boot_ms + _REBOOT_MS < self._boot_ms.get(drone, 0):
            self._emit(Rebooted(drone))
        self._boot_ms[drone] = m.time_boot_ms
        if m.lat == 0 and m.lon == 0:  # no position yet (ArduPilot before its first GPS fix)
            return
        x, y = self.frame.to_local(m.lon / 1e7, m.lat / 1e7)
        speed = round(math.hypot(m.vx, m.vy) / 100, 2)
        p = (round(float(x), 2), round(float(y), 2), round(m.relative_alt / 1000, 2), speed)
        t_s = m.time_boot_ms / 1000
        # unchanged, it is reported again now and then: settling is judged on the vehicle's clock
        if p != self._position.get(drone) or not 0 <= t_s - self._reported_s.get(drone, -math.inf) < _STILL_REPORT_S:
            self._position[drone] = p
            self._reported_s[drone] = t_s
            self._emit(Position(drone, *p, time_s=t_s))

    def _simstate(self, drone: str, m: Message) -> None:
        if m.lat == 0 and m.lng == 0:
            return
        x, y = self.frame.to_local(m.lng / 1e7, m.lat / 1e7)
        p = (round(float(x), 2), round(float(y), 2))
        if p != self._true.get(drone):
            self._true[drone] = p
            self._emit(TruePosition(drone, *p))

    def _item_reached(self, drone: str, m: Message) -> None:
        self._emit(ItemReached(drone, m.seq))

    def _mission_current(self, drone: str, m: Message) -> None:
        self._emit(MissionCurrent(drone, m.seq))

    def _statustext(self, drone: str, m: Message) -> None:
        text = m.text if isinstance(m.text, str) else m.text.decode("utf-8", "replace")
        firmware = self._firmware.get(drone, firmware_for(0))
        rejected = firmware.rejects_mission(text)
        if m.severity <= MavSeverity.WARNING or rejected:
            self._emit(AutopilotText(drone, int(m.severity), text, rejected))


_OBSERVED = {
    "HEARTBEAT": Observer._heartbeat,
    "SYS_STATUS": Observer._sys_status,
    "GLOBAL_POSITION_INT": Observer._global_position,
    "SIMSTATE": Observer._simstate,
    "MISSION_ITEM_REACHED": Observer._item_reached,
    "MISSION_CURRENT": Observer._mission_current,
    "STATUSTEXT": Observer._statustext,
}
# Everything else is left to the session's Tracker and operation machines.


# --- commands into MAVLink operations -------------------------------------------------------


class Executor:
    """Runs coordinator commands as MAVLink operations; `done()` gives their results."""

    def __init__(self, fleet: Fleet, frame: LocalFrame):
        self.fleet = fleet
        self.frame = frame
        self._running: list[tuple[Command, GroundSession, SetCurrentOp | CommandSender]] = []

    def start(self, cmd: Command) -> CommandDone | None:
        """Starts `cmd`; a result at once when it cannot even be sent."""
        gcs = self.fleet.session(cmd.drone)
        sysid = self.fleet.sysids[cmd.drone]
        target = (sysid, 1)
        firmware = gcs.firmware(sysid)
        op: SetCurrentOp | CommandSender
        try:
            if isinstance(cmd, GoTo) and not firmware.reposition_by_command:
                gcs.link.send([self._goto(cmd, sysid)], gcs.link.clock())
                return None
            if isinstance(cmd, SetCurrent):
                op = SetCurrentOp(target, cmd.seq, own_sysid=gcs.sysid)
            elif isinstance(cmd, GoTo):
                op = self._reposition(cmd, gcs, sysid)
            else:
                number, params = self._command(cmd, gcs, sysid)
                op = CommandSender(target, number, params, own_sysid=gcs.sysid)
        except MavlinkIOError as exc:
            return CommandDone(cmd.drone, cmd.command_id, False, str(exc))
        gcs.link.add(op)
        self._running.append((cmd, gcs, op))
        return None

    def _command(self, cmd: Command, gcs: GroundSession, sysid: int) -> tuple[int, tuple[float, ...]]:
        firmware = gcs.firmware(sysid)
        if isinstance(cmd, SetMode):
            return MavCmd.DO_SET_MODE, firmware.mode_args(firmware.mode_for(cmd.mode))
        if isinstance(cmd, Arm):
            return MavCmd.COMPONENT_ARM_DISARM, (1,)
        if isinstance(cmd, Takeoff):
            alt = firmware.takeoff_alt(cmd.alt_m, self._home_alt_msl_m(gcs, sysid))
            return MavCmd.NAV_TAKEOFF, (0, 0, 0, math.nan, math.nan, math.nan, alt)
        raise TypeError(f"not a vehicle command: {cmd!r}")

    @staticmethod
    def _home_alt_msl_m(gcs: GroundSession, sysid: int) -> float:
        state = gcs.state(sysid)
        if state is None or state.home_alt_msl_m is None:
            raise MavlinkIOError("no HOME_POSITION yet: its altitude AMSL is needed")
        return state.home_alt_msl_m

    def _goto(self, cmd: GoTo, sysid: int) -> Message:
        lon, lat = self.frame.to_geo(cmd.x_m, cmd.y_m)
        return mavlink.MAVLink_set_position_target_global_int_message(
            0,
            sysid,
            1,
            MavFrame.GLOBAL_RELATIVE_ALT_INT,
            _POSITION_ONLY,
            round(float(lat) * 1e7),
            round(float(lon) * 1e7),
            cmd.alt_m,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
        )

    def _reposition(self, cmd: GoTo, gcs: GroundSession, sysid: int) -> CommandSender:
        """DO_REPOSITION (COMMAND_INT, AMSL, switching to the firmware's hold mode) to `cmd`'s
        point; the one it replaces, if still unanswered, is dropped."""
        for old in [r for r in self._running if isinstance(r[0], GoTo) and r[0].drone == cmd.drone]:
            gcs.link.remove(old[2])
            self._running.remove(old)
        lon, lat = self.frame.to_geo(cmd.x_m, cmd.y_m)
        alt = self._home_alt_msl_m(gcs, sysid) + cmd.alt_m
        params = (-1, _REPOSITION_CHANGE_MODE, 0, math.nan, round(float(lat) * 1e7), round(float(lon) * 1e7), alt)
        return CommandSender(
            (sysid, 1), MavCmd.DO_REPOSITION, params, use_int=True, frame=MavFrame.GLOBAL, own_sysid=gcs.sysid
        )

    def done(self) -> list[CommandDone]:
        out, still = [], []
        for cmd, gcs, op in self._running:
            if op.done:
                gcs.link.remove(op)
                out.append(
                    CommandDone(cmd.drone, cmd.command_id, op.error is None, "" if op.error is None else str(op.error))
                )
            else:
                still.append((cmd, gcs, op))
        self._running = still
        return out
