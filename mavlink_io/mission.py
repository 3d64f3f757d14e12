"""Mission transfer microservice (MAVLink mission protocol), ground and vehicle side.

Ground side, one machine per operation: `MissionUpload`, `MissionDownload`, `MissionClear`,
`SetCurrent`. Each sends its first message on the first `poll`, resends the last message when
its deadline passes (`MissionTimeouts`), and ends DONE (`result`) or FAILED (`error`: a
`MissionAckError` carrying the MAV_MISSION_RESULT, or `MissionTimeout`).

    MissionUpload
      NEW         --poll--------------------------> WAIT_REQUEST  sends MISSION_COUNT
      WAIT_REQUEST--MISSION_REQUEST[_INT] seq<n-----> WAIT_REQUEST  sends MISSION_ITEM_INT seq
      WAIT_REQUEST--MISSION_ACK ACCEPTED, all sent--> DONE
      WAIT_REQUEST--MISSION_ACK error---------------> FAILED  MissionAckError(code)
      WAIT_REQUEST--timeout, retries left-----------> WAIT_REQUEST  resends last message
      WAIT_REQUEST--timeout, none left--------------> FAILED  MissionTimeout, sends ACK CANCELLED
    MissionDownload
      NEW         --poll--------------------------> WAIT_COUNT  sends MISSION_REQUEST_LIST
      WAIT_COUNT  --MISSION_COUNT 0-----------------> DONE        sends MISSION_ACK
      WAIT_COUNT  --MISSION_COUNT n-----------------> WAIT_ITEM   requests item 0
      WAIT_ITEM   --MISSION_ITEM[_INT] seq=next-----> WAIT_ITEM   requests next / DONE + ACK
      WAIT_ITEM   --item with another seq-----------> WAIT_ITEM   ignored (duplicate/reordered)
      DONE        --last item again-----------------> DONE        re-sends MISSION_ACK
      any         --MISSION_ACK error---------------> FAILED
    MissionClear: NEW --poll--> WAIT_ACK (MISSION_CLEAR_ALL) --ACK--> DONE / FAILED
    SetCurrent: MAV_CMD_DO_SET_MISSION_CURRENT; on UNSUPPORTED falls back to MISSION_SET_CURRENT,
      DONE when MISSION_CURRENT reports the requested seq.

Vehicle side: `MissionServer` keeps the vehicle's item lists (per mission type) and serves
uploads, downloads and clears; ArduCopter's observable behaviour is in `ServerQuirks`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from enum import Enum

from mavlink_io.codec import Message, mavlink
from mavlink_io.command import CommandSender
from mavlink_io.enums import MavMissionResult, MavResult
from mavlink_io.errors import MavlinkIOError, MissionAckError, MissionTimeout, MissionTransferError
from mavlink_io.mission_item import MavCmd, MavFrame, MissionItem, MissionType, e7

_ITEM_TYPES = ("MISSION_ITEM_INT", "MISSION_ITEM")
_REQUEST_TYPES = ("MISSION_REQUEST_INT", "MISSION_REQUEST")
_ANSWERS = frozenset({*_ITEM_TYPES, *_REQUEST_TYPES, "MISSION_COUNT", "MISSION_ACK"})


@dataclass(frozen=True)
class MissionTimeouts:
    """Spec defaults: 1.5 s for COUNT / REQUEST_LIST / CLEAR, 250 ms per item, 5 retries."""

    default_s: float = 1.5
    item_s: float = 0.25
    retries: int = 5


def _head(item: MissionItem) -> tuple:
    """The fields both item messages carry before the position, in wire order."""
    return (
        item.seq,
        item.frame,
        item.command,
        item.current,
        item.autocontinue,
        item.param1,
        item.param2,
        item.param3,
        item.param4,
    )


def item_to_int_msg(item: MissionItem, target: tuple[int, int]) -> Message:
    return mavlink.MAVLink_mission_item_int_message(*target, *_head(item), item.x, item.y, item.z, item.mission_type)


def item_to_float_msg(item: MissionItem, target: tuple[int, int]) -> Message:
    return mavlink.MAVLink_mission_item_message(
        *target, *_head(item), item.x / 1e7, item.y / 1e7, item.z, item.mission_type
    )


def item_from_msg(msg: Message) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT, or from legacy MISSION_ITEM (x/y in degrees)."""
    if msg._type == "MISSION_ITEM_INT":
        x, y = msg.x, msg.y
    else:
        x, y = e7(msg.x), e7(msg.y)
    return MissionItem(
        msg.seq,
        msg.frame,
        msg.command,
        msg.current,
        msg.autocontinue,
        msg.param1,
        msg.param2,
        msg.param3,
        msg.param4,
        x,
        y,
        msg.z,
        msg.mission_type,
    )


