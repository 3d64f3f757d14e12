"""Fewest drones for a guaranteed search: the registered team methods (`methods.METHODS`),
tried in turn. One drone if it can (on a large floor of rooms the division comes first, and one
drone only where the composed tour finds it); at a sensor range then the line sweep (drones
abreast, `line_sweep`; kept unless another method needs fewer); else the division by guards
(static guards cut the floor into parts that explorers clear, `division`) and, for team sizes
below it, the team sweep (an explorer helped at delegation points by teammates that hold them)
and, on small G_v, the joint team search (any drone may move next); else the static-guard
cover, which always clears and bounds the count from above. In sweeps and team searches drones
move one at a time; in a division explorers of different parts, and in a line sweep the whole
line, fly at the same time."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from planner.budget import Budget
from planner.composed.structures import FloorStructures, floor_structures, room_structures
from planner.cooperation.methods import METHODS
from planner.cooperation.static_cover import static_cover
from planner.cooperation.team_method import Attempt, Outcome, TeamContext, TeamMethod, TeamResult
from planner.errors import NoPlanError
from planner.floors.floorplan import Floor
from planner.plan_file import DronePlan
from planner.search.critical_points import CriticalPoint
from planner.search.space import Space
from planner.single_drone import MIN_ROOMS

if TYPE_CHECKING:
    from planner.composed.composition import Progress
    from planner.cooperation.line_sweep import RangeBound
    from planner.cooperation.sweep import Deliberation

GREED_M_PER_M2 = 3.0
LARGE_REFLEX = 40  # floors with more reflex vertices (and MIN_ROOMS rooms) get `room_structures`


@dataclass(frozen=True, eq=False)
class TeamPlan:
    result: TeamResult  # the winning method's
    lower_bound: int
    cover: tuple[tuple[float, float], ...]  # static-guard cover positions (its size: upper bound)
    attempts: tuple[Attempt, ...]
    structures: FloorStructures
    range_bound: RangeBound | None = None  # with a sensor range: the range lower bound (in `lower_bound`)

    @property
    def drones(self) -> tuple[DronePlan, ...]:
        return self.result.drones

    @property
    def method(self) -> str:
        return self.result.method

    @property
    def upper_bound(self) -> int:
        return len(self.cover)

    @property
    def smaller_team(self) -> SmallerTeam:
        why = lower_why(self.lower_bound, self.range_bound)
        return smaller_team(len(self.drones), self.lower_bound, self.attempts, why)

    def cut_views(self) -> tuple:
        """What the picture draws as cuts (`TeamResult.cut_views`)."""
        return self.result.cut_views(self.structures)

    @property
    def parts(self) -> tuple:
        return self.result.parts()

    @property
    def critical_points(self) -> tuple[CriticalPoint, ...]:
        return self.structures.cps

    @property
    def flyable(self):
        return self.structures.flyable


def plan_team(
    floor: Floor,
    *,
    max_drones: int | None = None,
    clearance_m: float = 0.3,
    start: tuple[float, float] | None = None,
    budget: Budget,
    greed_m_per_m2: float = GREED_M_PER_M2,
    deliberate: Callable[[int], Deliberation] | None = None,
    mapper: Callable = map,
    progress: Progress | None = None,
    sensor_range_m: float | None = None,
    position_error_m: float = 0.0,
    min_gap_m: float = 0.0,
    methods: Sequence[TeamMethod] = METHODS,
) -> TeamPlan:
    """Plan with the fewest drones we reach, at most `max_drones` (None: no limit), for drones
    seeing within `sensor_range_m` (None: unlimited; every part below honours it), by the
    team `methods` in turn (`search`).

    The static cover's posts keep `min_gap_m` apart where they can (the team-start gap,
    `planner.starts.min_gap`), so that its drones can take off from them; a post, or a
    division's explorer start, nearer another drone's start is flown to from a take-off point
    that far off (`take_offs`).
    `deliberate(n)` gives the sweep's help policy for a team of n (default: least commitment
    directly; the offline planner passes the protocol, `ProtocolDeliberation`).
    NoPlanError when `max_drones` is below what we reach (the message gives the bounds);
    PlanningTimeout only if the budget ends before even the static cover is known.
    """
    # A large floor of rooms behind doors gets small structures (its core and its doors).
    large = len(Space(floor.polygon).reflex) > LARGE_REFLEX
    rooms = (
        room_structures(
            floor,
            clearance_m,
            start,
            check=budget.check,
            min_rooms=MIN_ROOMS,
            sensor_range_m=sensor_range_m,
            position_error_m=position_error_m,
        )
        if large
        else None
    )
    fs = rooms or floor_structures(
        floor,
        clearance_m,
        start,
        check=budget.check,
        sensor_range_m=sensor_range_m,
        position_error_m=position_error_m,
    )
    try:
        cover = static_cover(fs, check=budget.check, min_gap_m=min_gap_m)
    except NoPlanError:  # posts that far apart do not see it all: closer ones (the start rule decides)
        cover = static_cover(fs, check=budget.check)
    lower = 2 if floor.holes else 1
    range_bound = None
    if sensor_range_m is not None:
        from planner.cooperation.line_sweep import range_lower_bound

        range_bound = range_lower_bound(floor, sensor_range_m)
        lower = max(lower, range_bound.drones)
    limit = math.inf if max_drones is None else max_drones
    if limit < lower:
        raise NoPlanError(
            f"{max_drones} drone(s) cannot clear {floor.name}: at least {lower} are needed "
            f"({lower_why(lower, range_bound)})"
        )
    context = TeamContext(
        floor=floor,
        structures=fs,
        cover=tuple(cover),
        lower=lower,
        range_bound=range_bound,
        max_drones=max_drones,
        start=start,
        clearance_m=clearance_m,
        sensor_range_m=sensor_range_m,
        position_error_m=position_error_m,
        min_gap_m=min_gap_m,
        greed_m_per_m2=greed_m_per_m2,
        mapper=mapper,
        progress=progress,
        deliberate=deliberate,
        rooms=rooms is not None,
        budget=budget,
        limit=limit,
    )
    found = search(context, methods)
    if found is None:
        tried = ", ".join(f"{a.drones} by {a.method} ({a.outcome})" for a in context.attempts)
        raise NoPlanError(
            f"found no plan for {floor.name} with at most {max_drones} drone(s) (tried {tried}); that does not "
            f"prove {max_drones} too few: only the lower bound {lower} is proved ({lower_why(lower, range_bound)}), "
            "and the "
            f"static-guard cover takes {len(cover)}"
        )
    return TeamPlan(found.finished(context), lower, tuple(cover), tuple(context.attempts), fs, range_bound)


def search(context: TeamContext, methods: Sequence[TeamMethod]) -> TeamResult | None:
    """The fewest-drone result of `methods`, tried in order. A method tried once that reaches
    the lower bound ends the search; else it is the best so far if it needs no more drones
    than the best before. A run of `per_size` methods is tried at each team size from the
    lower bound up (fewer than the static cover, at most `context.limit`), each in turn, until
    one finds a plan (it is the result) or the best so far needs no more drones, or the time
    is out (the best so far is the result)."""
    k = 0
    while k < len(methods):
        if methods[k].per_size:
            run = list(itertools.takewhile(lambda m: m.per_size, methods[k:]))
            k += len(run)
            found = _by_size(context, run)
            if found is not None:
                return found
            continue
        method = methods[k]
        k += 1
        if not method.applies(context):
            continue
        found = method.plan(context, context.most)
        if found is None:
            continue
        if context.best is None or found.drones_needed <= context.best.drones_needed:
            context.best = found
        if found.drones_needed <= context.lower:
            return found
    return context.best


def _by_size(context: TeamContext, methods: Sequence[TeamMethod]) -> TeamResult | None:
    n = max(context.lower, 2)
    while n < len(context.cover) and n <= context.limit:
        best = context.best
        if best is not None and (n >= best.drones_needed or context.budget.expired):
            return best
        if context.budget.expired:  # out of time: the methods after these
            break
        for method in methods:
            if context.budget.expired:
                break
            if method.applies(context) and (found := method.plan(context, n)) is not None:
                return found
        n += 1
    return None


LOWER_BOUND = {1: "a search needs a drone", 2: "with a hole, the shadow behind it never vanishes for one drone"}


def lower_why(lower: int, range_bound: RangeBound | None) -> str:
    """What proves the lower bound `lower`: a hole, or the range bound's square."""
    if range_bound is not None and range_bound.drones == lower and lower > 1:
        return (
            f"a {range_bound.side_m:.1f} m square of free space needs ceil(side / 2r) = {lower} drones "
            "at this range (line_sweep.range_lower_bound)"
        )
    return LOWER_BOUND[min(lower, 2)]


