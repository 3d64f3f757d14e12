"""The division by guards (static guards cut the floor into parts that explorers clear,
`division`): on a floor of rooms first of all, on a share of the time (a second or two, where
the exact one-drone search over the whole floor often takes all the time and finds nothing);
elsewhere after one drone; then over guard posts off G_v too (`fewest_guards`), for fewer
drones. Explorers of different parts fly at the same time; extra drones asked for explore too."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from planner.cooperation.team_method import Outcome, Planned, TeamContext, TeamResult
from planner.errors import NoPlanError, PlanningTimeout
from planner.single_drone import room_routes

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from planner.composed.structures import FloorStructures
    from planner.cooperation.division import Division
    from planner.cooperation.sweep import Deliberation

DIVISION_SHARE = 0.5  # of the time limit, for the division tried first on a floor of rooms
NAME = "division by guards"


@dataclass(frozen=True, eq=False)
class DivisionPlanned(Planned):
    division: Division
    needed: int  # drones the division needs (extra explorers end sooner)

    @staticmethod
    def of(division: Division) -> DivisionPlanned:
        return DivisionPlanned(
            NAME, division.drone_plans(), division.length_m, division.makespan_m, division, division.drones
        )

    @property
    def drones_needed(self) -> int:
        return self.needed

    def finished(self, context: TeamContext) -> TeamResult:
        """Extra drones asked for explore parts at the same time (same guards); explorers
        take off clear of the others; the team is asked who flies which route."""
        division = self.division
        if context.max_drones is not None and context.max_drones > division.drones:
            division = division.with_explorers(context.structures, 1 + context.max_drones - division.drones)
        division = _taking_off(division, context.structures.flyable, context.min_gap_m)
        plans = division.drone_plans(_hold_posts(division, context.deliberation(division.drones)))
        return DivisionPlanned(NAME, plans, division.length_m, division.makespan_m, division, self.needed)

    def cut_views(self, fs: FloorStructures) -> tuple[Polygon, ...]:
        return tuple(fs.space.view(g) for g in self.division.guards)

    def parts(self) -> tuple[Polygon, ...]:
        return tuple(p.region for p in self.division.parts)


class RoomsDivision:
    """The division on a floor of rooms, first (its rooms' routes serve one drone too)."""

    name = NAME
    per_size = False

    def applies(self, context: TeamContext) -> bool:
        return context.rooms_first

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        t0, share = context.budget.clock(), context.budget.share(DIVISION_SHARE)
        fs = context.structures
        context.rooms_planned = room_routes(fs.rooms, fs.space, context.clearance_m, context.mapper, share)
        return _division(context, drones, share, 1, t0)


class GuardDivision:
    """The division where one drone did not do (with at least one guard once one drone was
    shown not to clear the floor)."""

    name = NAME
    per_size = False

    def applies(self, context: TeamContext) -> bool:
        return len(context.cover) > 1 and not context.rooms_first

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        single_failed = any(a.drones == 1 and a.outcome == Outcome.NO_PLAN for a in context.attempts)
        return _division(context, drones, context.budget.share(), int(single_failed))


class FewerGuards:
    """A division with fewer drones than the best so far (and at least the lower bound) over
    guard posts off G_v too (`fewest_guards`); with no given start."""

    name = "division by guards (posts)"
    per_size = False

    def applies(self, context: TeamContext) -> bool:
        return len(context.cover) > 1 and context.start is None

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        from planner.cooperation.fewest_guards import fewer_guards

        best = math.inf if context.best is None else context.best.drones_needed
        guards = range(max(1, context.lower - 1), int(min(best - 1, drones)))
        if not guards:
            return None
        t0 = context.budget.clock()
        found = fewer_guards(
            context.structures, guards=guards, clearance_m=context.clearance_m, budget=context.budget.share()
        )
        outcome = Outcome.PLANNED if found.division else Outcome.TIMEOUT if found.timed_out else Outcome.NO_PLAN
        n = len(found.division.guards) + 1 if found.division else guards.start + 1  # the smallest team tried
        detail = f"{found.sets_tried} guard sets of {found.posts} posts planned, guard counts {list(found.sizes)}"
        context.tried(n, self.name, outcome, t0, detail)
        return DivisionPlanned.of(found.division) if found.division else None


def _division(
    context: TeamContext, drones: int, budget, min_guards: int, t0: float | None = None
) -> DivisionPlanned | None:
    """`divide` with at most `drones` drones on `budget`; the attempt (timed from `t0`, default
    now) goes to the context."""
    from planner.cooperation.division import divide

    t0 = budget.clock() if t0 is None else t0
    try:
        division = divide(
            context.structures,
            max_drones=drones,
            clearance_m=context.clearance_m,
            budget=budget,
            min_guards=min_guards,
            rooms_planned=context.rooms_planned,
        )
    except (NoPlanError, PlanningTimeout) as exc:
        context.failed(drones, NAME, exc, t0)
        return None
    detail = f"{len(division.guards)} guards, {len(division.parts)} parts"
    context.tried(division.drones, NAME, Outcome.PLANNED, t0, detail)
    return DivisionPlanned.of(division)


def _taking_off(division: Division, flyable, min_gap_m: float) -> Division:
    """`division` with each explorer that would start within `min_gap_m` of a guard's post or
    another explorer's start flown to its route from a take-off point that far off (`take_offs`;
    the start rule would otherwise judge the moved plan by verifying it, again and again)."""
    from planner.cooperation.division import Division
    from planner.cooperation.take_offs import take_offs

    routes = take_offs([*((g,) for g in division.guards), *division.explorers], flyable, min_gap_m)
    return Division(division.guards, division.parts, tuple(routes[len(division.guards) :]))


def _hold_posts(division: Division, deliberate: Deliberation) -> list[int]:
    """Which drone flies each route of the division (explorers, then guard posts), asked of
    the team as the paper does: the first explorer requests Type I help (clear an independent
    part) for every other explorer's parts, then Type II help (hold a point) at each guard
    post, with what is left to clear as the contaminated area; the idle drones offer the
    flight from the explorer's start."""
    from planner.cooperation.sweep import Bid, HelpRequest, SweepFailed
    from planner.deliberation import Role

    roles = {k: Role.EXPLORER if k == 0 else Role.IDLE for k in range(division.drones)}
    start = division.explorers[0][0]
    left_m2 = sum(p.region.area for p in division.parts)
    asks = [(-1, route[0], True) for route in division.explorers[1:]]
    asks += [(-1, post, False) for post in division.guards]
    drones = [0]
    for rnd, (node, point, clear_part) in enumerate(asks):
        offers = [Bid(k, Role.IDLE, math.dist(start, point), 0.0, ()) for k, r in roles.items() if r is Role.IDLE]
        chosen = deliberate(HelpRequest(0, node, point, left_m2, rnd, clear_part=clear_part), dict(roles), offers)
        if chosen is None:
            raise SweepFailed(f"no teammate takes the route from {point[0]:.2f},{point[1]:.2f}")
        roles[chosen.drone] = Role.EXPLORER if clear_part else Role.GUARD
        drones.append(chosen.drone)
    return drones
