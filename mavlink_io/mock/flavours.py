"""How the mock names its flight modes on the wire: ArduCopter custom modes or PX4 main/sub
modes. Internally the mock always uses `CopterMode`."""

from __future__ import annotations

from typing import Protocol

from mavlink_io.enums import CopterMode, MavAutopilot, Px4AutoSubMode, Px4MainMode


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

    def refusal(self, check: str, *, arming: bool) -> str:
        return f"{'Arm' if arming else 'PreArm'}: {check}"  # as ArduCopter 4.8 words both

    def custom_mode(self, mode: CopterMode) -> int:
        return int(mode)

    def mode_from(self, custom_mode: int) -> CopterMode | None:
        try:
            return CopterMode(custom_mode)
        except ValueError:
            return None


def _px4(main: Px4MainMode, sub: int = 0) -> int:
    return (int(main) << 16) | (int(sub) << 24)


class Px4Flavour:
    name = "px4"
    autopilot = MavAutopilot.PX4
    prearm_text = "Arming denied: Resolve system health failures first"
    _TO_PX4 = {
        CopterMode.STABILIZE: _px4(Px4MainMode.STABILIZED),
        CopterMode.GUIDED: _px4(Px4MainMode.OFFBOARD),
        CopterMode.AUTO: _px4(Px4MainMode.AUTO, Px4AutoSubMode.MISSION),
        CopterMode.BRAKE: _px4(Px4MainMode.AUTO, Px4AutoSubMode.LOITER),  # Hold: keeps position and altitude
        CopterMode.RTL: _px4(Px4MainMode.AUTO, Px4AutoSubMode.RTL),
        CopterMode.LAND: _px4(Px4MainMode.AUTO, Px4AutoSubMode.LAND),
    }
    _FROM_PX4 = {v: k for k, v in _TO_PX4.items()}

    def refusal(self, check: str, *, arming: bool) -> str:
        return self.prearm_text

    def custom_mode(self, mode: CopterMode) -> int:
        return self._TO_PX4[mode]

    def mode_from(self, custom_mode: int) -> CopterMode | None:
        return self._FROM_PX4.get(custom_mode & 0xFFFF0000)


FLAVOURS: dict[str, Flavour] = {"ardupilot": ArduCopterFlavour(), "px4": Px4Flavour()}
