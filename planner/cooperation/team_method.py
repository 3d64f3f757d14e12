"""What a team method is to `plan_team`: a `TeamMethod` (its name, when it applies, and
`plan(context, drones)`), the `TeamContext` it plans in, and the `TeamResult` it finds, which
answers all that the rest of the planner asks of a team plan (drone plans, cuts, parts, debug)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any, Protocol

from planner.budget import Budget
from planner.composed.structures import FloorStructures
from planner.errors import PlanningTimeout
from planner.floors.floorplan import Floor
from planner.plan_file import DronePlan

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from planner.composed.composition import Progress
    from planner.cooperation.line_sweep import RangeBound
    from planner.cooperation.sweep import Deliberation
    from planner.single_drone import RoomRoutes


class Outcome(StrEnum):
    """How an attempt ended (the value is what planner_debug.json says)."""

    PLANNED = "planned"
    NO_PLAN = "no-plan"
    NEEDS_MORE = "needs-more"
    STATE_CAP = "state-cap"
    TIMEOUT = "timeout"

    @property
    def text(self) -> str:
        """In words, for a plan's account of smaller teams."""
        return OUTCOME_TEXT[self]


OUTCOME_TEXT = {
    Outcome.PLANNED: "planned",
    Outcome.NO_PLAN: "no plan found",
    Outcome.NEEDS_MORE: "the sweep asked for one more drone",
    Outcome.STATE_CAP: "state cap reached",
    Outcome.TIMEOUT: "time limit reached",
}


@dataclass(frozen=True)
class Attempt:
    """One team size tried, by one method, and how it ended."""

    drones: int
    method: str
    outcome: Outcome
    time_s: float
    detail: str = ""


class TeamResult(Protocol):
    """A team plan found by one method."""

    @property
    def method(self) -> str:
        """The method, as the plan's stats name it."""
        ...

    @property
    def drones(self) -> tuple[DronePlan, ...]: ...

    @property
    def length_m(self) -> float:
        """Metres flown by all drones."""
        ...

    @property
    def makespan_m(self) -> float:
        """The longest flight in time (a sweep: all moves in turn; a division: the longest explorer)."""
        ...

    @property
    def drones_needed(self) -> int:
        """The team size compared between methods (a division's extra explorers are not needed)."""
        ...

    def finished(self, context: TeamContext) -> TeamResult:
        """The result as flown, once it won (a division hands its posts out)."""
        ...

    def cut_views(self, fs: FloorStructures) -> tuple[Polygon, ...]:
        """What the picture draws as cuts (views held by guards or helpers)."""
        ...

    def parts(self) -> tuple[Polygon, ...]:
        """The parts the plan clears one by one (a division's), for the picture."""
        ...

    def debug_info(self) -> dict[str, Any]:
        """The method's own structures, as plain JSON sections of planner_debug.json."""
        ...


@dataclass(frozen=True, eq=False)
class Planned:
    """A `TeamResult` that is only its drone plans: no cuts, no parts, nothing to debug."""

    method: str
    drones: tuple[DronePlan, ...]
    length_m: float
    makespan_m: float

    @property
    def drones_needed(self) -> int:
        return len(self.drones)

    def finished(self, context: TeamContext) -> TeamResult:
        return self

    def cut_views(self, fs: FloorStructures) -> tuple[Polygon, ...]:
        return ()

    def parts(self) -> tuple[Polygon, ...]:
        return ()

    def debug_info(self) -> dict[str, Any]:
        return {}


@dataclass(eq=False)
class TeamContext:
    """One `plan_team` call as its methods see it. The inputs are fixed; `budget`, `limit`
    (the most drones a later method may use), `best` (the fewest-drone result so far),
    `attempts` and `rooms_planned` change as methods run."""

    floor: Floor
    structures: FloorStructures
    cover: tuple[tuple[float, float], ...]  # the static-guard cover (its size: the upper bound)
    lower: int  # the proved lower bound
    range_bound: RangeBound | None
    max_drones: int | None
    start: tuple[float, float] | None
    clearance_m: float
    sensor_range_m: float | None
    position_error_m: float
    min_gap_m: float
    greed_m_per_m2: float
    mapper: Callable
    progress: Progress | None
    deliberate: Callable[[int], Deliberation] | None
    rooms: bool  # the structures are a large floor's rooms (`room_structures`)
    budget: Budget
    limit: float
    best: TeamResult | None = None
    attempts: list[Attempt] = field(default_factory=list)
    rooms_planned: RoomRoutes | None = None  # the rooms' local routes, once planned
    memo: dict[object, Any] = field(default_factory=dict)  # what methods share over team sizes

    @property
    def most(self) -> int:
        """The most drones worth a method's while: at most `limit`, fewer than the static cover."""
        return int(min(self.limit, len(self.cover) - 1))

    @property
    def rooms_first(self) -> bool:
        """A floor of rooms: its division is tried first, before one drone."""
        return self.rooms and self.lower == 1 and len(self.cover) > 1

    def deliberation(self, drones: int) -> Deliberation:
        """The help policy for a team of `drones` (default: least commitment)."""
        from planner.cooperation.sweep import least_commitment

        return self.deliberate(drones) if self.deliberate else least_commitment

    def tried(self, drones: int, method: str, outcome: Outcome, t0: float, detail: str = "") -> None:
        """Record an attempt begun at `t0`."""
        self.attempts.append(Attempt(drones, method, outcome, self.budget.clock() - t0, detail))

    def failed(self, drones: int, method: str, exc: Exception, t0: float) -> None:
        """Record an attempt that raised `exc`."""
        self.tried(drones, method, outcome_of(exc), t0, str(exc))


class TeamMethod(Protocol):
    """One way to plan a team. `plan_team` tries the registered methods in order: a method
    that is not `per_size` once, with `drones` the most it may use (`TeamContext.most`); the
    `per_size` ones in turn at each team size `drones` from the lower bound up, until the best
    result so far needs no more. None: nothing found (the attempt is in `context.attempts`)."""

    name: str
    per_size: bool

    def applies(self, context: TeamContext) -> bool: ...

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None: ...


def outcome_of(exc: Exception) -> Outcome:
    """The attempt outcome an exception from a method means."""
    from planner.cooperation.sweep import SweepFailed
    from planner.cooperation.team_search import StateCapReached

    if isinstance(exc, PlanningTimeout):
        return Outcome.TIMEOUT
    if isinstance(exc, StateCapReached):
        return Outcome.STATE_CAP
    if isinstance(exc, SweepFailed):
        return Outcome.NEEDS_MORE
    return Outcome.NO_PLAN
