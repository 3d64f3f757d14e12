"""How the mock names its flight modes on the wire: ArduCopter custom modes or PX4 main/sub
modes. Internally the mock always uses `CopterMode`. The firmwares' own parameter defaults live
here too (those of ArduCopter 4.8 SITL with ArduPilot's copter.parm, and of PX4 v1.12's SIH
quadrotor, as read back from them)."""

from __future__ import annotations

from typing import Protocol

from mavlink_io.enums import CopterMode, MavAutopilot, MavParamType, Px4AutoSubMode, Px4MainMode

_REAL, _INT, _I8 = MavParamType.REAL32, MavParamType.INT32, MavParamType.INT8


class Flavour(Protocol):
    name: str
    autopilot: MavAutopilot
    prearm_text: str

    def custom_mode(self, mode: CopterMode) -> int: ...

    def mode_from(self, custom_mode: int) -> CopterMode | None: ...

    def refusal(self, check: str, *, arming: bool) -> str:
        """The STATUSTEXT for a failing pre-arm `check`: answering an arm command, or reported."""
        ...


class ArduCopterFlavour:
    name = "ardupilot"
    autopilot = MavAutopilot.ARDUPILOTMEGA
    prearm_text = "PreArm: Need Position Estimate"
    # ArduCopter 4.8 SITL's failsafes with ArduPilot's Tools/autotest/default_params/copter.parm
    # (PARAM_REQUEST_LIST; FS_THR_ENABLE 1 is also the firmware's own default).
    DEFAULT_PARAMS: dict[str, tuple[float, int]] = {
        "BATT_FS_LOW_ACT": (0, _I8),
        "BATT_FS_CRT_ACT": (0, _I8),
        "FS_THR_ENABLE": (1, _I8),
        "FS_GCS_ENABLE": (0, _I8),
        "FS_DR_ENABLE": (2, _I8),
    }

    def refusal(self, check: str, *, arming: bool) -> str:
        return f"{'Arm' if arming else 'PreArm'}: {check}"  # as ArduCopter 4.8 words both

    def custom_mode(self, mode: CopterMode) -> int:
        return int(mode)

    def mode_from(self, custom_mode: int) -> CopterMode | None:
        try:
            return CopterMode(custom_mode)
        except ValueError:
            return None


def _px4(main: int, sub: int = 0) -> int:
    return (int(main) << 16) | (int(sub) << 24)


class Px4Flavour:
    name = "px4"
    autopilot = MavAutopilot.PX4
    prearm_text = "Arming denied: Resolve system health failures first"
    _TO_PX4 = {
        CopterMode.STABILIZE: _px4(Px4MainMode.MANUAL),  # PX4 boots in MANUAL
        CopterMode.ALT_HOLD: _px4(Px4MainMode.ALTCTL),
        CopterMode.POSHOLD: _px4(Px4MainMode.POSCTL),
        CopterMode.GUIDED: _px4(Px4MainMode.OFFBOARD),
        CopterMode.AUTO: _px4(Px4MainMode.AUTO, Px4AutoSubMode.MISSION),
        CopterMode.BRAKE: _px4(Px4MainMode.AUTO, Px4AutoSubMode.LOITER),  # Hold: keeps position and altitude
        CopterMode.RTL: _px4(Px4MainMode.AUTO, Px4AutoSubMode.RTL),
        CopterMode.LAND: _px4(Px4MainMode.AUTO, Px4AutoSubMode.LAND),
    }
    _FROM_PX4 = {v: k for k, v in _TO_PX4.items()}
    TAKEOFF = _px4(Px4MainMode.AUTO, Px4AutoSubMode.TAKEOFF)
    # PX4 v1.12 SIH quadrotor (airframe 10040) defaults, as PARAM_VALUE gave them.
    DEFAULT_PARAMS: dict[str, tuple[float, int]] = {
        "NAV_ACC_RAD": (2.0, _REAL),
        "NAV_MC_ALT_RAD": (0.8, _REAL),
        "MIS_TAKEOFF_ALT": (2.5, _REAL),
        "RTL_RETURN_ALT": (30.0, _REAL),
        "RTL_DESCEND_ALT": (10.0, _REAL),
        "MPC_XY_CRUISE": (5.0, _REAL),
        "MPC_ACC_HOR": (3.0, _REAL),  # with MPC_ACC_HOR_MAX and MPC_JERK_AUTO: how far ahead the fence is checked
        "MPC_ACC_HOR_MAX": (5.0, _REAL),
        "MPC_JERK_AUTO": (4.0, _REAL),
        "COM_LOW_BAT_ACT": (0, _INT),
        "NAV_DLL_ACT": (0, _INT),
        "NAV_RCL_ACT": (2, _INT),
        "COM_RCL_EXCEPT": (0, _INT),
        "COM_DL_LOSS_T": (10, _INT),
        "COM_RC_IN_MODE": (1, _INT),
        "COM_DISARM_PRFLT": (10.0, _REAL),
        "SIM_BAT_DRAIN": (60.0, _REAL),
        "SIM_BAT_MIN_PCT": (50.0, _REAL),
        "GF_ACTION": (2, _INT),  # geofence breach: Hold mode
    }

    def refusal(self, check: str, *, arming: bool) -> str:
        return self.prearm_text

    def custom_mode(self, mode: CopterMode) -> int:
        return self._TO_PX4[mode]

    def mode_from(self, custom_mode: int) -> CopterMode | None:
        return self._FROM_PX4.get(custom_mode & 0xFFFF0000)

    def mode_from_command(self, main: int, sub: int) -> CopterMode | None:
        """The mode of DO_SET_MODE's param2 (main) and param3 (sub), each read as a byte."""
        main, sub = main & 0xFF, sub & 0xFF  # PX4's commander casts them to uint8_t
        return self._FROM_PX4.get(_px4(main, sub if main == Px4MainMode.AUTO else 0))


FLAVOURS: dict[str, Flavour] = {"ardupilot": ArduCopterFlavour(), "px4": Px4Flavour()}
