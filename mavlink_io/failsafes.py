"""The autopilots' failsafe actions, and which of them fly home: outdoors the safe choice,
indoors a flight straight through walls (RTL climbs to its altitude and flies a line home).

Each `Failsafe` names one parameter, what its values mean in that firmware, the values that
return home (RTL, SmartRTL, DO_LAND_START "or RTL") and the value to set indoors (land where it
is). Names, values and defaults as in ArduCopter 4.8 (`ArduCopter/Parameters.cpp`,
`AP_BattMonitor_Params.cpp`; defaults read back from its SITL) and PX4 v1.12
(`commander_params.c`; defaults read back from its SIH).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from mavlink_io.enums import MavParamType


@dataclass(frozen=True)
class Failsafe:
    name: str
    trigger: str  # what sets it off ("on a low battery")
    meanings: Mapping[int, str]  # value -> the action, as the firmware's metadata words it
    returns: frozenset[int]  # the values whose action flies home
    indoor: int  # what `--set-failsafes` sets: land where it is
    param_type: int  # MAV_PARAM_TYPE for PARAM_SET

    def meaning(self, value: float) -> str:
        return self.meanings.get(int(value), "not a documented value")


def returning_problems(failsafes: tuple[Failsafe, ...], values: Mapping[str, float]) -> list[str]:
    """One line per failsafe whose value read from the vehicle flies home; failsafes not
    answered for (not in `values`) are not judged (older firmware lacks some)."""
    out = []
    for f in failsafes:
        v = values.get(f.name)
        if v is None or int(v) not in f.returns:
            continue
        out.append(
            f"{f.name} {v:g} ({f.meaning(v)}) {f.trigger}: a return to launch flies straight home, "
            f"through walls indoors; set it to {f.indoor} ({f.meaning(f.indoor)}), or fleet run --set-failsafes"
        )
    return out


_I8, _I32 = MavParamType.INT8, MavParamType.INT32

# ArduCopter's FailsafeAction (battery, dead reckoning): 7 brake or land is accepted by the
# code (Copter::do_failsafe_action) though only recent metadata lists it.
_COPTER_ACTIONS = {
    0: "none",
    1: "land",
    2: "RTL",
    3: "SmartRTL or RTL",
    4: "SmartRTL or land",
    5: "terminate",
    6: "auto DO_LAND_START or RTL",
    7: "brake or land",
}
_COPTER_RETURNS = frozenset({2, 3, 4, 6})

ARDUCOPTER_FAILSAFES = (
    Failsafe("BATT_FS_LOW_ACT", "on a low battery", _COPTER_ACTIONS, _COPTER_RETURNS, 1, _I8),
    Failsafe("BATT_FS_CRT_ACT", "on a critical battery", _COPTER_ACTIONS, _COPTER_RETURNS, 1, _I8),
    Failsafe(
        "FS_THR_ENABLE",
        "on losing RC (throttle failsafe)",
        {
            0: "disabled",
            1: "always RTL",
            2: "continue the mission in auto, else RTL (removed in 4.0)",
            3: "always land",
            4: "SmartRTL or RTL",
            5: "SmartRTL or land",
            6: "auto DO_LAND_START or RTL",
            7: "brake or land",
        },
        frozenset({1, 2, 4, 5, 6}),
        3,
        _I8,
    ),
    Failsafe(
        "FS_GCS_ENABLE",
        "on losing the ground station",
        {
            0: "disabled",
            1: "RTL",
            2: "RTL or continue the mission in auto (removed in 4.0)",
            3: "SmartRTL or RTL",
            4: "SmartRTL or land",
            5: "land",
            6: "auto DO_LAND_START or RTL",
            7: "brake or land",
        },
        frozenset({1, 2, 3, 4, 6}),
        5,
        _I8,
    ),
    Failsafe(
        "FS_DR_ENABLE",
        "when the EKF starts dead reckoning (no position source)",
        {k: v for k, v in _COPTER_ACTIONS.items() if k in (0, 1, 2, 3, 4, 6)} | {0: "disabled"},
        _COPTER_RETURNS,
        1,
        _I8,
    ),
)

_PX4_LINK_ACTIONS = {0: "disabled", 1: "hold", 2: "return", 3: "land", 5: "terminate", 6: "lockdown"}

PX4_FAILSAFES = (
    Failsafe(
        "COM_LOW_BAT_ACT",
        "on a low battery",
        {0: "warning", 1: "return", 2: "land", 3: "return at critical, land at emergency level"},
        frozenset({1, 3}),
        2,
        _I32,
    ),
    Failsafe("NAV_DLL_ACT", "on losing the ground station", _PX4_LINK_ACTIONS, frozenset({2}), 3, _I32),
    # v1.12: with no RC ever and no ground station either, the RC-loss action is taken unless
    # COM_RCL_EXCEPT exempts the mode (state_machine_helper.cpp, set_nav_state)
    Failsafe("NAV_RCL_ACT", "on losing RC (and, on v1.12, all links)", _PX4_LINK_ACTIONS, frozenset({2}), 3, _I32),
)
