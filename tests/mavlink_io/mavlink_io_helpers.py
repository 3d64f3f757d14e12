"""Shared builders for the mavlink_io tests: real codecs, in-memory links, sample missions."""

from __future__ import annotations

import random

from mavlink_io.codec import Codec, mavlink
from mavlink_io.memory import LossyWire, MemoryLink, Node
from mavlink_io.mission_item import MavCmd, MissionItem

GCS = (255, 190)
VEHICLE = (1, 1)


def waypoints(n: int, lat0: float = 47.397742, lon0: float = 8.545594) -> list[MissionItem]:
    return [
        MissionItem.at(
            i,
            MavCmd.NAV_WAYPOINT,
            lat0 + i * 1e-5,
            lon0 - i * 2e-5,
            10.0 + i % 7,
            params=(float(i % 3), 2.0, 0.0, float(i % 360)),
        )
        for i in range(n)
    ]


def pair(vehicle_machines, *, loss=0.0, duplicate=0.0, jitter_s=0.0, seed=1, vehicle_codec=None, ground_codec=None):
    """(ground node, vehicle node, link) wired through lossy wires with one seeded rng."""
    rng = random.Random(seed)
    ground = Node(ground_codec or Codec(*GCS))
    vehicle = Node(vehicle_codec or Codec(*VEHICLE), list(vehicle_machines))
    link = MemoryLink(
        ground, vehicle, wire=lambda i, j: LossyWire(rng, loss=loss, duplicate=duplicate, jitter_s=jitter_s)
    )
    return ground, vehicle, link


def from_vehicle(msg, sysid=1, compid=1):
    """`msg` as the ground decodes it when `sysid` sent it (real bytes through the codec)."""
    return Codec(255, 190).decode(Codec(sysid, compid).encode(msg))[0]


def from_ground(msg, sysid=255, compid=190):
    return Codec(1, 1).decode(Codec(sysid, compid).encode(msg))[0]


__all__ = ["GCS", "VEHICLE", "waypoints", "pair", "from_vehicle", "from_ground", "mavlink"]


class Once:
    """A ground machine that sends one message on the next poll."""

    def __init__(self, msg):
        self.msg = msg

    def handle(self, msg, now):
        pass

    def poll(self, now):
        out, self.msg = ([self.msg] if self.msg else []), None
        return out

    def next_deadline(self):
        return float("-inf") if self.msg else None
