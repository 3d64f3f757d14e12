"""Asking vehicles for the telemetry a ground station reads.

ArduCopter sends nothing but HEARTBEAT (and events: STATUSTEXT, MISSION_ITEM_REACHED, command
and mission replies) on any of its ports until a ground station asks: its stream rates
(MAVn_*, SRn_* before 4.7) default to 0. MAVProxy and QGroundControl ask, and so does every
link of ours: `StreamRequester` is a sans-IO machine on a ground link that, for every
autopilot heard, sends MAV_CMD_SET_MESSAGE_INTERVAL for each wanted message.

    per vehicle (sysid, compid), per wanted message:
      heard HEARTBEAT, message not seen for `stale_s` (at least 2.5 periods), not asked for
      `retry_s` (doubling while it does not come)  -> ask again
      COMMAND_ACK(SET_MESSAGE_INTERVAL) UNSUPPORTED/DENIED/FAILED, or `legacy_after`
      requests never acknowledged  -> that vehicle is asked with REQUEST_DATA_STREAM instead
        (older firmware), for the stream groups holding the wanted messages

Asking again whenever a wanted message stops coming also covers a vehicle that rebooted (it
forgets what it was asked) and requests lost on the way.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from mavlink_io.codec import Message, mavlink
from mavlink_io.enums import MavAutopilot, MavResult, MavType
from mavlink_io.mission_item import MavCmd

SYS_STATUS, GPS_RAW_INT, ATTITUDE, GLOBAL_POSITION_INT, MISSION_CURRENT = 1, 24, 30, 33, 42
VFR_HUD, BATTERY_STATUS, EKF_STATUS_REPORT = 74, 147, 193
SIMSTATE = 164  # ardupilotmega: the simulated true position, from ArduPilot SITL only

# What our ground stations read, in messages per second of the vehicle's time: position,
# battery and mission progress (the console, the fleet manager) and readiness (pre-flight).
DEFAULT_RATES_HZ: Mapping[int, float] = {
    SYS_STATUS: 1.0,
    GPS_RAW_INT: 1.0,
    GLOBAL_POSITION_INT: 4.0,
    MISSION_CURRENT: 2.0,
    EKF_STATUS_REPORT: 1.0,
}
# MAV_DATA_STREAM groups (REQUEST_DATA_STREAM) as ArduPilot fills them, for the messages above.
DATA_STREAM_OF = {
    SYS_STATUS: 2,  # EXTENDED_STATUS
    GPS_RAW_INT: 2,
    MISSION_CURRENT: 2,
    GLOBAL_POSITION_INT: 6,  # POSITION
    ATTITUDE: 10,  # EXTRA1
    VFR_HUD: 11,  # EXTRA2
    BATTERY_STATUS: 12,  # EXTRA3
    EKF_STATUS_REPORT: 12,
}
_REFUSED = (MavResult.UNSUPPORTED, MavResult.DENIED, MavResult.FAILED)
SILENT_S = 3.0  # no heartbeat for this long: the vehicle is not asked


@dataclass
class _Vehicle:
    heard_s: float
    seen: dict[int, float] = field(default_factory=dict)  # message id -> last seen
    asked: dict[int, float] = field(default_factory=dict)  # message id -> last asked
    tries: dict[int, int] = field(default_factory=dict)  # message id -> asks since last seen
    unanswered: int = 0
    refused: bool = False
    legacy: bool = False
    silent: bool = False  # no heartbeat for SILENT_S: not asked until heard again


class StreamRequester:
    """Keeps every autopilot on the link sending `rates_hz` (message id -> Hz)."""

    def __init__(
        self,
        rates_hz: Mapping[int, float] = DEFAULT_RATES_HZ,
        *,
        own_sysid: int = 255,
        own_compid: int = 190,
        stale_s: float = 1.5,
        retry_s: float = 2.0,
        legacy_after: int = 3,
    ):
        self.rates_hz = dict(rates_hz)
        self.own = (own_sysid, own_compid)
        self.stale_s = stale_s
        self.retry_s = retry_s
        self.legacy_after = legacy_after
        self._vehicles: dict[tuple[int, int], _Vehicle] = {}

    def set_rate(self, msg_id: int, hz: float) -> None:
        """Asks every vehicle for `msg_id` at `hz` from now on (0: stop asking for it)."""
        if hz > 0:
            self.rates_hz[msg_id] = hz
        else:
            self.rates_hz.pop(msg_id, None)
        for v in self._vehicles.values():
            v.asked.pop(msg_id, None)
            v.seen.pop(msg_id, None)

    def handle(self, msg: Message, now: float) -> None:
        h = msg._header
        key = (h.srcSystem, h.srcComponent)
        if msg._type == "HEARTBEAT":
            if msg.type != MavType.GCS and msg.autopilot != MavAutopilot.INVALID:
                found = self._vehicles.setdefault(key, _Vehicle(now))
                found.heard_s, found.silent = now, False
            return
        v = self._vehicles.get(key)
        if v is None:
            return
        v.seen[msg.get_msgId()] = now
        v.tries.pop(msg.get_msgId(), None)
        if (
            msg._type == "COMMAND_ACK"
            and msg.command == MavCmd.SET_MESSAGE_INTERVAL
            and getattr(msg, "target_system", 0) in (0, self.own[0])
        ):
            v.unanswered = 0
            v.refused |= msg.result in _REFUSED

    def poll(self, now: float) -> list[Message]:
        out: list[Message] = []
        for (sysid, compid), v in self._vehicles.items():
            v.silent = now - v.heard_s > SILENT_S
            if v.silent:
                continue
            due = [mid for mid in self.rates_hz if now >= self._due(v, mid)]
            if not due:
                continue
            if not v.legacy and not any(m in v.seen for m in self.rates_hz):
                # refused, or never answered: older firmware without SET_MESSAGE_INTERVAL
                v.legacy = v.refused or v.unanswered >= self.legacy_after * len(self.rates_hz)
            for mid in due:
                v.asked[mid] = now
                v.tries[mid] = v.tries.get(mid, 0) + 1
            out += self._legacy(sysid, compid, due) if v.legacy else self._intervals(sysid, compid, due, v)
        return out

    def _intervals(self, sysid: int, compid: int, due: list[int], v: _Vehicle) -> list[Message]:
        v.unanswered += len(due)
        return [
            mavlink.MAVLink_command_long_message(
                sysid, compid, MavCmd.SET_MESSAGE_INTERVAL, 0, mid, 1e6 / self.rates_hz[mid], 0, 0, 0, 0, 0
            )
            for mid in due
        ]

    def _legacy(self, sysid: int, compid: int, due: list[int]) -> list[Message]:
        groups: dict[int, float] = {}
        for mid in due:
            stream = DATA_STREAM_OF.get(mid)
            if stream is not None:
                groups[stream] = max(groups.get(stream, 0.0), self.rates_hz[mid])
        return [
            mavlink.MAVLink_request_data_stream_message(sysid, compid, stream, max(1, round(hz)), 1)
            for stream, hz in sorted(groups.items())
        ]

    def _due(self, v: _Vehicle, mid: int) -> float:
        """When to ask for `mid` again: once it is stale, backing off while it does not come
        (a message the vehicle does not have)."""
        backoff = self.retry_s * 2 ** min(max(v.tries.get(mid, 0) - 1, 0), 4)
        stale = max(self.stale_s, 2.5 / self.rates_hz[mid])  # a few periods late, not a mere jitter
        return max(v.seen.get(mid, float("-inf")) + stale, v.asked.get(mid, float("-inf")) + backoff)

    def next_deadline(self) -> float | None:
        times = [self._due(v, mid) for v in self._vehicles.values() if not v.silent for mid in self.rates_hz]
        return min(times, default=None)
