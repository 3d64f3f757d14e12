"""`Px4Copter`: the mock's PX4, modelled on PX4 v1.12 SIH as `sitl_configs/px4/launch_px4.sh`
starts it (`CopterConfig.px4()`; what was measured is listed in `sitl_configs/px4/README.md`).

Where it differs from the ArduCopter mock, as the SITL does:
- heartbeat autopilot PX4 with main/sub modes; boots in MANUAL and switches itself to Hold
  (AUTO.LOITER) once it has a position; internally Hold is `CopterMode.BRAKE`;
- DO_SET_MODE takes the main mode in param2 and the sub mode in param3, each cast to a byte:
  a main mode it does not know changes nothing and is ACCEPTED; a mode needing a position is
  TEMPORARILY_REJECTED before there is one, OFFBOARD without a setpoint stream always, and
  AUTO.MISSION while the mission is infeasible;
- arming is accepted before a position; armed in MANUAL with no RC it fails safe to AUTO.LAND
  ("Failsafe enabled: No manual control stick input");
- MAV_CMD_NAV_TAKEOFF's param7 is AMSL and at least MIS_TAKEOFF_ALT above home ("Using minimum
  takeoff altitude"), flown in AUTO.TAKEOFF, then Hold; MAV_CMD_DO_REPOSITION (AMSL) flies to a
  point in Hold;
- the mission feasibility check after each upload and at take-off: a NAV_TAKEOFF less than 1 m
  above NAV_ACC_RAD gives "Mission rejected: Takeoff altitude too low!" (CRITICAL) and AUTO.MISSION
  is refused; NAV_RETURN_TO_LAUNCH in another frame than MAV_FRAME_MISSION is UNSUPPORTED
  ("IGN MISSION_ITEM: Invalid item");
- no MISSION_ITEM_REACHED for NAV_LOITER_UNLIM (`CopterConfig.px4()`: not `reached_on_arrival`);
- parameters answered by PARAM_REQUEST_READ / PARAM_SET, integers bytewise;
- its ground-station link streams unasked (`config.PX4_RATES_HZ`), but no GLOBAL_POSITION_INT
  before a position, MISSION_CURRENT only with a mission, no EKF_STATUS_REPORT, and
  HOME_POSITION every 2 s; SET_MESSAGE_INTERVAL FAILED for MISSION_CURRENT and unknown messages;
- STANDBY from its first heartbeat, the pre-arm bit set, home 1 s after the position;
- ground-station heartbeats missing for COM_DL_LOSS_T seconds while flying in a mission, Hold
  or take-off: with no RC either and NAV_DLL_ACT 0, the RC-loss action (NAV_RCL_ACT: PX4's 2
  RTL, the launcher's 3 land) unless COM_RCL_EXCEPT exempts the mode; "Data link regained"
  when they come back;
- a low battery takes COM_LOW_BAT_ACT (PX4's 0 only warns, the launcher's 2 lands).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from mavlink_io.codec import Message
from mavlink_io.command import Command
from mavlink_io.enums import CopterMode, MavModeFlag, MavParamType, MavResult, MavSeverity, MavType
from mavlink_io.mission_item import MavCmd, MavFrame, MissionItem, MissionType
from mavlink_io.mock.config import CopterConfig
from mavlink_io.mock.copter import MockCopter
from mavlink_io.mock.flavours import Px4Flavour
from mavlink_io.mock.streams import EKF_STATUS_REPORT, GLOBAL_POSITION_INT, LOCAL_POSITION_NED, MISSION_CURRENT
from mavlink_io.mock.warmup import Warmup
from mavlink_io.params import ParamServer

_FLAVOUR = Px4Flavour()
# Modes PX4 refuses to enter without a position estimate.
_NEED_POSITION = (CopterMode.AUTO, CopterMode.BRAKE, CopterMode.RTL, CopterMode.LAND, CopterMode.POSHOLD)
_HOLD = CopterMode.BRAKE
_LINK_LOSS_MODES = {1: CopterMode.BRAKE, 2: CopterMode.RTL, 3: CopterMode.LAND}  # NAV_DLL_ACT / NAV_RCL_ACT
_RCL_EXCEPT = {CopterMode.AUTO: 1, CopterMode.BRAKE: 2}  # COM_RCL_EXCEPT bits: mission, hold
_LOW_BATTERY_MODES = {1: CopterMode.RTL, 2: CopterMode.LAND}  # COM_LOW_BAT_ACT
_REPOSITION_CHANGE_MODE = 1
_HOME_POSITION = 242
_HOME_AFTER_POSITION_S = 1.0


class _Px4Warmup(Warmup):
    """PX4 SIH's boot: STANDBY at once, a position after `ready_s`, home a second later;
    arming is never refused for it (PX4 arms before a position)."""

    def booting(self, t: float) -> bool:
        return False

    def gps_fix_type(self, t: float) -> int:
        return 3 if self.has_position(t) else 0

    def has_position(self, t: float) -> bool:
        return t >= self.ready_s

    def home_set(self, t: float) -> bool:
        return t >= self.ready_s + _HOME_AFTER_POSITION_S

    def failing_check(self, t: float, mode: CopterMode) -> str | None:
        return None


class Px4Copter(MockCopter):
    """`speedup`: how much faster than real time its clock runs; as PX4's rcS does for
    PX4_SIM_SPEED_FACTOR, the ground-station loss time is that many times 10 s (a ground
    station's heartbeats come every real second)."""

    def __init__(self, config: CopterConfig, now: float, *, channels: int = 1, speedup: float = 1.0):
        table = dict(Px4Flavour.DEFAULT_PARAMS)
        table["MAV_SYS_ID"] = (config.sysid, MavParamType.INT32)
        for name, value in config.params.items():
            table[name] = (value, table.get(name, (0.0, MavParamType.REAL32))[1])
        if speedup != 1.0:
            table["COM_DL_LOSS_T"] = (round(speedup * 10), MavParamType.INT32)
        params = self.params = ParamServer(config.sysid, config.compid, table, bytewise=True)
        config = replace(
            config,
            rtl_alt_m=self._param("RTL_RETURN_ALT"),
            battery_drain_pct_per_min=100 * 60 / self._param("SIM_BAT_DRAIN"),
        )
        super().__init__(config, now, channels=channels, params=params)
        self.warmup = _Px4Warmup(config.position_ready_after_s)
        self.missions.check_item = self._check_item

    def _param(self, name: str) -> float:
        value = self.params.get(name)
        if value is None:
            raise KeyError(name)
        return value

    def _battery_failsafe_mode(self) -> CopterMode | None:
        """COM_LOW_BAT_ACT at the low level: 1 return, 2 land (0 and 3 only warn there)."""
        return _LOW_BATTERY_MODES.get(int(self._param("COM_LOW_BAT_ACT")))

    def _boot(self, now: float) -> None:
        super()._boot(now)
        self._takeoff_alt_m: float | None = None  # climbing in AUTO.TAKEOFF to this
        self._gcs_heard_s: float | None = None
        self._datalink_lost = False
        self._rejection = self._feasibility()

    # --- incoming ---------------------------------------------------------------------------

    def handle(self, msg: Message, now: float, channel: int = 0) -> None:
        super().handle(msg, now, channel)
        if msg._type == "HEARTBEAT" and msg.type == MavType.GCS:
            self._gcs_heard_s = now
            if self._datalink_lost:
                self._datalink_lost = False
                self._text("Data link regained")

    # --- commands ---------------------------------------------------------------------------

    def _command(self, cmd: Command, now: float) -> int:
        handler = _PX4_COMMANDS.get(cmd.command)
        return handler(self, cmd, now) if handler is not None else super()._command(cmd, now)

    def _cmd_set_mode(self, cmd: Command, now: float) -> int:
        if not int(cmd.params[0]) & MavModeFlag.CUSTOM_MODE_ENABLED:
            return MavResult.ACCEPTED
        mode = _FLAVOUR.mode_from_command(int(cmd.params[1]), int(cmd.params[2]))
        if mode is None:
            return MavResult.ACCEPTED  # PX4 v1.12: nothing to change, and it says so
        if (
            (mode in _NEED_POSITION and not self.has_position)
            or mode == CopterMode.GUIDED  # OFFBOARD: no setpoint stream
            or (mode == CopterMode.AUTO and (self._rejection is not None or not self.mission))
        ):
            return MavResult.TEMPORARILY_REJECTED
        self._takeoff_alt_m = None
        if mode in (CopterMode.ALT_HOLD, CopterMode.POSHOLD):  # ALTCTL, POSCTL: centred sticks hold
            self.mode, self.nav = mode, None
            self.hold_target = (self.body.north_m, self.body.east_m, self.body.up_m)
            return MavResult.ACCEPTED
        result = self._change_mode(mode, now)
        return MavResult.ACCEPTED if result == MavResult.ACCEPTED else MavResult.TEMPORARILY_REJECTED

    def _cmd_arm(self, cmd: Command, now: float) -> int:
        if cmd.params[0] != 1 or self.armed:
            return super()._cmd_arm(cmd, now)
        self.armed = True
        self._idle_since = now
        self._text("Armed by external command")
        if self.mode == CopterMode.STABILIZE:  # MANUAL with no RC
            self._text("Failsafe enabled: No manual control stick input", MavSeverity.CRITICAL)
            self._text("Failsafe mode activated")
            self._change_mode(CopterMode.LAND, now)
        elif self.mode == CopterMode.AUTO:
            self._start_mission(now)
        return MavResult.ACCEPTED

    def _cmd_takeoff(self, cmd: Command, now: float) -> int:
        if not self.has_position:
            self._text("Takeoff denied! Please disarm and retry", MavSeverity.CRITICAL)
            return MavResult.TEMPORARILY_REJECTED
        if not self.armed:
            return MavResult.ACCEPTED  # PX4 v1.12 acknowledges it and stays on the ground
        least = self._param("MIS_TAKEOFF_ALT")
        alt = cmd.params[6] - self.config.home_alt_msl_m
        if math.isnan(cmd.params[6]):
            alt = least
            self._text(f"Using minimum takeoff altitude: {least:.2f} m")
        elif alt < least - 0.1:
            alt = least
            self._text(f"Using minimum takeoff altitude: {least:.2f} m", MavSeverity.CRITICAL)
        self._change_mode(_HOLD, now)
        if self.landed:
            self._text("Takeoff detected")
            if self._rejection is not None:
                self._text(self._rejection, MavSeverity.CRITICAL)
        self.landed = False
        self.hold_target = (self.body.north_m, self.body.east_m, max(alt, self.body.up_m))
        self._takeoff_alt_m = self.hold_target[2]
        return MavResult.ACCEPTED

    def _cmd_reposition(self, cmd: Command, now: float) -> int:
        if not self.has_position:
            return MavResult.TEMPORARILY_REJECTED
        if int(cmd.params[1]) & _REPOSITION_CHANGE_MODE:
            self._takeoff_alt_m = None
            self._change_mode(_HOLD, now)
        if self.mode != _HOLD or not self.armed or self.landed:
            return MavResult.ACCEPTED
        p = cmd.params
        lat, lon = (p[4] / 1e7, p[5] / 1e7) if cmd.frame is not None else (p[4], p[5])
        n, e = self.geo.to_ne(lat, lon)
        alt = self.body.up_m if math.isnan(p[6]) else p[6] - self.config.home_alt_msl_m
        self.hold_target = (n, e, alt)
        return MavResult.ACCEPTED

    def _cmd_message_interval(self, cmd: Command, now: float) -> int:
        if int(cmd.params[0]) not in self.config.unasked_rates_hz or int(cmd.params[0]) == MISSION_CURRENT:
            return MavResult.FAILED
        return super()._cmd_message_interval(cmd, now)

    # --- mission ----------------------------------------------------------------------------

    def _feasibility(self) -> str | None:
        """Why PX4's navigator rejects the mission (its feasibility checker's words), or None."""
        acceptance_m = self._param("NAV_ACC_RAD")
        for item in self.mission:
            if item.command == MavCmd.NAV_TAKEOFF and item.z - 1.0 < acceptance_m:
                return "Mission rejected: Takeoff altitude too low!"
        return None

    def _mission_changed(self, mission_type: int) -> None:
        super()._mission_changed(mission_type)
        if mission_type == MissionType.MISSION:
            self._rejection = self._feasibility()
            if self._rejection is not None:
                self._text(self._rejection, MavSeverity.CRITICAL)

    def _check_item(self, item: MissionItem) -> int:
        if item.command == MavCmd.NAV_RETURN_TO_LAUNCH and item.frame != MavFrame.MISSION:
            self._text("IGN MISSION_ITEM: Invalid item", MavSeverity.CRITICAL)
            return MavResult.UNSUPPORTED
        return MavResult.ACCEPTED

    # --- flight -----------------------------------------------------------------------------

    def _step(self, dt: float, now: float) -> None:
        super()._step(dt, now)
        if not self.armed and self.mode == CopterMode.STABILIZE and self.has_position:
            self._change_mode(_HOLD, now)  # no RC: MANUAL gives way to Hold
        if self._takeoff_alt_m is not None and self.body.up_m >= self._takeoff_alt_m - self._param("NAV_MC_ALT_RAD"):
            self._takeoff_alt_m = None
        self._watch_datalink(now)

    def _watch_datalink(self, now: float) -> None:
        if self._gcs_heard_s is None or self._datalink_lost or now - self._gcs_heard_s < self._param("COM_DL_LOSS_T"):
            return
        self._datalink_lost = True
        if not self.armed or self.landed or self.mode not in _RCL_EXCEPT:
            return
        action = int(self._param("NAV_DLL_ACT"))
        if not action and not int(self._param("COM_RCL_EXCEPT")) & _RCL_EXCEPT[self.mode]:
            action = int(self._param("NAV_RCL_ACT"))  # no RC ever, and no ground station either
        mode = _LINK_LOSS_MODES.get(action)
        if mode is not None:
            self._text("Failsafe enabled: No datalink", MavSeverity.CRITICAL)
            self._takeoff_alt_m = None
            self._change_mode(mode, now)

    # --- outgoing ---------------------------------------------------------------------------

    def _heartbeat_msg(self) -> Message:
        msg = super()._heartbeat_msg()
        if self._takeoff_alt_m is not None:
            msg.custom_mode = Px4Flavour.TAKEOFF
        return msg

    def _telemetry(self, msg_ids: list[int]) -> list[Message]:
        held = {EKF_STATUS_REPORT} | (set() if self.has_position else {GLOBAL_POSITION_INT, LOCAL_POSITION_NED})
        if not self.mission:
            held.add(MISSION_CURRENT)
        if not self.home_set:
            held.add(_HOME_POSITION)
        home = [self._home_msg()] if _HOME_POSITION in msg_ids and _HOME_POSITION not in held else []
        return super()._telemetry([m for m in msg_ids if m not in held and m != _HOME_POSITION]) + home


_PX4_COMMANDS: dict[int, Callable[[Px4Copter, Command, float], int]] = {
    MavCmd.DO_SET_MODE: Px4Copter._cmd_set_mode,
    MavCmd.COMPONENT_ARM_DISARM: Px4Copter._cmd_arm,
    MavCmd.NAV_TAKEOFF: Px4Copter._cmd_takeoff,
    MavCmd.DO_REPOSITION: Px4Copter._cmd_reposition,
    MavCmd.SET_MESSAGE_INTERVAL: Px4Copter._cmd_message_interval,
}


def make_copter(config: CopterConfig, now: float, *, channels: int = 1, speedup: float = 1.0) -> MockCopter:
    """The mock for `config.firmware`: `Px4Copter` for "px4", `MockCopter` (ArduCopter) otherwise."""
    if config.firmware == "px4":
        return Px4Copter(config, now, channels=channels, speedup=speedup)
    return MockCopter(config, now, channels=channels)
