"""`Codec`: pymavlink's ardupilotmega MAVLink 2 dialect as a pure encoder/decoder.

No file, no socket: `encode(msg) -> bytes`, `decode(data) -> [msg]`. Bad bytes and messages
refused by signing are counted and dropped, never raised."""

from __future__ import annotations

from typing import TypeAlias

from pymavlink.dialects.v20 import ardupilotmega as dialect

from mavlink_io.signing import Signing

# The message classes and constructors, for the machines that build messages.
mavlink = dialect
Message: TypeAlias = dialect.MAVLink_message

# Signing timestamps count 10 us units since 2015-01-01 00:00 UTC.
SIGNING_EPOCH_UNIX_S = 1420070400


class Codec:
    """One MAVLink endpoint (our sysid/compid) on one byte stream."""

    def __init__(
        self,
        sysid: int,
        compid: int,
        *,
        signing: Signing | None = None,
        signing_time_unix_s: float = SIGNING_EPOCH_UNIX_S,
    ):
        self._mav = dialect.MAVLink(None, sysid, compid)
        self._mav.robust_parsing = True
        self.dropped = 0
        self.rejected_unsigned = 0
        self.signing = signing
        self._signing_time_unix_s = signing_time_unix_s
        if signing is not None:
            s = self._mav.signing
            s.secret_key = signing.key
            s.link_id = signing.link_id
            s.sign_outgoing = True
            s.timestamp = max(1, int((signing_time_unix_s - SIGNING_EPOCH_UNIX_S) * 100_000))
            s.allow_unsigned_callback = lambda _mav, msg_id: signing.accepts_unsigned(msg_id)

    @property
    def sysid(self) -> int:
        return self._mav.srcSystem

    @property
    def compid(self) -> int:
        return self._mav.srcComponent

    def fork(self) -> Codec:
        """A codec with the same identity and signing, for decoding another peer's stream."""
        return Codec(self.sysid, self.compid, signing=self.signing, signing_time_unix_s=self._signing_time_unix_s)

    def encode(self, msg: Message) -> bytes:
        data = msg.pack(self._mav)
        self._mav.seq = (self._mav.seq + 1) % 256
        return data

    def decode(self, data: bytes) -> list[Message]:
        try:
            msgs = self._mav.parse_buffer(data)
        except dialect.MAVError:
            self.dropped += 1
            return []
        if not msgs:
            return []
        good = [m for m in msgs if m._type != "BAD_DATA"]
        if len(good) != len(msgs):
            self.dropped += len(msgs) - len(good)
            self.rejected_unsigned = self._mav.signing.reject_count
        return good
