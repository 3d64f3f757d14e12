"""Typed mission items and their conversion to and from the wire `MissionItem`.

Positions are held as the wire holds them (degrees * 1e7 integers), so files and uploads carry
exactly the same coordinates. Altitudes of flight items are relative to home; the home item's
altitude is AMSL.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from mavlink_io.mission_item import MavCmd, MavFrame, MissionItem

# MISSION_ITEM (file) frames and their MISSION_ITEM_INT (wire) equivalents.
_INT_FRAME: dict[int, int] = {
    MavFrame.GLOBAL: MavFrame.GLOBAL_INT,
    MavFrame.GLOBAL_RELATIVE_ALT: MavFrame.GLOBAL_RELATIVE_ALT_INT,
}
_FILE_FRAME: dict[int, int] = {v: k for k, v in _INT_FRAME.items()}


def int_frame(frame: int) -> int:
    """The MISSION_ITEM_INT frame for a file frame (GLOBAL_RELATIVE_ALT -> ..._INT)."""
    return int(_INT_FRAME.get(frame, frame))


def file_frame(frame: int) -> int:
    """The MISSION_ITEM frame ground-station files use for a wire frame."""
    return int(_FILE_FRAME.get(frame, frame))


@dataclass(frozen=True)
class Position:
    """WGS84 latitude/longitude in degrees * 1e7 and an altitude in metres."""

    lat_e7: int
    lon_e7: int
    alt_m: float

    @classmethod
    def from_deg(cls, lat_deg: float, lon_deg: float, alt_m: float) -> Position:
        return cls(round(lat_deg * 1e7), round(lon_deg * 1e7), float(alt_m))

    @property
    def lat_deg(self) -> float:
        return self.lat_e7 / 1e7

    @property
    def lon_deg(self) -> float:
        return self.lon_e7 / 1e7


@dataclass(frozen=True)
class _Located:
    position: Position
    command: ClassVar[MavCmd]
    frame: ClassVar[MavFrame] = MavFrame.GLOBAL_RELATIVE_ALT_INT

    def _params(self) -> tuple[float, float, float, float]:
        return (0.0, 0.0, 0.0, 0.0)

    def to_wire(self, seq: int) -> MissionItem:
        p = self.position
        return MissionItem(
            seq, self.frame, self.command, int(seq == 0), 1, *self._params(), p.lat_e7, p.lon_e7, p.alt_m
        )


@dataclass(frozen=True)
class Home(_Located):
    """Item 0 of an ArduPilot mission: the planned home, altitude AMSL."""

    command: ClassVar[MavCmd] = MavCmd.NAV_WAYPOINT
    frame: ClassVar[MavFrame] = MavFrame.GLOBAL_INT


@dataclass(frozen=True)
class Takeoff(_Located):
    """Climb to `position.alt_m` above home (copters take off vertically)."""

    command: ClassVar[MavCmd] = MavCmd.NAV_TAKEOFF


@dataclass(frozen=True)
class Waypoint(_Located):
    """Fly to `position`, stay there `hold_s` seconds (param1; a copter holds the point itself,
    so it settles on it instead of turning inside its acceptance radius), and continue."""

    hold_s: float = 0.0
    command: ClassVar[MavCmd] = MavCmd.NAV_WAYPOINT

    def _params(self) -> tuple[float, float, float, float]:
        return (float(self.hold_s), 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LoiterUnlimited(_Located):
    """Hold at `position` until the mission's current item is changed from outside."""

    command: ClassVar[MavCmd] = MavCmd.NAV_LOITER_UNLIM


@dataclass(frozen=True)
class Land(_Located):
    """Land at `position` (its altitude is ignored by the autopilots; we write 0)."""

    command: ClassVar[MavCmd] = MavCmd.NAV_LAND


