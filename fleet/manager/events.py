"""What the `RunCoordinator` consumes (events) and produces (commands), as frozen dataclasses.

Events come from vehicle telemetry (converted by the driver, positions already in the plan's
local metres), from the driver's command execution (`CommandDone`), from the operator, and
from the driver's re-planning (`Replanned` or `ReplanFailed`). Every event and command has `to_json()`
so that the journal can record it as it happens.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from enum import Enum, StrEnum

from mavlink_io.firmware import Intent
from missions.mission_map import MissionMap, mission_map_from_json
from planner.points import Point


class _Json:
    def to_json(self) -> dict:
        out = {"type": type(self).__name__}
        for f in fields(self):  # type: ignore[arg-type]  # every subclass is a dataclass
            v = getattr(self, f.name)
            out[f.name] = v.value if isinstance(v, Enum) else v
        return out


# --- events ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Position(_Json):
    """Where a drone is by its own estimate: plan-local metres (x east, y north), altitude
    above home, horizontal speed, and the vehicle's time since boot of the report (None in
    journals from before they were recorded)."""

    drone: str
    x_m: float
    y_m: float
    alt_m: float
    speed_m_s: float | None = None
    time_s: float | None = None


@dataclass(frozen=True)
class TruePosition(_Json):
    """Where a simulated drone really is (ArduPilot SITL's SIMSTATE), plan-local metres: the
    journal keeps these as a track of their own; the coordinator decides on `Position`s."""

    drone: str
    x_m: float
    y_m: float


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
class AutopilotText(_Json):
    """A STATUSTEXT worth the operator's eyes (WARNING or worse, or one saying the autopilot
    will not fly its mission: `mission_rejected`, as the firmware strategy reads it)."""

    drone: str
    severity: int
    text: str
    mission_rejected: bool = False


@dataclass(frozen=True)
class FenceBreached(_Json):
    """The autopilot says the vehicle left its geofence (SYS_STATUS: the enabled geofence turned
    unhealthy); it brakes, lands or returns as its fence action says."""

    drone: str


@dataclass(frozen=True)
class Rebooted(_Json):
    """The vehicle restarted: its heartbeat says it is booting again, or its clock since boot went back."""

    drone: str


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
    PAUSE = "pause"  # every vehicle holds where it is
    RESUME = "resume"  # go on with the search
    ABORT = "abort"  # every vehicle ends (RTL or land)
    RELEASE = "release"  # release `drone`'s current hold by hand


@dataclass(frozen=True)
class Operator(_Json):
    action: OperatorAction
    drone: str | None = None


@dataclass(frozen=True)
class Replanned:
    """The team has a new plan (number `index`, file `plan_file` relative to OUTDIR) whose
    missions the vehicles named in `mission_map` now hold; each flies `routes[drone]` (transit
    corners, plan-local metres) to its new waypoint 0 first. `serial`: the replan it answers."""

    serial: int
    index: int
    plan_file: str
    mission_map: MissionMap
    waypoints: Mapping[str, tuple[Point, ...]]
    routes: Mapping[str, tuple[Point, ...]]

    def to_json(self) -> dict:
        return {
            "type": "Replanned",
            "serial": self.serial,
            "index": self.index,
            "plan_file": self.plan_file,
            "mission_map": self.mission_map.to_json(),
            "waypoints": {d: [list(p) for p in w] for d, w in self.waypoints.items()},
            "routes": {d: [list(p) for p in r] for d, r in self.routes.items()},
        }

    @classmethod
    def from_json(cls, data: dict) -> Replanned:
        def points(m: dict) -> dict[str, tuple[Point, ...]]:
            return {d: tuple((float(x), float(y)) for x, y in pts) for d, pts in m.items()}

        return cls(
            int(data["serial"]),
            int(data["index"]),
            str(data["plan_file"]),
            mission_map_from_json(data["mission_map"], "journal"),
            points(data["waypoints"]),
            points(data["routes"]),
        )


@dataclass(frozen=True)
class ReplanFailed(_Json):
    """No new plan for replan `serial` (the team is too small and no spare is left, or an
    upload failed): the run halts."""

    serial: int
    reason: str


@dataclass(frozen=True)
class Go(_Json):
    """Every team of the building is at its waypoint 0 (`RunConfig.gated`): start together."""


Event = (
    Position
    | TruePosition
    | Status
    | ItemReached
    | MissionCurrent
    | AutopilotText
    | FenceBreached
    | Rebooted
    | LinkLost
    | LinkRegained
    | CommandDone
    | Operator
    | Replanned
    | ReplanFailed
    | Go
)


# --- commands -------------------------------------------------------------------------------


@dataclass(frozen=True)
class SetMode(_Json):
    drone: str
    mode: Intent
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
    LOST = "lost"  # no heartbeat for the link timeout
    STUCK = "stuck"  # no progress while it should be flying
    LOW_BATTERY = "low_battery"
    MISSION_REJECTED = "mission rejected"  # the autopilot said it will not fly its mission
    REBOOTED = "rebooted"  # its boot clock went back while it should be flying
    LANDED = "landed"  # disarmed on the ground while it should be flying (ArduCopter LOITER without RC)
    CRASHED = "crashed"  # disarmed in the air: motors stopped, it fell
    FENCE_BREACHED = "fence breached"  # its autopilot says it left the building's geofence


# the troubles that leave a vehicle disarmed: it is out of the search and is not sent home
DISARMED = frozenset({TroubleKind.REBOOTED, TroubleKind.LANDED, TroubleKind.CRASHED})


@dataclass(frozen=True)
class Trouble(_Json):
    drone: str
    kind: TroubleKind
    at_s: float
    detail: str = ""


class NoteKind(StrEnum):
    """What a coordinator note says happened (journaled as the value)."""

    READY = "ready"  # at waypoint 0, within the position error
    LANDED = "landed"
    DONE = "done"  # every drone has landed
    AUTOPILOT = "autopilot"  # a text from the autopilot, in `detail`
    LINK_REGAINED = "link regained"
    HOLD_RELEASED = "hold released"
    COMMAND_FAILED = "command failed"
    REPLAN_IGNORED = "replan ignored"  # it answers an older re-plan
    REPLANNED = "replanned"
    OPERATOR_PAUSE = "operator pause"
    OPERATOR_RESUME = "operator resume"
    OPERATOR_ABORT = "operator abort"
    OPERATOR_RELEASE = "operator release"
    NOTHING_TO_RELEASE = "nothing to release"
    REACHED = "reached"
    REPLANNING = "replanning"
    HALTED = "halted"  # every vehicle holds, waiting for the operator
    ABORTED = "aborted"
    SEARCH_COMPLETE = "search complete"
    SEARCH_STARTED = "search started"
    TEAM_READY = "team ready"  # a gated team (`RunConfig.gated`) at its waypoints 0, waiting for `Go`
    RELIEF_TAKING_OFF = "relief taking off"  # a spare relieving a teammate, at its take-off time
    RELIEF_STARTED = "relief started"  # it starts its mission at its pad: it watches from now
    RELIEVED = "relieved"  # its relief holds its point: it leaves (lands)
    HOME = "home"  # --end home: back where it took off (or no route there), landing
    SEPARATION_WAIT = "separation wait"  # holds: a teammate ahead is closer than the separation
    SEPARATION_RESUMED = "separation resumed"  # the teammate is apart, or no longer ahead, or it waited long enough

    @classmethod
    def operator(cls, action: OperatorAction) -> NoteKind:
        return cls(f"operator {action.value}")


@dataclass(frozen=True)
class Note(_Json):
    """A coordinator decision worth journaling and showing (`what` names it)."""

    what: NoteKind
    drone: str | None = None
    detail: str = ""


EVENT_TYPES = {
    cls.__name__: cls
    for cls in (
        Position,
        TruePosition,
        Status,
        ItemReached,
        MissionCurrent,
        AutopilotText,
        FenceBreached,
        Rebooted,
        LinkLost,
        LinkRegained,
        CommandDone,
        Operator,
        ReplanFailed,
        Go,
    )
}


def event_from_json(data: dict) -> Event:
    """The event a journal line's `event` holds."""
    if data["type"] == "Replanned":
        return Replanned.from_json(data)
    d = dict(data)
    cls = EVENT_TYPES[d.pop("type")]
    if cls is Operator:
        d["action"] = OperatorAction(d["action"])
    return cls(**d)
