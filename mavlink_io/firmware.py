"""Firmware quirks as small strategies chosen from the HEARTBEAT's autopilot field.

Ground code asks for what it wants a vehicle to do in *flight intents* (`INTENTS`), and
`Firmware.mode_for(intent)` names the firmware's mode for it:

    GUIDED  fly to the position targets the ground station sends
    AUTO    fly the uploaded mission
    HOLD    stop and hold position and altitude with no pilot (ArduCopter BRAKE: its LOITER
            is a pilot mode and descends without RC; PX4 Hold, AUTO.LOITER)
    RTL     return to launch
    LAND    land where it is
"""

from __future__ import annotations

from mavlink_io.enums import CopterMode, MavAutopilot, MavModeFlag, Px4AutoSubMode, Px4MainMode
from mavlink_io.errors import MavlinkInputError

INTENTS = ("GUIDED", "AUTO", "HOLD", "RTL", "LAND")


class Firmware:
    """Generic MAVLink autopilot: item 0 is a real item, modes are not decoded."""

    name = "generic"
    # Whether mission item 0 is the vehicle's home position rather than a flown item.
    item0_is_home = False
    # The firmware's mode for each flight intent (a name not listed is taken as a mode name).
    intent_modes: dict[str, str] = {}
    # Readiness to arm, as a ground station judges it before flight:
    # the intent whose mode the pre-arm checks are asked in (None: leave the mode alone),
    arming_intent: str | None = None
    # whether SYS_STATUS's pre-arm bit, GPS_RAW_INT and EKF_STATUS_REPORT must all be heard,
    reports_readiness = False
    # EKF_STATUS_REPORT flags that must be set, and flags that must not (None: not checked),
    ekf_ready_flags: int | None = None
    ekf_unready_flags = 0
    # whether it answers MAV_CMD_RUN_PREARM_CHECKS with its failing checks as STATUSTEXTs,
    runs_prearm_checks = False
    # and how its STATUSTEXTs about failing checks begin.
    prearm_text_prefixes: tuple[str, ...] = ("PreArm:", "Arm:")

    def mode_for(self, intent: str) -> str:
        """The mode name of this firmware for a flight intent (or for a mode name itself)."""
        return self.intent_modes.get(intent, intent)

    def mode_name(self, base_mode: int, custom_mode: int) -> str:
        return f"CUSTOM({custom_mode})" if base_mode & MavModeFlag.CUSTOM_MODE_ENABLED else "UNKNOWN"

    def mode_args(self, name: str) -> tuple[int, int]:
        """(base_mode, custom_mode) for MAV_CMD_DO_SET_MODE / SET_MODE."""
        raise MavlinkInputError(f"mode {name!r}: cannot set modes on a {self.name} autopilot")


class ArduPilot(Firmware):
    """ArduPilot (Copter modes): item 0 is home, uploads are not atomic."""

    name = "ardupilot"
    item0_is_home = True
    intent_modes = {"HOLD": "BRAKE"}
    # ArduCopter's pre-arm checks depend on the mode (STABILIZE passes without a position
    # estimate): ask them in GUIDED, the mode the fleet manager arms in.
    arming_intent = "GUIDED"
    reports_readiness = True
    # attitude, horizontal and vertical velocity, absolute horizontal and vertical position,
    # predicted absolute horizontal position (what ArduCopter needs to arm: 0x33f when SITL is
    # ready); not constant-position mode (0x80) nor uninitialised (0x400)
    ekf_ready_flags = 0x237
    ekf_unready_flags = 0x480
    runs_prearm_checks = True

    def mode_name(self, base_mode: int, custom_mode: int) -> str:
        try:
            return CopterMode(custom_mode).name
        except ValueError:
            return f"CUSTOM({custom_mode})"

    def mode_args(self, name: str) -> tuple[int, int]:
        try:
            return int(MavModeFlag.CUSTOM_MODE_ENABLED), int(CopterMode[name.upper()])
        except KeyError:
            raise MavlinkInputError(
                f"mode {name!r}: not an ArduCopter mode ({', '.join(m.name for m in CopterMode)})"
            ) from None


class Px4(Firmware):
    """PX4: item 0 is a real item; custom_mode packs main and sub mode."""

    name = "px4"
    intent_modes = {
        "GUIDED": "OFFBOARD",
        "AUTO": "AUTO.MISSION",
        "HOLD": "AUTO.LOITER",
        "RTL": "AUTO.RTL",
        "LAND": "AUTO.LAND",
    }
    prearm_text_prefixes = ("Preflight", "Arming denied")

    def mode_name(self, base_mode: int, custom_mode: int) -> str:
        main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
        try:
            main_name = Px4MainMode(main).name
        except ValueError:
            return f"CUSTOM({custom_mode})"
        if main == Px4MainMode.AUTO:
            try:
                return f"AUTO.{Px4AutoSubMode(sub).name}"
            except ValueError:
                return f"AUTO.{sub}"
        return main_name

    def mode_args(self, name: str) -> tuple[int, int]:
        main_name, _, sub_name = name.upper().partition(".")
        try:
            main = Px4MainMode[main_name]
            sub = Px4AutoSubMode[sub_name] if sub_name else 0
        except KeyError:
            raise MavlinkInputError(f"mode {name!r}: not a PX4 mode") from None
        return int(MavModeFlag.CUSTOM_MODE_ENABLED), (main << 16) | (sub << 24)


_BY_AUTOPILOT: dict[int, Firmware] = {MavAutopilot.ARDUPILOTMEGA: ArduPilot(), MavAutopilot.PX4: Px4()}
GENERIC = Firmware()


def firmware_for(autopilot: int) -> Firmware:
    """The strategy for the HEARTBEAT's `autopilot` value."""
    return _BY_AUTOPILOT.get(autopilot, GENERIC)
