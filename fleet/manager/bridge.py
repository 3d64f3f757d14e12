"""Between MAVLink and the coordinator: telemetry into coordinator events (`Observer`) and
coordinator commands into MAVLink operations (`Executor`)."""

from __future__ import annotations

import math

from fleet.manager.events import (
    Arm,
    Command,
    CommandDone,
    Event,
    GoTo,
    ItemReached,
    MissionCurrent,
    Position,
    SetCurrent,
    SetMode,
    Status,
    Takeoff,
)
from fleet.manager.vehicles import Fleet
from mavlink_io.client import GroundSession
from mavlink_io.codec import Message, mavlink
from mavlink_io.command import CommandSender
from mavlink_io.enums import MavModeFlag
from mavlink_io.errors import MavlinkIOError
from mavlink_io.firmware import firmware_for
from mavlink_io.mission import SetCurrent as SetCurrentOp
from mavlink_io.mission_item import MavCmd, MavFrame
from planner.floors.geodesy import LocalFrame

_POSITION_ONLY = 0b110111111000  # SET_POSITION_TARGET type_mask: use x, y, z only


# --- telemetry into events ------------------------------------------------------------------


class Observer:
    """A machine on one link turning its vehicles' messages into coordinator events."""

    def __init__(self, drones: dict[int, str], frame: LocalFrame):
        self.drones = drones
        self.frame = frame
        self.events: list[Event] = []
        self._status: dict[str, Status] = {}
        self._battery: dict[str, int | None] = {}
        self._position: dict[str, tuple[float, float, float]] = {}

    def handle(self, msg: Message, now: float) -> None:
        handler = _OBSERVED.get(msg._type)
        drone = self.drones.get(msg._header.srcSystem)
        if handler is not None and drone is not None and msg._header.srcComponent == 1:
            handler(self, drone, msg)

    def poll(self, now: float) -> list[Message]:
        return []

    def next_deadline(self) -> float | None:
        return None

    def drain(self) -> list[Event]:
        out, self.events = self.events, []
        return out

    def _heartbeat(self, drone: str, m: Message) -> None:
        mode = firmware_for(m.autopilot).mode_name(m.base_mode, m.custom_mode)
        self._emit_status(drone, mode, bool(m.base_mode & MavModeFlag.SAFETY_ARMED))

    def _sys_status(self, drone: str, m: Message) -> None:
        self._battery[drone] = None if m.battery_remaining == -1 else m.battery_remaining
        s = self._status.get(drone)
        if s is not None:
            self._emit_status(drone, s.mode, s.armed)

    def _emit_status(self, drone: str, mode: str, armed: bool) -> None:
        s = Status(drone, mode, armed, self._battery.get(drone))
        if s != self._status.get(drone):
            self._status[drone] = s
            self.events.append(s)

    def _global_position(self, drone: str, m: Message) -> None:
        if m.lat == 0 and m.lon == 0:  # no position yet (ArduPilot before its first GPS fix)
            return
        x, y = self.frame.to_local(m.lon / 1e7, m.lat / 1e7)
        p = (round(float(x), 2), round(float(y), 2), round(m.relative_alt / 1000, 2))
        if p != self._position.get(drone):
            self._position[drone] = p
            self.events.append(Position(drone, *p))

    def _item_reached(self, drone: str, m: Message) -> None:
        self.events.append(ItemReached(drone, m.seq))

    def _mission_current(self, drone: str, m: Message) -> None:
        self.events.append(MissionCurrent(drone, m.seq))


_OBSERVED = {
    "HEARTBEAT": Observer._heartbeat,
    "SYS_STATUS": Observer._sys_status,
    "GLOBAL_POSITION_INT": Observer._global_position,
    "MISSION_ITEM_REACHED": Observer._item_reached,
    "MISSION_CURRENT": Observer._mission_current,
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
        op: SetCurrentOp | CommandSender
        try:
            if isinstance(cmd, GoTo):
                gcs.link.send([self._goto(cmd, sysid)], gcs.link.clock())
                return None
            if isinstance(cmd, SetCurrent):
                op = SetCurrentOp(target, cmd.seq, own_sysid=gcs.sysid)
            else:
                number, params = self._command(cmd, gcs, sysid)
                op = CommandSender(target, number, params, own_sysid=gcs.sysid)
        except MavlinkIOError as exc:
            return CommandDone(cmd.drone, cmd.command_id, False, str(exc))
        gcs.link.add(op)
        self._running.append((cmd, gcs, op))
        return None

    def _command(self, cmd: Command, gcs: GroundSession, sysid: int) -> tuple[int, tuple[float, ...]]:
        if isinstance(cmd, SetMode):
            firmware = gcs.firmware(sysid)
            return MavCmd.DO_SET_MODE, firmware.mode_args(firmware.mode_for(cmd.mode))
        if isinstance(cmd, Arm):
            return MavCmd.COMPONENT_ARM_DISARM, (1,)
        if isinstance(cmd, Takeoff):
            return MavCmd.NAV_TAKEOFF, (0, 0, 0, math.nan, math.nan, math.nan, cmd.alt_m)
        raise TypeError(f"not a vehicle command: {cmd!r}")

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
