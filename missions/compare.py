"""Item-by-item comparison of an uploaded mission with what the vehicle gives back.

Tolerances cover what autopilots do to stored items: float32 params, altitudes kept in
centimetres (ArduPilot), file frames vs their _INT twins, item 0 read back as the vehicle's
own home (ArduPilot), NAV_LAND's yaw kept only as a direction, -1 or 1 (ArduPilot), and items
without a position coming back with any frame and zeros.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mavlink_io.mission_item import UNSET_E7, MavCmd, MissionItem
from missions.items import int_frame

ALT_TOLERANCE_M = 0.011
E7_TOLERANCE = 1
_UNLOCATED = {MavCmd.DO_CHANGE_SPEED, MavCmd.NAV_RETURN_TO_LAUNCH}


def _name(command: int) -> str:
    try:
        return MavCmd(command).name
    except ValueError:
        return str(command)


def _position(item: MissionItem) -> str:
    if UNSET_E7 in (item.x, item.y):
        return "none (NaN or out of range)"
    return f"{item.x / 1e7:.7f},{item.y / 1e7:.7f}"


def _param_equal(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 1e-5 * max(1.0, abs(a))


def item_differences(
    sent: MissionItem, got: MissionItem, *, is_home: bool = False, land_yaw_as_direction: bool = False
) -> list[str]:
    """What differs between two items beyond rounding (empty: the same item)."""
    out: list[str] = []
    if got.command != sent.command:
        return [f"command {_name(got.command)}, expected {_name(sent.command)}"]
    if is_home:
        return out
    if bool(got.autocontinue) != bool(sent.autocontinue):
        out.append(f"autocontinue {got.autocontinue}, expected {sent.autocontinue}")
    for i in range(1, 5):
        a, b = getattr(sent, f"param{i}"), getattr(got, f"param{i}")
        if i == 4 and land_yaw_as_direction and sent.command == MavCmd.NAV_LAND:
            a = -1.0 if a < 0 else 1.0
        if not _param_equal(a, b):
            out.append(f"param{i} {b:g}, expected {a:g}")
    if sent.command in _UNLOCATED:
        return out
    if int_frame(got.frame) != int_frame(sent.frame):
        out.append(f"frame {got.frame}, expected {sent.frame}")
    if abs(got.x - sent.x) > E7_TOLERANCE or abs(got.y - sent.y) > E7_TOLERANCE:
        out.append(f"position {_position(got)}, expected {_position(sent)}")
    if not abs(got.z - sent.z) <= ALT_TOLERANCE_M:
        out.append(f"altitude {got.z:g} m, expected {sent.z:g} m")
    return out


def mission_differences(
    sent: Sequence[MissionItem], got: Sequence[MissionItem], *, item0_is_home: bool, land_yaw_as_direction: bool = False
) -> list[str]:
    """Every difference, as 'item SEQ (COMMAND): what', or the count mismatch."""
    if len(got) != len(sent):
        return [f"vehicle holds {len(got)} items, expected {len(sent)}"]
    out = []
    for s, g in zip(sent, got):
        for d in item_differences(
            s, g, is_home=item0_is_home and s.seq == 0, land_yaw_as_direction=land_yaw_as_direction
        ):
            out.append(f"item {s.seq} ({_name(s.command)}): {d}")
    return out
