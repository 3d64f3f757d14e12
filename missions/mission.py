"""A drone's mission: typed items for one firmware flavour, and its wire form."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from mavlink_io import firmware
from mavlink_io.enums import MavAutopilot
from mavlink_io.mission_item import MissionItem
from missions.items import Home, Item


class Firmware(str, Enum):
    """The autopilot flavour missions are written for; its quirks (ArduPilot missions start
    with the home item at seq 0, PX4's do not) are mavlink_io's strategy for it (`quirks`)."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"

    @property
    def autopilot(self) -> MavAutopilot:
        return MavAutopilot.ARDUPILOTMEGA if self is Firmware.ARDUPILOT else MavAutopilot.PX4

    @property
    def quirks(self) -> firmware.Autopilot:
        return firmware.firmware_for(self.autopilot)

    @property
    def has_home_item(self) -> bool:
        return self.quirks.item0_is_home

    @classmethod
    def from_autopilot(cls, autopilot: int) -> Firmware | None:
        """The flavour for a HEARTBEAT `autopilot` value, None if neither."""
        return next((f for f in cls if f.autopilot == autopilot), None)


class End(str, Enum):
    """What a drone does after its last plan waypoint (HOME: `fleet run`'s end only, flown by
    the ground station: back along a flyable route to where it took off, then land)."""

    HOLD = "hold"
    LAND = "land"
    RTL = "rtl"
    HOME = "home"


@dataclass(frozen=True)
class Mission:
    """`items` exclude the home item; `vehicle_items` is what the vehicle stores, seq 0 first."""

    drone: str
    firmware: Firmware
    home: Home
    items: tuple[Item, ...]

    @property
    def vehicle_items(self) -> tuple[Item, ...]:
        return ((self.home,) if self.firmware.has_home_item else ()) + self.items

    def to_wire(self) -> list[MissionItem]:
        """The MISSION_ITEM_INT list to upload, seq 0 first."""
        return [item.to_wire(seq) for seq, item in enumerate(self.vehicle_items)]