def _for_us(msg: Message, own_sysid: int | None) -> bool:
    """False for a message addressed to another system (0 and unaddressed pass)."""
    target = getattr(msg, "target_system", 0)
    return own_sysid is None or target in (0, own_sysid)


class Phase(Enum):
    NEW = "new"
    WAIT_REQUEST = "wait_request"
    WAIT_COUNT = "wait_count"
    WAIT_ITEM = "wait_item"
    WAIT_ACK = "wait_ack"
    WAIT_CURRENT = "wait_current"
    DONE = "done"
    FAILED = "failed"


class _Transfer:
    """What every ground-side operation shares: addressing, resend timer, outcome."""

    operation = ""

    def __init__(
        self, target: tuple[int, int], mission_type: int, timeouts: MissionTimeouts, own_sysid: int | None = None
    ):
        self.target = target
        self.own_sysid = own_sysid
        self.mission_type = int(mission_type)
        self.timeouts = timeouts
        self.phase = Phase.NEW
        self.error: MavlinkIOError | None = None
        self.result = None
        self._out: list[Message] = []
        self._answered = False  # the target said anything of the mission protocol to this transfer
        self._last: Message | None = None
        self._waiting_for = ""
        self._deadline: float | None = None
        self._retries = 0

    @property
    def done(self) -> bool:
        return self.phase in (Phase.DONE, Phase.FAILED)

    def _send(self, msg: Message, now: float, timeout_s: float, waiting_for: str, progress: bool = True) -> None:
        self._out.append(msg)
        self._last = msg
        self._deadline = now + timeout_s
        self._waiting_for = waiting_for
        if progress:
            self._retries = 0

    def _finish(self, result=None) -> None:
        self.phase, self.result, self._deadline = Phase.DONE, result, None

    def _fail(self, error: MavlinkIOError) -> None:
        self.phase, self.error, self._deadline = Phase.FAILED, error, None

    def _ack(self, code: int) -> Message:
        return mavlink.MAVLink_mission_ack_message(*self.target, code, self.mission_type)

    def _from_target(self, msg: Message) -> bool:
        h = msg._header
        return (
            (h.srcSystem, h.srcComponent) == self.target
            and _for_us(msg, self.own_sysid)
            and getattr(msg, "mission_type", self.mission_type) == self.mission_type
        )

    def _start(self, now: float) -> None:
        raise NotImplementedError

    def _on(self, msg: Message, now: float) -> None:
        raise NotImplementedError

    def handle(self, msg: Message, now: float) -> None:
        if self.phase is not Phase.NEW and self._from_target(msg):
            self._answered |= msg._type in _ANSWERS
            self._on(msg, now)

    def poll(self, now: float) -> list[Message]:
        if self.phase is Phase.NEW:
            self._start(now)
        elif not self.done and self._deadline is not None and now >= self._deadline:
            if self._retries >= self.timeouts.retries:
                self._out.append(self._ack(MavMissionResult.OPERATION_CANCELLED))
                self._fail(MissionTimeout(self.operation, self._waiting_for, self._retries, answered=self._answered))
            else:
                self._retries += 1
                self._send(self._last, now, self._timeout_for_last(), self._waiting_for, progress=False)
        out, self._out = self._out, []
        return out

    def _timeout_for_last(self) -> float:
        return self.timeouts.default_s

    def next_deadline(self) -> float | None:
        if self._out or self.phase is Phase.NEW:
            return float("-inf")
        return None if self.done else self._deadline


