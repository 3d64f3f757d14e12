"""`MissionItem`: one MISSION_ITEM_INT on the wire, and the MAV_CMD / MAV_FRAME / mission type
values we use."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum

UNSET_E7 = 2**31 - 1
"""INT32_MAX: MISSION_ITEM_INT's x/y for "no value", where legacy MISSION_ITEM sends NaN."""


def e7(deg: float) -> int:
    """Degrees as MISSION_ITEM_INT's int32 x/y (degrees * 1e7); NaN, infinities and values past
    int32 (no latitude or longitude) become UNSET_E7."""
    if not math.isfinite(deg) or abs(deg) * 1e7 >= UNSET_E7:
        return UNSET_E7
    return round(deg * 1e7)


class MavCmd(IntEnum):
    """MAV_CMD values used by Labyrinth (mission items and commands)."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TURNS = 18
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_SET_MODE = 176
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179
    DO_REPOSITION = 192
    DO_SET_MISSION_CURRENT = 224
    PREFLIGHT_REBOOT_SHUTDOWN = 246
    MISSION_START = 300
    COMPONENT_ARM_DISARM = 400
    RUN_PREARM_CHECKS = 401
    SET_MESSAGE_INTERVAL = 511
    REQUEST_MESSAGE = 512
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002


class MavFrame(IntEnum):
    """MAV_FRAME values for mission items."""

    GLOBAL = 0
    LOCAL_NED = 1
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: which of the vehicle's item lists a transfer addresses."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


@dataclass(frozen=True)
class MissionItem:
    """The fields of MISSION_ITEM_INT; `x`/`y` are latitude/longitude in degrees * 1e7."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MissionType.MISSION

    @property
    def lat_deg(self) -> float:
        return self.x / 1e7

    @property
    def lon_deg(self) -> float:
        return self.y / 1e7

    @classmethod
    def at(
        cls,
        seq: int,
        command: int,
        lat_deg: float,
        lon_deg: float,
        alt_m: float,
        *,
        frame: int = MavFrame.GLOBAL_RELATIVE_ALT_INT,
        params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
        mission_type: int = MissionType.MISSION,
    ) -> MissionItem:
        """An item at a position given in degrees and metres (autocontinue on, not current)."""
        return cls(
            seq,
            frame,
            command,
            0,
            1,
            *params,
            round(lat_deg * 1e7),
            round(lon_deg * 1e7),
            alt_m,
            mission_type,
        )

    def with_seq(self, seq: int) -> MissionItem:
        return replace(self, seq=seq)
