"""Heartbeat and link liveness.

Both sides: `HeartbeatEmitter` sends HEARTBEAT every `period_s`. Ground side: `LinkMonitor`
tracks every (sysid, compid) heard and reports, as `LinkEvent`s, when a system is found, lost
(no heartbeat for `timeout_s`), regained, or heard from two origins at once (a duplicate
sysid on one link: reported, not merged).

    LinkMonitor transitions, per (sysid, compid):
      (unknown) --HEARTBEAT--> ALIVE    emits FOUND
      ALIVE     --timeout----> LOST     emits LOST
      LOST      --HEARTBEAT--> ALIVE    emits REGAINED
      ALIVE     --HEARTBEAT from a second origin, or another autopilot/type--> emits DUPLICATE
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass
from enum import Enum

from mavlink_io.codec import Message


class HeartbeatEmitter:
    """Sends the message built by `build()` every `period_s`; `enabled` switches it off."""

    def __init__(self, build: Callable[[], Message], period_s: float = 1.0):
        self._build = build
        self.period_s = period_s
        self.enabled = True
        self._due: float | None = None

    def handle(self, msg: Message, now: float) -> None:
        """Heartbeats do not react to incoming messages."""

    def reset(self) -> None:
        """The next poll sends one (e.g. right after a boot)."""
        self._due = None

    def poll(self, now: float) -> list[Message]:
        if not self.enabled:
            self._due = None
            return []
        if self._due is None or now >= self._due:
            self._due = now + self.period_s if self._due is None else max(self._due + self.period_s, now)
            return [self._build()]
        return []

    def next_deadline(self) -> float | None:
        return self._due if self.enabled else None


class LinkEventKind(Enum):
    FOUND = "found"
    LOST = "lost"
    REGAINED = "regained"
    DUPLICATE = "duplicate"


@dataclass(frozen=True)
class LinkEvent:
    kind: LinkEventKind
    sysid: int
    compid: int
    at_s: float


@dataclass
class _Peer:
    last_s: float
    origin: Hashable
    identity: tuple[int, int]  # (autopilot, type)
    alive: bool = True
    duplicate_reported: bool = False


class LinkMonitor:
    """Liveness of every system heard on one link; ignores heartbeats of `ignore_types`."""

    def __init__(self, timeout_s: float = 3.5, *, ignore_types: frozenset[int] = frozenset({6})):
        self.timeout_s = timeout_s
        self._ignore = ignore_types
        self._peers: dict[tuple[int, int], _Peer] = {}
        self._events: list[LinkEvent] = []

    def handle(self, msg: Message, now: float, origin: Hashable = None) -> None:
        if msg._type != "HEARTBEAT" or msg.type in self._ignore:
            return
        key = (msg._header.srcSystem, msg._header.srcComponent)
        identity = (msg.autopilot, msg.type)
        peer = self._peers.get(key)
        if peer is None:
            self._peers[key] = _Peer(now, origin, identity)
            self._events.append(LinkEvent(LinkEventKind.FOUND, *key, now))
            return
        if peer.alive and (origin != peer.origin or identity != peer.identity):
            if not peer.duplicate_reported:
                peer.duplicate_reported = True
                self._events.append(LinkEvent(LinkEventKind.DUPLICATE, *key, now))
        elif not peer.alive:
            peer.alive = True
            self._events.append(LinkEvent(LinkEventKind.REGAINED, *key, now))
        peer.last_s, peer.origin, peer.identity = now, origin, identity

    def poll(self, now: float) -> list[Message]:
        for key, peer in self._peers.items():
            if peer.alive and now - peer.last_s >= self.timeout_s:
                peer.alive = False
                peer.duplicate_reported = False
                self._events.append(LinkEvent(LinkEventKind.LOST, *key, now))
        return []

    def next_deadline(self) -> float | None:
        times = [p.last_s + self.timeout_s for p in self._peers.values() if p.alive]
        return min(times, default=None)

    def events(self) -> list[LinkEvent]:
        """The events since the last call."""
        out, self._events = self._events, []
        return out

    def alive(self, sysid: int, compid: int = 1) -> bool:
        peer = self._peers.get((sysid, compid))
        return peer is not None and peer.alive

    def last_heard_s(self, sysid: int, compid: int = 1) -> float | None:
        peer = self._peers.get((sysid, compid))
        return None if peer is None else peer.last_s

    def systems(self) -> list[tuple[int, int]]:
        return sorted(self._peers)


def gcs_heartbeat() -> Message:
    """The HEARTBEAT a ground station sends (MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID)."""
    from mavlink_io.codec import mavlink

    return mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
