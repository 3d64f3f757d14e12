"""Firmware quirks as small strategies chosen from the HEARTBEAT's autopilot field.

Ground code asks for what it wants a vehicle to do in *flight intents* (`Intent`), and
`Autopilot.mode_for(intent)` names the firmware's mode for it:

    GUIDED  fly to the position targets the ground station sends (PX4: Hold, targets by
            MAV_CMD_DO_REPOSITION)
    AUTO    fly the uploaded mission
    HOLD    stop and hold position and altitude with no pilot (ArduCopter BRAKE: its LOITER
            is a pilot mode and descends without RC; PX4 Hold, AUTO.LOITER)
    RTL     return to launch
    LAND    land where it is
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum

from mavlink_io.enums import CopterMode, MavAutopilot, MavModeFlag, Px4AutoSubMode, Px4MainMode
from mavlink_io.errors import MavlinkInputError
from mavlink_io.failsafes import ARDUCOPTER_FAILSAFES, PX4_FAILSAFES, Failsafe


class Intent(StrEnum):
    """A flight intent (the module doc): what the ground asks, named by each firmware its way."""

    GUIDED = "GUIDED"
    AUTO = "AUTO"
    HOLD = "HOLD"
    RTL = "RTL"
    LAND = "LAND"


# float32 parameters come back a little off (NAV_ACC_RAD 0.3 reads 0.30000001).
_PARAM_SLACK = 1e-4


class Autopilot:
    """Generic MAVLink autopilot, the base of each firmware's strategy: item 0 is a real item,
    modes are not decoded."""

    name = "generic"
    # Whether mission item 0 is the vehicle's home position rather than a flown item.
    item0_is_home = False
    # Whether NAV_LAND's param4 (yaw) is kept only as a direction, read back -1 or 1.
    land_yaw_as_direction = False
    # The firmware's mode for each flight intent (a name not listed is taken as a mode name).
    intent_modes: Mapping[Intent, str] = {}
    # Readiness to arm, as a ground station judges it before flight:
    # the intent whose mode the pre-arm checks are asked in (None: leave the mode alone),
    arming_intent: Intent | None = None
    # whether SYS_STATUS's pre-arm bit, GPS_RAW_INT and EKF_STATUS_REPORT must all be heard,
    reports_readiness = False
    # EKF_STATUS_REPORT flags that must be set, and flags that must not (None: not checked),
    ekf_ready_flags: int | None = None
    ekf_unready_flags = 0
    # whether it answers MAV_CMD_RUN_PREARM_CHECKS with its failing checks as STATUSTEXTs,
    runs_prearm_checks = False
    # and how its STATUSTEXTs about failing checks begin.
    prearm_text_prefixes: tuple[str, ...] = ("PreArm:", "Arm:")
    # PARAM_VALUE carries integer parameters as their bytes rather than cast to float.
    param_bytewise = False
    # Fly to a point by MAV_CMD_DO_REPOSITION (acknowledged, altitude AMSL) rather than by
    # SET_POSITION_TARGET_GLOBAL_INT (GUIDED mode, altitude above home).
    reposition_by_command = False
    # How long after its upload the autopilot may still reject a mission by STATUSTEXT.
    mission_check_s = 0.0
    # The parameters `parameter_problems` judges (pre-flight reads them), and for some the
    # older name to read when the vehicle does not answer for the new one (-> the new name's
    # value: the old one's value times `factor`).
    checked_parameters: tuple[str, ...] = ()
    older_names: Mapping[str, tuple[str, float]] = {}
    # The parameter holding the waypoint acceptance radius (metres), None: not known.
    waypoint_radius_parameter: str | None = None
    # Failsafe actions pre-flight reads too (not answered for: not judged) and refuses when
    # one flies home (`failsafes.returning_problems`).
    failsafes: tuple[Failsafe, ...] = ()

    def mode_for(self, intent: Intent) -> str:
        """The mode name of this firmware for a flight intent."""
        return self.intent_modes.get(intent, intent)

    def mode_name(self, base_mode: int, custom_mode: int) -> str:
        return f"CUSTOM({custom_mode})" if base_mode & MavModeFlag.CUSTOM_MODE_ENABLED else "UNKNOWN"

    def mode_args(self, name: str) -> tuple[int, ...]:
        """The parameters of MAV_CMD_DO_SET_MODE (base mode, custom mode, ...) for mode `name`."""
        raise MavlinkInputError(f"mode {name!r}: cannot set modes on a {self.name} autopilot")

    def takeoff_alt(self, alt_m: float, home_alt_msl_m: float) -> float:
        """MAV_CMD_NAV_TAKEOFF's param7 for a climb to `alt_m` above home."""
        return alt_m

    def rejects_mission(self, text: str) -> bool:
        """Whether a STATUSTEXT says the autopilot will not fly the mission it holds."""
        return False

    def parameter_problems(
        self, values: Mapping[str, float], *, altitude_m: float, accept_radius_m: float, position_error_m: float
    ) -> list[str]:
        """Why these parameter values would make a plan flown at `altitude_m` fail or lose its
        guarantee (waypoints counted reached within `accept_radius_m`; a plan that holds for
        drones anywhere within `position_error_m` of their points, 0: a point plan); one line each."""
        return self.radius_problems(values, position_error_m)

    def radius_problems(self, values: Mapping[str, float], position_error_m: float) -> list[str]:
        """A waypoint radius wider than the plan's position error M: the autopilot would count a
        waypoint reached (and turn) farther from it than the plan allows. A point plan (M = 0)
        promises nothing under position error, and is not judged so."""
        name = self.waypoint_radius_parameter
        radius = values.get(name) if name is not None else None
        if radius is None or position_error_m <= 0 or radius <= position_error_m + _PARAM_SLACK:
            return []
        return [
            f"{name} {radius:g} m is wider than the plan's position error {position_error_m:g} m: the autopilot "
            f"would count a waypoint reached up to {radius:g} m from it; set {name} to at most {position_error_m:g}"
        ]