class MissionUpload(_Transfer):
    """Writes `items` (renumbered 0..n-1 as given) to the target's `mission_type` list."""

    operation = "upload"

    def __init__(
        self,
        target,
        items: Sequence[MissionItem],
        mission_type: int = MissionType.MISSION,
        timeouts: MissionTimeouts = MissionTimeouts(),
        *,
        own_sysid: int | None = None,
    ):
        super().__init__(target, mission_type, timeouts, own_sysid)
        self.items = [replace(it, seq=i, mission_type=self.mission_type) for i, it in enumerate(items)]
        self._highest = -1

    def _start(self, now):
        self.phase = Phase.WAIT_REQUEST
        self._send(
            mavlink.MAVLink_mission_count_message(*self.target, len(self.items), self.mission_type),
            now,
            self.timeouts.default_s,
            "MISSION_REQUEST",
        )

    def _timeout_for_last(self):
        return self.timeouts.default_s if self._highest < 0 else self.timeouts.item_s

    def _on(self, msg, now):
        kind = msg._type
        if kind in _REQUEST_TYPES and self.phase is Phase.WAIT_REQUEST:
            seq = msg.seq
            if 0 <= seq < len(self.items):
                progress = seq > self._highest
                self._highest = max(self._highest, seq)
                waiting = "MISSION_ACK" if seq == len(self.items) - 1 else "MISSION_REQUEST"
                self._send(item_to_int_msg(self.items[seq], self.target), now, self.timeouts.item_s, waiting, progress)
        elif kind == "MISSION_ACK" and self.phase is Phase.WAIT_REQUEST:
            if msg.type != MavMissionResult.ACCEPTED:
                self._fail(MissionAckError(self.operation, msg.type))
            elif self._highest == len(self.items) - 1:
                self._finish()
            else:
                self._fail(
                    MissionTransferError(
                        self.operation, f"vehicle accepted after {self._highest + 1} of {len(self.items)} items"
                    )
                )


class MissionDownload(_Transfer):
    """Reads the target's `mission_type` list; `result` is the list of MissionItem."""

    operation = "download"

    def __init__(
        self,
        target,
        mission_type: int = MissionType.MISSION,
        timeouts: MissionTimeouts = MissionTimeouts(),
        *,
        legacy_requests: bool = False,
        own_sysid: int | None = None,
    ):
        super().__init__(target, mission_type, timeouts, own_sysid)
        self._legacy = legacy_requests
        self._items: list[MissionItem] = []
        self._count = 0

    def _start(self, now):
        self.phase = Phase.WAIT_COUNT
        self._send(
            mavlink.MAVLink_mission_request_list_message(*self.target, self.mission_type),
            now,
            self.timeouts.default_s,
            "MISSION_COUNT",
        )

    def _from_target(self, msg: Message) -> bool:
        # PX4 v1.12 SIH sends the items of a fence download as mission_type 0 (MISSION): taken
        # for the list asked for, as they come addressed to us
        h = msg._header
        kind = getattr(msg, "mission_type", self.mission_type)
        if msg._type in _ITEM_TYPES and kind == MissionType.MISSION:
            kind = self.mission_type
        return (
            (h.srcSystem, h.srcComponent) == self.target and _for_us(msg, self.own_sysid) and kind == self.mission_type
        )

    def _request(self, seq: int, now: float) -> None:
        cls = mavlink.MAVLink_mission_request_message if self._legacy else mavlink.MAVLink_mission_request_int_message
        self._send(cls(*self.target, seq, self.mission_type), now, self.timeouts.item_s, f"item {seq}")

    def _timeout_for_last(self):
        return self.timeouts.default_s if self.phase is Phase.WAIT_COUNT else self.timeouts.item_s

    def _on(self, msg, now):
        kind = msg._type
        if kind == "MISSION_COUNT" and self.phase is Phase.WAIT_COUNT:
            self._count = msg.count
            if msg.count == 0:
                self._out.append(self._ack(MavMissionResult.ACCEPTED))
                self._finish([])
            else:
                self.phase = Phase.WAIT_ITEM
                self._request(0, now)
        elif kind in _ITEM_TYPES:
            if self.phase is Phase.WAIT_ITEM and msg.seq == len(self._items):
                self._items.append(item_from_msg(msg))
                if len(self._items) == self._count:
                    self._out.append(self._ack(MavMissionResult.ACCEPTED))
                    self._finish(self._items)
                else:
                    self._request(len(self._items), now)
            elif self.phase is Phase.DONE and msg.seq == self._count - 1:
                self._out.append(self._ack(MavMissionResult.ACCEPTED))
        elif kind == "MISSION_ACK" and not self.done and msg.type != MavMissionResult.ACCEPTED:
            self._fail(MissionAckError(self.operation, msg.type))


