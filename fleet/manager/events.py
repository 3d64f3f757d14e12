"""What the `RunCoordinator` consumes (events) and produces (commands), as frozen dataclasses.

Events come from vehicle telemetry (converted by the driver, positions already in the plan's
local metres), from the driver's command execution (`CommandDone`) and from the operator.
Every event and command has `to_json()` so that the journal can record it as it happens.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import Enum


class _Json:
    def to_json(self) -> dict:
        out = {"type": type(self).__name__}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.value if isinstance(v, Enum) else v
        return out


# --- events ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Position(_Json):
    """Where a drone is: plan-local metres (x east, y north) and altitude above home."""

    drone: str
    x_m: float
    y_m: float
    alt_m: float


@dataclass(frozen=True)
class Status(_Json):
    """From the HEARTBEAT and SYS_STATUS: flight mode, armed, battery."""

    drone: str
    mode: str
    armed: bool
    battery_pct: int | None


@dataclass(frozen=True)
class ItemReached(_Json):
    """MISSION_ITEM_REACHED: the vehicle says it reached mission item `seq`."""

    drone: str
    seq: int


@dataclass(frozen=True)
class MissionCurrent(_Json):
    """MISSION_CURRENT: the item the vehicle is flying to (or holding at)."""

    drone: str
    seq: int


@dataclass(frozen=True)
class LinkLost(_Json):
    """No heartbeat for the link timeout."""

    drone: str


@dataclass(frozen=True)
class LinkRegained(_Json):
    drone: str


@dataclass(frozen=True)
class CommandDone(_Json):
    """The driver finished executing command `command_id`: acknowledged (`ok`) or not."""

    drone: str
    command_id: int
    ok: bool
    detail: str = ""


class OperatorAction(str, Enum):
    PAUSE = "pause"      # every vehicle holds where it is
    RESUME = "resume"    # go on with the search
    ABORT = "abort"      # every vehicle ends (RTL or land)
    RELEASE = "release"  # release `drone`'s current hold by hand


@dataclass(frozen=True)
class Operator(_Json):
    action: OperatorAction
    drone: str | None = None


Event = Position | Status | ItemReached | MissionCurrent | LinkLost | LinkRegained | CommandDone | Operator


# --- commands -------------------------------------------------------------------------------

@dataclass(frozen=True)
class SetMode(_Json):
    drone: str
    mode: str  # the ArduCopter mode name: GUIDED, AUTO, LOITER, RTL, LAND
    command_id: int = 0


@dataclass(frozen=True)
class Arm(_Json):
    drone: str
    command_id: int = 0


@dataclass(frozen=True)
class Takeoff(_Json):
    drone: str
    alt_m: float
    command_id: int = 0


@dataclass(frozen=True)
class GoTo(_Json):
    """Fly (in GUIDED) to plan-local metres at `alt_m` above home; not acknowledged."""

    drone: str
    x_m: float
    y_m: float
    alt_m: float
    command_id: int = 0


@dataclass(frozen=True)
class SetCurrent(_Json):
    """Make mission item `seq` the current one (how a hold is released)."""

    drone: str
    seq: int
    command_id: int = 0


Command = SetMode | Arm | Takeoff | GoTo | SetCurrent


# --- what the coordinator reports -----------------------------------------------------------

class TroubleKind(str, Enum):
    LOST = "lost"              # no heartbeat for the link timeout
    STUCK = "stuck"            # no progress while it should be flying
    LOW_BATTERY = "low_battery"
    REBOOTED = "rebooted"      # disarmed (or back on the ground) while it should be flying


@dataclass(frozen=True)
class Trouble(_Json):
    drone: str
    kind: TroubleKind
    at_s: float
    detail: str = ""


@dataclass(frozen=True)
class Note(_Json):
    """A coordinator decision worth journaling and showing (`what` names it)."""

    what: str
    drone: str | None = None
    detail: str = ""


EVENT_TYPES = {cls.__name__: cls for cls in (Position, Status, ItemReached, MissionCurrent, LinkLost,
                                              LinkRegained, CommandDone, Operator)}


def event_from_json(data: dict) -> Event:
    """The event a journal line's `event` holds."""
    d = dict(data)
    cls = EVENT_TYPES[d.pop("type")]
    if cls is Operator:
        d["action"] = OperatorAction(d["action"])
    return cls(**d)