@dataclass(frozen=True)
class ChangeSpeed:
    """Set the horizontal ground speed for the following legs."""

    speed_m_s: float
    command: ClassVar[MavCmd] = MavCmd.DO_CHANGE_SPEED
    frame: ClassVar[MavFrame] = MavFrame.MISSION
    _GROUND_SPEED: ClassVar[float] = 1.0
    _THROTTLE_UNCHANGED: ClassVar[float] = -1.0

    def to_wire(self, seq: int) -> MissionItem:
        return MissionItem(
            seq,
            self.frame,
            self.command,
            int(seq == 0),
            1,
            self._GROUND_SPEED,
            float(self.speed_m_s),
            self._THROTTLE_UNCHANGED,
            0.0,
            0,
            0,
            0.0,
        )


@dataclass(frozen=True)
class ReturnToLaunch:
    """Fly home and land there (the autopilot's RTL behaviour)."""

    command: ClassVar[MavCmd] = MavCmd.NAV_RETURN_TO_LAUNCH
    frame: ClassVar[MavFrame] = MavFrame.MISSION

    def to_wire(self, seq: int) -> MissionItem:
        return MissionItem(seq, self.frame, self.command, int(seq == 0), 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0)


Item = Home | Takeoff | Waypoint | LoiterUnlimited | Land | ChangeSpeed | ReturnToLaunch

_LOCATED: dict[int, type[Takeoff | Waypoint | LoiterUnlimited | Land]] = {
    cls.command: cls for cls in (Takeoff, Waypoint, LoiterUnlimited, Land)
}
_LOCATED_FRAMES = {MavFrame.GLOBAL_RELATIVE_ALT, MavFrame.GLOBAL_RELATIVE_ALT_INT}
_HOME_FRAMES = {MavFrame.GLOBAL, MavFrame.GLOBAL_INT}


class ItemError(ValueError):
    """A wire item that is not one of ours; `field` names the offending MISSION_ITEM field."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


def _check_params(item: MissionItem, expected: tuple[float, ...]) -> None:
    got = (item.param1, item.param2, item.param3, item.param4)
    for i, (g, e) in enumerate(zip(got, expected), start=1):
        if g != e:
            raise ItemError(
                f"param{i}", f"{MavCmd(item.command).name} with param{i} = {g:g} is not supported (expected {e:g})"
            )


def item_from_wire(item: MissionItem, *, home: bool = False) -> Item:
    """The typed item for a wire item (`home`: it is an ArduPilot item 0 / QGC home row)."""
    if home:
        if item.command != MavCmd.NAV_WAYPOINT:
            raise ItemError("command", f"home must be command {int(MavCmd.NAV_WAYPOINT)}, got {item.command}")
        if item.frame not in _HOME_FRAMES:
            raise ItemError("frame", f"home must be in frame GLOBAL (0), got {item.frame}")
        return Home(Position(item.x, item.y, float(item.z)))
    cls = _LOCATED.get(item.command)
    if cls is not None:
        if item.frame not in _LOCATED_FRAMES:
            raise ItemError(
                "frame", f"frame {item.frame} is not relative to home (use {int(MavFrame.GLOBAL_RELATIVE_ALT)})"
            )
        if cls is Waypoint:
            if not item.param1 >= 0:
                raise ItemError("param1", f"hold time must be 0 or more seconds, got {item.param1:g}")
            _check_params(item, (item.param1, 0.0, 0.0, 0.0))
            return Waypoint(Position(item.x, item.y, float(item.z)), float(item.param1))
        _check_params(item, (0.0, 0.0, 0.0, 0.0))
        return cls(Position(item.x, item.y, float(item.z)))
    if item.command == MavCmd.DO_CHANGE_SPEED:
        if not item.param2 > 0:
            raise ItemError("param2", f"speed must be positive, got {item.param2:g}")
        speed = ChangeSpeed(float(item.param2))
        _check_params(item, (ChangeSpeed._GROUND_SPEED, item.param2, ChangeSpeed._THROTTLE_UNCHANGED, 0.0))
        return speed
    if item.command == MavCmd.NAV_RETURN_TO_LAUNCH:
        return ReturnToLaunch()
    try:
        name = MavCmd(item.command).name
    except ValueError:
        name = str(item.command)
    raise ItemError("command", f"command {name} is not supported in Labyrinth missions")