class MissionClear(_Transfer):
    """Deletes the target's `mission_type` list (MISSION_CLEAR_ALL)."""

    operation = "clear"

    def __init__(
        self,
        target,
        mission_type: int = MissionType.MISSION,
        timeouts: MissionTimeouts = MissionTimeouts(),
        *,
        own_sysid: int | None = None,
    ):
        super().__init__(target, mission_type, timeouts, own_sysid)

    def _start(self, now):
        self.phase = Phase.WAIT_ACK
        self._send(
            mavlink.MAVLink_mission_clear_all_message(*self.target, self.mission_type),
            now,
            self.timeouts.default_s,
            "MISSION_ACK",
        )

    def _on(self, msg, now):
        if msg._type == "MISSION_ACK" and self.phase is Phase.WAIT_ACK:
            if msg.type == MavMissionResult.ACCEPTED:
                self._finish()
            else:
                self._fail(MissionAckError(self.operation, msg.type))


class SetCurrent(_Transfer):
    """Makes `seq` the current item: DO_SET_MISSION_CURRENT, else MISSION_SET_CURRENT."""

    operation = "set current"

    def __init__(
        self, target, seq: int, timeouts: MissionTimeouts = MissionTimeouts(), *, own_sysid: int | None = None
    ):
        super().__init__(target, MissionType.MISSION, timeouts, own_sysid)
        self.seq = seq
        self._command: CommandSender | None = CommandSender(
            target,
            MavCmd.DO_SET_MISSION_CURRENT,
            (seq,),
            timeout_s=timeouts.default_s,
            retries=timeouts.retries,
            own_sysid=own_sysid,
        )

    def _from_target(self, msg):
        h = msg._header
        return (h.srcSystem, h.srcComponent) == self.target and _for_us(msg, self.own_sysid)

    def _start(self, now):
        self.phase = Phase.WAIT_ACK

    def _on(self, msg, now):
        if self._command is not None:
            self._command.handle(msg, now)
            if self._command.done:
                error, self._command = self._command.error, None
                if error is None:
                    self._finish()
                elif getattr(error, "result", None) == MavResult.UNSUPPORTED:
                    self.phase = Phase.WAIT_CURRENT
                    self._send(
                        mavlink.MAVLink_mission_set_current_message(*self.target, self.seq),
                        now,
                        self.timeouts.default_s,
                        "MISSION_CURRENT",
                    )
                else:
                    self._fail(error)
        elif msg._type == "MISSION_CURRENT" and self.phase is Phase.WAIT_CURRENT and msg.seq == self.seq:
            self._finish()

    def poll(self, now):
        if self._command is not None and not self.done:
            if self.phase is Phase.NEW:
                self._start(now)
            out = self._command.poll(now)
            if self._command.done and self._command.error is not None:
                self._fail(self._command.error)
            return out
        return super().poll(now)

    def next_deadline(self):
        if self._command is not None and not self.done:
            return self._command.next_deadline() if self.phase is not Phase.NEW else float("-inf")
        return super().next_deadline()


