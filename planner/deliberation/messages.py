"""Protocol messages (frozen dataclasses) and the envelope that carries them."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, fields

from planner.points import Point

BROADCAST = "*"


class Role(enum.Enum):
    """Least commitment first: idle, guard, explorer, stuck."""

    IDLE = "idle"
    GUARD = "guard"
    EXPLORER = "explorer"
    STUCK = "stuck"


class HelpType(enum.Enum):
    CLEAR_PART = "I"  # Type I: clear an independent part
    WATCH = "II"  # Type II: keep points under watch


@dataclass(frozen=True)
class Cost:
    """What helping costs: metres to fly, critical points recontaminated, energy where known."""

    distance_m: float
    recontaminated: int = 0
    energy_j: float | None = None

    def key(self) -> tuple:
        return (self.recontaminated, self.distance_m, self.energy_j or 0.0)


@dataclass(frozen=True)
class TeamState:
    """The merged global state: which named areas (critical points) are clear or contaminated."""

    cleared: frozenset[str] = frozenset()
    contaminated: frozenset[str] = frozenset()


@dataclass(frozen=True)
class RoleQuery:
    round: int


@dataclass(frozen=True)
class RoleReply:
    round: int
    role: Role


@dataclass(frozen=True)
class AssistanceRequest:
    request_id: str
    help: HelpType
    watch: tuple[Point, ...]
    state: TeamState


@dataclass(frozen=True)
class GiveUpCall:
    """Every drone is stuck: who gives up its task at the least cost?"""

    request_id: str
    state: TeamState


@dataclass(frozen=True)
class Offer:
    request_id: str
    cost: Cost
    recontaminates: frozenset[str] = frozenset()  # areas lost if this offer is taken


@dataclass(frozen=True)
class Refusal:
    request_id: str
    reason: str = ""


@dataclass(frozen=True)
class Accept:
    request_id: str


@dataclass(frozen=True)
class Reject:
    request_id: str


@dataclass(frozen=True)
class EndOfTask:
    cleared: frozenset[str] = frozenset()


Message = RoleQuery | RoleReply | AssistanceRequest | GiveUpCall | Offer | Refusal | Accept | Reject | EndOfTask


@dataclass(frozen=True)
class Envelope:
    sender: str
    receiver: str  # a drone id or BROADCAST
    time_s: float
    message: Message = field(compare=False)

    def to_json(self) -> dict:
        return {
            "t_s": round(self.time_s, 6),
            "from": self.sender,
            "to": self.receiver,
            "type": type(self.message).__name__,
            "content": _plain(self.message),
        }


def _plain(value):
    if isinstance(value, enum.Enum):
        return value.value
    if hasattr(value, "__dataclass_fields__"):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, frozenset):
        return sorted(_plain(v) for v in value)
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value
