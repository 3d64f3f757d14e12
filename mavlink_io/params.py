"""Parameter protocol: PARAM_REQUEST_READ / PARAM_SET answered by PARAM_VALUE.

Ground side, `ParamRead` (some parameters of one target, by name):
    NEW      --poll----------------------------> WAITING  PARAM_REQUEST_READ for every name
    WAITING  --PARAM_VALUE of a wanted name----> WAITING  its value kept; DONE once all are in
    WAITING  --timeout, retries left-----------> WAITING  asks again for the names still missing
    WAITING  --timeout, none left--------------> DONE     `missing` names those never answered
A vehicle stays silent about a name it does not have, so a missing name is an answer too.

`ParamWrite` (some values to set): PARAM_SET for each, again after a timeout for those whose
PARAM_VALUE echo has not come (or came with another value), until its retries run out.

Vehicle side, `ParamServer`: a table of name -> (value, type) answering PARAM_REQUEST_READ (by
name or index), PARAM_REQUEST_LIST and PARAM_SET.

Values travel in PARAM_VALUE's float field. PX4 sends integer types as their bytes in that
field (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE: INT32 2 arrives as the float 2.8e-45);
ArduPilot casts them to float (2.0). `bytewise` chooses the encoding
(`firmware.Autopilot.param_bytewise`).
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Mapping

from mavlink_io.codec import Message, mavlink
from mavlink_io.enums import MavParamType

_INT_FORMATS = {
    MavParamType.UINT8: "<B",
    MavParamType.INT8: "<b",
    MavParamType.UINT16: "<H",
    MavParamType.INT16: "<h",
    MavParamType.UINT32: "<I",
    MavParamType.INT32: "<i",
}


def decode_value(value: float, param_type: int, *, bytewise: bool) -> float:
    """The parameter's value from PARAM_VALUE's float field."""
    fmt = _INT_FORMATS.get(param_type)  # type: ignore[call-overload]  # IntEnum keys, int lookups
    if not bytewise or fmt is None:
        return float(value)
    raw = struct.pack("<f", value)
    return float(struct.unpack(fmt, raw[: struct.calcsize(fmt)])[0])


def encode_value(value: float, param_type: int, *, bytewise: bool) -> float:
    """PARAM_VALUE's float field for a parameter's value."""
    fmt = _INT_FORMATS.get(param_type)  # type: ignore[call-overload]
    if not bytewise or fmt is None:
        return float(value)
    raw = struct.pack(fmt, int(value)).ljust(4, b"\0")
    return struct.unpack("<f", raw)[0]


def _name(msg: Message) -> str:
    raw = msg.param_id
    text = raw if isinstance(raw, str) else raw.decode("ascii", "replace")
    return text.split("\0", 1)[0]


class _Exchange:
    """PARAM_VALUE answers from `target`, asked again every `timeout_s` for what is still
    `pending`, at most `retries` times more; subclasses say what is pending, what an answer
    records and what to send."""

    def __init__(self, target: tuple[int, int], *, bytewise: bool, timeout_s: float, retries: int):
        self.target = target
        self.bytewise = bytewise
        self.timeout_s = timeout_s
        self.retries = retries
        self._tries = 0
        self._deadline: float | None = None
        self.done = not self.pending

    @property
    def pending(self) -> tuple[str, ...]:
        raise NotImplementedError

    def _record(self, name: str, value: float) -> bool:
        """Keeps an answer for `name`; False when `name` is none of ours."""
        raise NotImplementedError

    def _requests(self) -> list[Message]:
        raise NotImplementedError

    def handle(self, msg: Message, now: float) -> None:
        if self.done or msg._type != "PARAM_VALUE":
            return
        if (msg._header.srcSystem, msg._header.srcComponent) != self.target:
            return
        value = decode_value(msg.param_value, msg.param_type, bytewise=self.bytewise)
        if self._record(_name(msg), value) and not self.pending:
            self.done = True
            self._deadline = None

    def poll(self, now: float) -> list[Message]:
        if self.done or (self._deadline is not None and now < self._deadline):
            return []
        if self._tries > self.retries:
            self.done = True
            self._deadline = None
            return []
        self._tries += 1
        self._deadline = now + self.timeout_s
        return self._requests()

    def next_deadline(self) -> float | None:
        if self.done:
            return None
        return float("-inf") if self._deadline is None else self._deadline


class ParamRead(_Exchange):
    """Reads `names` from `target`; `values` holds what was answered, `missing` the rest once
    `done`."""

    def __init__(
        self,
        target: tuple[int, int],
        names: Iterable[str],
        *,
        bytewise: bool,
        timeout_s: float = 1.0,
        retries: int = 3,
    ):
        self.names = tuple(dict.fromkeys(names))
        self.values: dict[str, float] = {}
        super().__init__(target, bytewise=bytewise, timeout_s=timeout_s, retries=retries)

    @property
    def pending(self) -> tuple[str, ...]:
        return tuple(n for n in self.names if n not in self.values)

    missing = pending

    def _record(self, name: str, value: float) -> bool:
        if name not in self.names:
            return False
        self.values[name] = value
        return True

    def _requests(self) -> list[Message]:
        return [mavlink.MAVLink_param_request_read_message(*self.target, n.encode(), -1) for n in self.missing]


class ParamWrite(_Exchange):
    """Sets `values` (name -> (value, MAV_PARAM_TYPE)) on `target`; `echoed` holds what the
    vehicle answered each PARAM_SET with, `unconfirmed` the names it did not confirm once `done`."""

    def __init__(
        self,
        target: tuple[int, int],
        values: Mapping[str, tuple[float, int]],
        *,
        bytewise: bool,
        timeout_s: float = 1.0,
        retries: int = 3,
    ):
        self.values = dict(values)
        self.echoed: dict[str, float] = {}
        super().__init__(target, bytewise=bytewise, timeout_s=timeout_s, retries=retries)

    @property
    def pending(self) -> tuple[str, ...]:
        return tuple(n for n, (v, _) in self.values.items() if self.echoed.get(n) != float(v))

    unconfirmed = pending

    def _record(self, name: str, value: float) -> bool:
        if name not in self.values:
            return False
        self.echoed[name] = value
        return True

    def _requests(self) -> list[Message]:
        return [
            mavlink.MAVLink_param_set_message(*self.target, n.encode(), encode_value(v, t, bytewise=self.bytewise), t)
            for n in self.unconfirmed
            for v, t in (self.values[n],)
        ]


class ParamServer:
    """The vehicle's parameters (name -> (value, MAV_PARAM_TYPE)), answered on the wire."""

    def __init__(self, sysid: int, compid: int, table: Mapping[str, tuple[float, int]], *, bytewise: bool):
        self.sysid, self.compid = sysid, compid
        self.bytewise = bytewise
        self._table = {name: (float(v), int(t)) for name, (v, t) in table.items()}
        self._names = list(self._table)
        self._out: list[Message] = []

    def get(self, name: str) -> float | None:
        entry = self._table.get(name)
        return None if entry is None else entry[0]

    def _value_msg(self, name: str) -> Message:
        value, ptype = self._table[name]
        return mavlink.MAVLink_param_value_message(
            name.encode(),
            encode_value(value, ptype, bytewise=self.bytewise),
            ptype,
            len(self._names),
            self._names.index(name),
        )

    def handle(self, msg: Message, now: float) -> None:
        if msg._type not in _REQUESTS or getattr(msg, "target_system", 0) not in (0, self.sysid):
            return
        if msg._type == "PARAM_REQUEST_LIST":
            self._out += [self._value_msg(n) for n in self._names]
            return
        name = _name(msg)
        if msg._type == "PARAM_REQUEST_READ" and msg.param_index >= 0:
            name = self._names[msg.param_index] if msg.param_index < len(self._names) else ""
        if name not in self._table:
            return  # like the firmware: silence for a parameter it does not have
        if msg._type == "PARAM_SET":
            ptype = self._table[name][1]
            self._table[name] = (decode_value(msg.param_value, ptype, bytewise=self.bytewise), ptype)
        self._out.append(self._value_msg(name))

    def poll(self, now: float) -> list[Message]:
        out, self._out = self._out, []
        return out

    def next_deadline(self) -> float | None:
        return float("-inf") if self._out else None


_REQUESTS = frozenset({"PARAM_REQUEST_READ", "PARAM_REQUEST_LIST", "PARAM_SET"})
