"""MAVLink 2 signing: the shared key and which unsigned messages a side still accepts.

The key is never put in a repr, a log line or an error message."""

from __future__ import annotations

from dataclasses import dataclass, field

from mavlink_io.errors import SigningKeyError

# Messages a signing vehicle refuses unless they are correctly signed: commands and mission writes.
PROTECTED_MSG_IDS = frozenset(
    {
        75,  # COMMAND_INT
        76,  # COMMAND_LONG
        39,  # MISSION_ITEM
        73,  # MISSION_ITEM_INT
        44,  # MISSION_COUNT
        45,  # MISSION_CLEAR_ALL
        41,  # MISSION_SET_CURRENT
        11,  # SET_MODE
        66,  # REQUEST_DATA_STREAM
        256,  # SETUP_SIGNING
    }
)


@dataclass(frozen=True)
class Signing:
    """Sign everything we send with `key`; accept unsigned messages only if their id is not in
    `reject_unsigned` (None: refuse every unsigned message)."""

    key: bytes = field(repr=False)
    reject_unsigned: frozenset[int] | None = None
    link_id: int = 0

    def __post_init__(self) -> None:
        if len(self.key) != 32:
            raise SigningKeyError(f"signing key must be 32 bytes, got {len(self.key)}")

    @classmethod
    def from_hex(cls, text: str, **kwargs) -> Signing:
        try:
            key = bytes.fromhex(text.strip())
        except ValueError:
            raise SigningKeyError("signing key must be 64 hex digits") from None
        if len(key) != 32:
            raise SigningKeyError(f"signing key must be 64 hex digits (32 bytes), got {len(key)} bytes")
        return cls(key, **kwargs)

    def accepts_unsigned(self, msg_id: int) -> bool:
        return self.reject_unsigned is not None and msg_id not in self.reject_unsigned


def vehicle_signing(key: bytes) -> Signing:
    """A signing autopilot: unsigned telemetry requests pass, commands and mission writes don't."""
    return Signing(key, reject_unsigned=PROTECTED_MSG_IDS)


def ground_signing(key: bytes, *, require_signed_telemetry: bool = False) -> Signing:
    """A signing ground station; optionally refusing unsigned telemetry."""
    return Signing(key, reject_unsigned=None if require_signed_telemetry else frozenset())