@dataclass(frozen=True)
class SmallerTeam:
    """Whether a team smaller than the plan's is ruled out (and by what), found or only not
    found, in a `verdict` line; a `note` on it; and, not found, the smaller teams `tried`.
    str(): all of it, as a plan's stats keep it."""

    verdict: str
    note: str = ""
    tried: tuple[str, ...] | None = None  # not found: "N by METHOD: OUTCOME" for each smaller team tried

    def __str__(self) -> str:
        parts = [self.verdict, *([self.note] if self.note else [])]
        if self.tried is not None:
            parts.append(f"tried {'; '.join(self.tried) or 'no smaller team'}")
        return "; ".join(parts)


def smaller_team(drones: int, lower: int, attempts: Sequence[Attempt], why: str | None = None) -> SmallerTeam:
    """Whether a team smaller than `drones` is ruled out (and by what) or only not found."""
    why = why or LOWER_BOUND[min(lower, 2)]
    if drones <= lower:
        return SmallerTeam(f"ruled out: {why}" if drones > 1 else "none: one drone is the fewest")
    found = min(
        (a for a in attempts if a.outcome is Outcome.PLANNED and a.drones < drones),
        key=lambda a: a.drones,
        default=None,
    )
    if found is not None:
        return SmallerTeam(
            f"found: {found.drones} by {found.method}", "the others explore parts at the same time, to end sooner"
        )
    tried = tuple(f"{a.drones} by {a.method}: {a.outcome.text}" for a in attempts if a.drones < drones)
    return SmallerTeam(f"not found (not ruled out: only {lower} is proved, {why})", tried=tried)