class ArduPilot(Autopilot):
    """ArduPilot (Copter modes): item 0 is home, uploads are not atomic."""

    name = "ardupilot"
    item0_is_home = True
    land_yaw_as_direction = True  # AP_Mission: param4 = loiter_ccw ? -1 : 1
    intent_modes = {Intent.HOLD: "BRAKE"}
    # ArduCopter's pre-arm checks depend on the mode (STABILIZE passes without a position
    # estimate): ask them in GUIDED, the mode the fleet manager arms in.
    arming_intent = Intent.GUIDED
    reports_readiness = True
    # attitude, horizontal and vertical velocity, absolute horizontal and vertical position,
    # predicted absolute horizontal position (what ArduCopter needs to arm: 0x33f when SITL is
    # ready); not constant-position mode (0x80) nor uninitialised (0x400)
    ekf_ready_flags = 0x237
    ekf_unready_flags = 0x480
    runs_prearm_checks = True
    # ArduCopter 4.7 and later: WP_RADIUS_M in metres; older firmware WPNAV_RADIUS in centimetres.
    checked_parameters = ("WP_RADIUS_M",)
    older_names = {"WP_RADIUS_M": ("WPNAV_RADIUS", 0.01)}
    waypoint_radius_parameter = "WP_RADIUS_M"
    failsafes = ARDUCOPTER_FAILSAFES

    def mode_name(self, base_mode: int, custom_mode: int) -> str:
        try:
            return CopterMode(custom_mode).name
        except ValueError:
            return f"CUSTOM({custom_mode})"

    def mode_args(self, name: str) -> tuple[int, ...]:
        try:
            return int(MavModeFlag.CUSTOM_MODE_ENABLED), int(CopterMode[name.upper()])
        except KeyError:
            raise MavlinkInputError(
                f"mode {name!r}: not an ArduCopter mode ({', '.join(m.name for m in CopterMode)})"
            ) from None