@dataclass(frozen=True)
class ServerQuirks:
    """ArduCopter behaviour ground stations notice; `ServerQuirks.none()` for plain spec."""

    legacy_requests: bool = True  # items requested with MISSION_REQUEST (ArduCopter 4.8: always)
    item0_is_home: bool = True  # item 0 reads back as home (0/0/0 until set)
    drop_waypoint_param2: bool = True  # a waypoint's acceptance radius is not stored
    refuse_upload_after_boot_s: float = 1.0  # NO_SPACE for uploads this soon after boot
    write_through: bool = True  # mission items replace stored ones as they arrive (fences: atomic)
    capacity: int = 1000
    # AC_PolyFence_loader: a fence is polygons of 3-255 vertices, each vertex's param1 its count
    # (else MAV_MISSION_ERROR), read back in frame GLOBAL with only command, param1, lat and lon.
    ardupilot_fence: bool = True
    fence_capacity: int = 70  # ArduCopter 4.8 SITL: more is NO_SPACE ("Only 70 items are supported")
    # PX4 v1.12: MISSION_REQUEST_INT once the uploader sent a MISSION_ITEM_INT (ArduCopter never switches)
    int_requests_after_int_item: bool = False
    # PX4 v1.12 SIH: fence items read back as mission_type 0 (MISSION), frame GLOBAL_INT, current 1
    px4_fence_readback: bool = False
    # AP_Mission keeps NAV_LAND's param4 only as a yaw direction (loiter_ccw): read back -1 or 1
    land_yaw_as_direction: bool = True

    @classmethod
    def none(cls) -> ServerQuirks:
        return cls(
            False, False, False, 0.0, False, ardupilot_fence=False, fence_capacity=1000, land_yaw_as_direction=False
        )


@dataclass
class _Receiving:
    partner: tuple[int, int]
    mission_type: int
    count: int
    items: list[MissionItem]
    deadline: float
    retries: int = 0


class MissionServer:
    """Vehicle side of the mission protocol for (sysid, compid).

    `home()` gives (lat_e7, lon_e7, alt_m) for item 0; `set_current(seq) -> bool` is called for
    MISSION_SET_CURRENT; `on_change(mission_type)` after a completed upload or clear."""

    def __init__(
        self,
        sysid: int,
        compid: int,
        *,
        quirks: ServerQuirks = ServerQuirks(),
        timeouts: MissionTimeouts = MissionTimeouts(),
        boot_s: float = 0.0,
        home: Callable[[], tuple[int, int, float]] = lambda: (0, 0, 0.0),
        set_current: Callable[[int], bool] = lambda seq: False,
        on_change: Callable[[int], None] = lambda mission_type: None,
    ):
        self.sysid, self.compid = sysid, compid
        self.quirks = quirks
        self.timeouts = timeouts
        self.boot_s = boot_s
        self.refuse_uploads = False  # fault injection: NO_SPACE for every upload
        # The firmware's verdict on each item received (MAV_MISSION_RESULT; not ACCEPTED ends the upload).
        self.check_item: Callable[[MissionItem], int] | None = None
        self._home = home
        self._set_current = set_current
        self._on_change = on_change
        self._lists: dict[int, list[MissionItem]] = {t: [] for t in MissionType}
        self._rx: _Receiving | None = None
        self._completed: tuple[tuple[int, int], int, int] | None = None  # partner, type, count
        self._int_partners: set[tuple[int, int]] = set()
        self._out: list[Message] = []

    def items(self, mission_type: int = MissionType.MISSION) -> list[MissionItem]:
        """The stored list (item 0 as uploaded; readback may differ, see quirks)."""
        return list(self._lists[mission_type])

    def readback(self, mission_type: int = MissionType.MISSION) -> list[MissionItem]:
        """The list as a download returns it."""
        items = self._lists[mission_type]
        if mission_type == MissionType.FENCE and self.quirks.ardupilot_fence:
            return [
                MissionItem(
                    it.seq, MavFrame.GLOBAL, it.command, 0, 0, it.param1, 0, 0, 0, it.x, it.y, 0, it.mission_type
                )
                for it in items
            ]
        if mission_type == MissionType.FENCE and self.quirks.px4_fence_readback:
            return [replace(it, frame=MavFrame.GLOBAL_INT, current=1, mission_type=MissionType.MISSION) for it in items]
        if mission_type != MissionType.MISSION:
            return list(items)
        q = self.quirks
        if q.drop_waypoint_param2:
            items = [replace(it, param2=0.0) if it.command == MavCmd.NAV_WAYPOINT else it for it in items]
        if q.land_yaw_as_direction:
            items = [
                replace(it, param4=-1.0 if it.param4 < 0 else 1.0) if it.command == MavCmd.NAV_LAND else it
                for it in items
            ]
        if q.item0_is_home:
            lat, lon, alt = self._home()
            home = MissionItem(0, MavFrame.GLOBAL, MavCmd.NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, lat, lon, alt)
            items = [home] + list(items[1:])
        return items

    def reset(self, boot_s: float) -> None:
        """A reboot: transfers in progress are forgotten, stored lists are kept."""
        self.boot_s = boot_s
        self._rx = None
        self._completed = None

    def _reply(self, msg: Message) -> None:
        self._out.append(msg)

    def _ack(self, to: tuple[int, int], code: int, mission_type: int) -> None:
        self._reply(mavlink.MAVLink_mission_ack_message(to[0], to[1], code, mission_type))

    def _request(self, rx: _Receiving, seq: int, now: float) -> None:
        q = self.quirks
        legacy = q.legacy_requests and not (q.int_requests_after_int_item and rx.partner in self._int_partners)
        cls = mavlink.MAVLink_mission_request_message if legacy else mavlink.MAVLink_mission_request_int_message
        self._reply(cls(rx.partner[0], rx.partner[1], seq, rx.mission_type))
        rx.deadline = now + (self.timeouts.default_s if seq == 0 else self.timeouts.item_s)

    def handle(self, msg: Message, now: float) -> None:
        handler = _SERVER_TABLE.get(msg._type)
        if handler is None or msg.target_system != self.sysid or msg.target_component not in (self.compid, 0):
            return
        handler(self, msg, (msg._header.srcSystem, msg._header.srcComponent), now)

    def _on_count(self, msg, src, now):
        mtype = msg.mission_type
        rx = self._rx
        if rx is not None and rx.partner != src:
            return self._ack(src, MavMissionResult.DENIED, mtype)
        if mtype not in self._lists:
            return self._ack(src, MavMissionResult.UNSUPPORTED, mtype)
        if (
            self.refuse_uploads
            or msg.count > (self.quirks.fence_capacity if mtype == MissionType.FENCE else self.quirks.capacity)
            or now - self.boot_s < self.quirks.refuse_upload_after_boot_s
        ):
            self._rx = None
            return self._ack(src, MavMissionResult.NO_SPACE, mtype)
        self._completed = None
        if msg.count == 0:
            self._rx = None
            self._commit(src, mtype, [])
            return
        self._rx = _Receiving(src, mtype, msg.count, [], now)
        self._request(self._rx, 0, now)

    def _commit(self, src, mtype, items):
        self._lists[mtype] = items
        self._completed = (src, mtype, len(items))
        self._ack(src, MavMissionResult.ACCEPTED, mtype)
        self._on_change(mtype)

    def _on_item(self, msg, src, now):
        if msg._type == "MISSION_ITEM_INT":
            self._int_partners.add(src)
        rx = self._rx
        if rx is None or rx.partner != src or msg.mission_type != rx.mission_type:
            if self._completed == (src, msg.mission_type, msg.seq + 1):
                self._ack(src, MavMissionResult.ACCEPTED, msg.mission_type)
            return
        if msg.seq == len(rx.items) - 1:  # our request was lost and the item resent: ask again
            self._request(rx, len(rx.items), now)
            return
        if msg.seq != len(rx.items):
            return
        item = item_from_msg(msg)
        if self.check_item is not None and (code := self.check_item(item)) != MavMissionResult.ACCEPTED:
            self._rx = None
            return self._ack(src, code, rx.mission_type)
        rx.items.append(item)
        rx.retries = 0
        if self.quirks.write_through and rx.mission_type == MissionType.MISSION:  # a failed upload leaves a mix
            stored = self._lists[rx.mission_type]
            if item.seq < len(stored):
                stored[item.seq] = item
            else:
                stored.append(item)
        if len(rx.items) == rx.count:
            self._rx = None
            if rx.mission_type == MissionType.FENCE and self.quirks.ardupilot_fence and not _valid_fence(rx.items):
                return self._ack(src, MavMissionResult.ERROR, rx.mission_type)
            self._commit(src, rx.mission_type, rx.items)
        else:
            self._request(rx, len(rx.items), now)

    def _on_request_list(self, msg, src, now):
        count = len(self.readback(msg.mission_type)) if msg.mission_type in self._lists else 0
        self._reply(mavlink.MAVLink_mission_count_message(src[0], src[1], count, msg.mission_type))

    def _on_request(self, msg, src, now):
        if msg._type == "MISSION_REQUEST_INT":
            self._int_partners.add(src)
        items = self.readback(msg.mission_type) if msg.mission_type in self._lists else []
        if not 0 <= msg.seq < len(items):
            return self._ack(src, MavMissionResult.INVALID_SEQUENCE, msg.mission_type)
        encode = item_to_int_msg if msg._type == "MISSION_REQUEST_INT" else item_to_float_msg
        self._reply(encode(items[msg.seq], src))

    def _on_ack(self, msg, src, now):
        if self._rx is not None and self._rx.partner == src and msg.type != MavMissionResult.ACCEPTED:
            self._rx = None  # the uploader cancelled

    def _on_clear(self, msg, src, now):
        if self._rx is not None and self._rx.partner != src:
            return self._ack(src, MavMissionResult.DENIED, msg.mission_type)
        if msg.mission_type not in self._lists:
            return self._ack(src, MavMissionResult.UNSUPPORTED, msg.mission_type)
        self._rx = None
        self._commit(src, msg.mission_type, [])

    def _on_set_current(self, msg, src, now):
        self._set_current(msg.seq)

    def poll(self, now: float) -> list[Message]:
        rx = self._rx
        if rx is not None and now >= rx.deadline:
            if rx.retries >= self.timeouts.retries:
                self._rx = None
                self._ack(rx.partner, MavMissionResult.OPERATION_CANCELLED, rx.mission_type)
            else:
                rx.retries += 1
                self._request(rx, len(rx.items), now)
        out, self._out = self._out, []
        return out

    def next_deadline(self) -> float | None:
        if self._out:
            return float("-inf")
        return self._rx.deadline if self._rx is not None else None


_POLYGON_VERTICES = (MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION)


def _valid_fence(items: list[MissionItem]) -> bool:
    """AC_PolyFence_loader::validate_fence for polygons: runs of one kind, each as long as every
    vertex's param1 says, 3 to 255."""
    i = 0
    while i < len(items):
        head = items[i]
        n = int(head.param1)
        if head.command not in _POLYGON_VERTICES or head.param1 != n or not 3 <= n <= 255:
            return False
        run = items[i : i + n]
        if len(run) != n or any(it.command != head.command or it.param1 != head.param1 for it in run):
            return False
        i += n
    return True


_SERVER_TABLE: dict[str, Callable] = {
    "MISSION_COUNT": MissionServer._on_count,
    "MISSION_ITEM_INT": MissionServer._on_item,
    "MISSION_ITEM": MissionServer._on_item,
    "MISSION_REQUEST_LIST": MissionServer._on_request_list,
    "MISSION_REQUEST_INT": MissionServer._on_request,
    "MISSION_REQUEST": MissionServer._on_request,
    "MISSION_ACK": MissionServer._on_ack,
    "MISSION_CLEAR_ALL": MissionServer._on_clear,
    "MISSION_SET_CURRENT": MissionServer._on_set_current,
}