class Px4(Autopilot):
    """PX4: item 0 is a real item; custom_mode packs main and sub mode (DO_SET_MODE takes them
    apart, in param2 and param3); GUIDED is Hold flown to points by DO_REPOSITION (OFFBOARD
    needs a setpoint stream); take-off and reposition altitudes are AMSL; it checks a
    mission's feasibility after the upload and says so only in a STATUSTEXT ("Mission
    rejected: ..."), refusing AUTO.MISSION afterwards."""

    name = "px4"
    intent_modes = {
        Intent.GUIDED: "AUTO.LOITER",
        Intent.AUTO: "AUTO.MISSION",
        Intent.HOLD: "AUTO.LOITER",
        Intent.RTL: "AUTO.RTL",
        Intent.LAND: "AUTO.LAND",
    }
    prearm_text_prefixes = ("Preflight", "Arming denied")
    param_bytewise = True
    reposition_by_command = True
    mission_check_s = 1.0
    checked_parameters = ("NAV_ACC_RAD", "MIS_TAKEOFF_ALT", "RTL_RETURN_ALT")
    waypoint_radius_parameter = "NAV_ACC_RAD"
    failsafes = PX4_FAILSAFES
    # PX4's mission feasibility checks (navigator's MissionFeasibilityChecker) begin so.
    _REJECTIONS = (
        "Mission rejected",
        "Geofence violation for waypoint",
        "First waypoint too far",
        "Distance between waypoints too far",
    )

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

    def mode_args(self, name: str) -> tuple[int, ...]:
        main_name, _, sub_name = name.upper().partition(".")
        try:
            main = Px4MainMode[main_name]
            sub = Px4AutoSubMode[sub_name] if sub_name else 0
        except KeyError:
            raise MavlinkInputError(f"mode {name!r}: not a PX4 mode") from None
        return int(MavModeFlag.CUSTOM_MODE_ENABLED), int(main), int(sub)

    def takeoff_alt(self, alt_m: float, home_alt_msl_m: float) -> float:
        return home_alt_msl_m + alt_m

    def rejects_mission(self, text: str) -> bool:
        return text.startswith(self._REJECTIONS)

    def parameter_problems(
        self, values: Mapping[str, float], *, altitude_m: float, accept_radius_m: float, position_error_m: float
    ) -> list[str]:
        out = []
        acc = values.get("NAV_ACC_RAD")
        if acc is not None and acc > altitude_m - 1.0 + _PARAM_SLACK:
            out.append(
                f"NAV_ACC_RAD {acc:g} m: PX4 rejects a take-off to {altitude_m:g} m unless it is at least "
                f"1 m above NAV_ACC_RAD ('Mission rejected: Takeoff altitude too low!'); set it to at most "
                f"{altitude_m - 1.0:g} (sitl_configs/px4 sets 0.3)"
            )
        elif position_error_m > 0:
            out += self.radius_problems(values, position_error_m)
        elif acc is not None and acc > accept_radius_m + _PARAM_SLACK:
            out.append(
                f"NAV_ACC_RAD {acc:g} m is wider than the waypoint radius the plan needs ({accept_radius_m:g} m): "
                "PX4 would turn before the peek points; set it to at most that"
            )
        for name, what in (
            ("MIS_TAKEOFF_ALT", "PX4 climbs at least that high on take-off"),
            ("RTL_RETURN_ALT", "a return to launch (the end, an abort, a lost link) would climb to it"),
        ):
            v = values.get(name)
            if v is not None and v > altitude_m + _PARAM_SLACK:
                out.append(
                    f"{name} {v:g} m is above the flight altitude {altitude_m:g} m: {what}; "
                    f"set it to at most {altitude_m:g} (sitl_configs/px4)"
                )
        return out


_BY_AUTOPILOT: dict[int, Autopilot] = {MavAutopilot.ARDUPILOTMEGA: ArduPilot(), MavAutopilot.PX4: Px4()}
GENERIC = Autopilot()


def firmware_for(autopilot: int) -> Autopilot:
    """The strategy for the HEARTBEAT's `autopilot` value."""
    return _BY_AUTOPILOT.get(autopilot, GENERIC)
