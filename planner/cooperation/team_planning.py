"""Fewest drones for a guaranteed search: one drone if it can (on a large floor of rooms the
division comes first, and one drone only where the composed tour finds it); at a sensor range
then the line sweep (drones abreast, `line_sweep`; kept unless another method needs fewer);
else the division by guards (static guards cut the floor into parts that explorers clear,
`division`) and, for team sizes below it, the team sweep (an explorer helped at delegation
points by teammates that hold them) and, on small G_v, the joint team search (any drone may
move next); else the static-guard cover, which always clears and bounds the count from above.
In sweeps and team searches drones move one at a time; in a division explorers of different
parts, and in a line sweep the whole line, fly at the same time."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from planner.composed.structures import (
    FloorStructures,
    floor_structures,
    room_structures,
    sparse_moves,
)
from planner.cooperation.static_cover import static_cover
from planner.cooperation.synchronise import drone_ids, synchronised_drones
from planner.cooperation.take_offs import take_offs
from planner.errors import NoPlanError, PlanningTimeout
from planner.floors.floorplan import Floor
from planner.floors.transit import transit_route
from planner.plan_file import DronePlan, Waypoint
from planner.search.critical_points import CriticalPoint
from planner.search.space import Space
from planner.search.surveillance import Budget
from planner.single_drone import MIN_ROOMS, RoomRoutes, plan_single_drone, room_routes

if TYPE_CHECKING:  # the team methods load in `plan_team` when one drone does not do
    from planner.composed.composition import Progress
    from planner.cooperation.division import Division
    from planner.cooperation.line_sweep import LineSweep, RangeBound
    from planner.cooperation.sweep import Deliberation, SweepResult
    from planner.cooperation.team_search import TeamSearchResult

GREED_M_PER_M2 = 3.0
LARGE_REFLEX = 40  # floors with more reflex vertices (and MIN_ROOMS rooms) get `room_structures`
MAX_TEAM_STATES = 200_000
SINGLE_SHARE = 0.75  # of the time limit, for the one-drone attempt
DIVISION_SHARE = 0.5  # of the time limit, for the division tried first on a floor of rooms
COMPOSED_SHARE = 0.25  # of the time left, for the composed one-drone plan once a division is found
# (team move maps, idle drones follow the explorer): fast maps first, then finer, then the convoy
SWEEP_VARIANTS = (("factored", False), ("sampled", False), ("factored", True))
MAX_JOINT_SEARCH_NODES = 16
OTHERS_SHARE = 0.1  # of the time left, for methods that might beat a line sweep
# the joint search (any drone may move next) only on small G_v; on a larger one the sweep moves on a
# thinned G_v (`sparse_moves`)
SPARSE_MOVES_NODES = 24


@dataclass(frozen=True)
class Attempt:
    """One team size tried: `outcome` is planned, no-plan, state-cap or timeout."""

    drones: int
    method: str
    outcome: str
    time_s: float
    detail: str = ""


@dataclass(frozen=True, eq=False)
class TeamPlan:
    drones: tuple[DronePlan, ...]
    method: str  # single drone, team search, static cover
    lower_bound: int
    cover: tuple[tuple[float, float], ...]  # static-guard cover positions (its size: upper bound)
    length_m: float  # metres flown by all drones
    makespan_m: float  # longest flight in time (sweep: all moves in turn; division: longest explorer)
    attempts: tuple[Attempt, ...]
    structures: FloorStructures
    search: TeamSearchResult | None = None
    sweep: SweepResult | None = None
    division: Division | None = None
    line: LineSweep | None = None
    range_bound: RangeBound | None = None  # with a sensor range: the range lower bound (in `lower_bound`)

    @property
    def upper_bound(self) -> int:
        return len(self.cover)

    @property
    def smaller_team(self) -> str:
        why = lower_why(self.lower_bound, self.range_bound)
        return smaller_team(len(self.drones), self.lower_bound, self.attempts, why)

    def cut_views(self) -> tuple:
        """What the picture draws as cuts: the views held at the guard posts of a division, or
        at the delegation points where the sweep asked for help."""
        if self.division is not None:
            return tuple(self.structures.space.view(g) for g in self.division.guards)
        if self.sweep is not None:
            return tuple(self.structures.views[h.request.node] for h in self.sweep.help if h.chosen is not None)
        return ()

    @property
    def parts(self) -> tuple:
        return tuple(p.region for p in self.division.parts) if self.division is not None else ()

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
) -> TeamPlan:
    """Plan with the fewest drones we reach, at most `max_drones` (None: no limit), for drones
    seeing within `sensor_range_m` (None: unlimited; every part below honours it).

    The static cover's posts keep `min_gap_m` apart where they can (the team-start gap,
    `planner.starts.min_gap`), so that its drones can take off from them; a post, or a
    division's explorer start, nearer another drone's start is flown to from a take-off point
    that far off (`take_offs`).
    `deliberate(n)` gives the sweep's help policy for a team of n (default: least commitment
    directly; the offline planner passes the protocol, `ProtocolDeliberation`).
    NoPlanError when `max_drones` is below what we reach (the message gives the bounds);
    PlanningTimeout only if the budget ends before even the static cover is known.
    """
    clock = budget.clock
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
    attempts: list[Attempt] = []
    line = None

    def done(drones, method, length_m, makespan_m, search=None, sweep=None, division=None) -> TeamPlan:
        return TeamPlan(
            tuple(drones),
            method,
            lower,
            cover,
            length_m,
            makespan_m,
            tuple(attempts),
            fs,
            search,
            sweep,
            division,
            line if method == "line sweep" else None,
            range_bound,
        )

    if limit < lower:
        raise NoPlanError(
            f"{max_drones} drone(s) cannot clear {floor.name}: at least {lower} are needed "
            f"({lower_why(lower, range_bound)})"
        )
    division = None
    fewest = math.inf  # drones the division needs (extra ones explore at the same time)
    # A floor of rooms: the division first, on a share of the time (a second or two, where the
    # exact one-drone search over the whole floor often takes all the time and finds nothing).
    rooms_first = rooms is not None and lower == 1 and len(cover) > 1
    planned_rooms = None  # the rooms' local routes, for the division and the composed tour both
    if rooms_first:
        t0, share = clock(), budget.share(DIVISION_SHARE)
        planned_rooms = room_routes(fs.rooms, fs.space, clearance_m, mapper, share)
        division = _division(fs, attempts, min(limit, len(cover) - 1), clearance_m, share, 1, planned_rooms, t0)
        fewest = division.drones if division is not None else math.inf
    if lower == 1 and len(cover) > 1:
        t0 = clock()
        try:
            # One drone is the best outcome: it gets most of the time (a division is quick); with
            # a division in hand, a share, and one drone only where the composed tour finds it
            # (it finds it in a second or two, or fails in ten).
            single = plan_single_drone(
                floor,
                clearance_m=clearance_m,
                start=start,
                budget=budget.share(SINGLE_SHARE if division is None else COMPOSED_SHARE),
                mapper=mapper,
                progress=progress,
                sensor_range_m=sensor_range_m,
                structures=None if rooms else fs,
                position_error_m=position_error_m,
                exact=division is None,
                rooms_planned=planned_rooms,
            )
            attempts.append(Attempt(1, "single drone", "planned", clock() - t0))
            wps = tuple(Waypoint(x, y) for x, y in single.waypoints)
            return done([DronePlan("d1", wps)], "single drone", single.length_m, single.length_m)
        except (NoPlanError, PlanningTimeout) as exc:
            attempts.append(Attempt(1, "single drone", _kind(exc), clock() - t0, str(exc)))
    if sensor_range_m is not None and start is None and len(cover) > lower:
        # Then the line sweep: where it reaches the lower bound nothing else is tried, and
        # elsewhere the other methods must beat it (a method that needs fewer drones wins).
        line = _line(
            floor, attempts, min(limit, len(cover) - 1), clearance_m, sensor_range_m, position_error_m, budget, mapper
        )
        if line is not None:
            plan = done(line.drones, "line sweep", line.length_m, line.makespan_m)
            if len(line.drones) <= lower:
                return plan
            limit = min(limit, len(line.drones) - 1)
            budget = budget.share(OTHERS_SHARE)
            if division is not None and division.drones > limit:  # the rooms' division: the line beats it
                division, fewest = None, math.inf
    # One drone does not do: the team methods, loaded only now (a house's plan never needs them).
    from planner.cooperation.sweep import SweepFailed, least_commitment, sweep
    from planner.cooperation.team_search import StateCapReached, TeamGraph, TeamSearchExhausted, team_search

    # (with a `start`, a division's drones fly to their posts from there: `planner.starts`)
    if len(cover) > 1 and not rooms_first:
        single_failed = any(a.drones == 1 and a.outcome == "no-plan" for a in attempts)
        division = _division(fs, attempts, min(limit, len(cover) - 1), clearance_m, budget.share(), int(single_failed))
        fewest = division.drones if division is not None else math.inf
    if len(cover) > 1 and start is None:
        fewer = _fewer_guards(fs, attempts, lower, min(fewest - 1, limit, len(cover) - 1), clearance_m, budget)
        if fewer is not None:
            division, fewest = fewer, fewer.drones
    if division is not None and max_drones is not None and max_drones > division.drones:
        # Extra drones explore parts at the same time: same guards, more explorers.
        division = division.with_explorers(fs, 1 + max_drones - division.drones)
    starts_node = [0] if start is not None else sorted(fs.gv.nodes)
    sweep_start = 0 if start is not None else widest_view(fs)
    moves_fs = sparse_moves(fs) if fs.gv.number_of_nodes() > SPARSE_MOVES_NODES else fs
    graphs = {strategy: TeamGraph(moves_fs, strategy=strategy) for strategy in ("factored", "sampled")}
    n = max(lower, 2)
    while n < len(cover) and n <= limit:
        if division is not None and (n >= fewest or budget.expired):
            division = _taking_off(division, fs.flyable, min_gap_m)
            assigned = _hold_posts(division, deliberate(division.drones) if deliberate else least_commitment)
            return done(
                division.drone_plans(assigned),
                "division by guards",
                division.length_m,
                division.makespan_m,
                division=division,
            )
        if budget.expired:  # out of time: the static cover (below) is the plan
            break
        for strategy, convoy in SWEEP_VARIANTS:
            if budget.expired:
                break
            tg = graphs[strategy]
            name = f"team sweep ({strategy}{', convoy' if convoy else ''})"
            t0 = clock()
            tg.budget = budget.share()
            try:
                swept = sweep(
                    tg, n, sweep_start, deliberate=deliberate(n) if deliberate else least_commitment, convoy=convoy
                )
            except (SweepFailed, PlanningTimeout) as exc:
                attempts.append(Attempt(n, name, _kind(exc), clock() - t0, str(exc)))
                continue
            attempts.append(Attempt(n, name, "planned", clock() - t0, f"{len(swept.help)} help requests"))
            return done(
                synchronised_drones(moves_fs, swept.starts, swept.moves),
                "team sweep",
                swept.length_m,
                swept.length_m,
                sweep=swept,
            )
        if fs.gv.number_of_nodes() <= MAX_JOINT_SEARCH_NODES and not budget.expired:
            t0 = clock()
            joint = TeamGraph(fs, budget=budget.share())
            try:
                result = team_search(
                    joint, [(v,) * n for v in starts_node], greed_m_per_m2=greed_m_per_m2, max_states=MAX_TEAM_STATES
                )
            except (TeamSearchExhausted, StateCapReached, PlanningTimeout) as exc:
                attempts.append(Attempt(n, "team search", _kind(exc), clock() - t0, str(exc)))
            else:
                attempts.append(Attempt(n, "team search", "planned", clock() - t0, f"{result.states_expanded} states"))
                return done(
                    synchronised_drones(fs, result.starts, result.moves),
                    "team search",
                    result.length_m,
                    result.length_m,
                    result,
                )
        n += 1
    if line is not None:
        return done(line.drones, "line sweep", line.length_m, line.makespan_m)
    if len(cover) <= limit:
        attempts.append(Attempt(len(cover), "static cover", "planned", 0.0))
        if start is None:  # posts closer than the start gap are flown to
            routes = take_offs([(p,) for p in cover], fs.flyable, min_gap_m)
            drones = [DronePlan(i, tuple(Waypoint(*p) for p in r)) for i, r in zip(drone_ids(len(cover)), routes)]
            lengths = [sum(math.dist(a, b) for a, b in zip(r, r[1:])) for r in routes]
            return done(drones, "static cover", sum(lengths), max(lengths))
        # d1 flies from the given start to the nearest post; the posts' views cover the floor
        # once every drone holds its post.
        first = min(cover, key=lambda p: (math.dist(start, p), p))
        posts = [first] + [p for p in cover if p != first]
        route = (start, *transit_route(fs.flyable, start, first), first) if first != start else (start,)
        drones = [DronePlan(i, (Waypoint(*p),)) for i, p in zip(drone_ids(len(posts)), posts)]
        drones[0] = DronePlan("d1", tuple(Waypoint(*p) for p in route))
        length_m = sum(math.dist(a, b) for a, b in zip(route, route[1:]))
        return done(drones, "static cover", length_m, length_m)
    tried = ", ".join(f"{a.drones} by {a.method} ({a.outcome})" for a in attempts)
    raise NoPlanError(
        f"found no plan for {floor.name} with at most {max_drones} drone(s) (tried {tried}); that does not "
        f"prove {max_drones} too few: only the lower bound {lower} is proved ({lower_why(lower, range_bound)}), "
        "and the "
        f"static-guard cover takes {len(cover)}"
    )


OUTCOME = {
    "planned": "planned",
    "no-plan": "no plan found",
    "needs-more": "the sweep asked for one more drone",
    "state-cap": "state cap reached",
    "timeout": "time limit reached",
}
LOWER_BOUND = {1: "a search needs a drone", 2: "with a hole, the shadow behind it never vanishes for one drone"}


def lower_why(lower: int, range_bound: RangeBound | None) -> str:
    """What proves the lower bound `lower`: a hole, or the range bound's square."""
    if range_bound is not None and range_bound.drones == lower and lower > 1:
        return (
            f"a {range_bound.side_m:.1f} m square of free space needs ceil(side / 2r) = {lower} drones "
            "at this range (line_sweep.range_lower_bound)"
        )
    return LOWER_BOUND[min(lower, 2)]


def smaller_team(drones: int, lower: int, attempts: Sequence[Attempt], why: str | None = None) -> str:
    """Whether a team smaller than `drones` is ruled out (and by what) or only not found."""
    why = why or LOWER_BOUND[min(lower, 2)]
    if drones <= lower:
        return f"ruled out: {why}" if drones > 1 else "none: one drone is the fewest"
    found = min(
        (a for a in attempts if a.outcome == "planned" and a.drones < drones), key=lambda a: a.drones, default=None
    )
    if found is not None:
        return f"found: {found.drones} by {found.method}; the others explore parts at the same time, to end sooner"
    tried = "; ".join(f"{a.drones} by {a.method}: {OUTCOME[a.outcome]}" for a in attempts if a.drones < drones)
    return f"not found (not ruled out: only {lower} is proved, {why}); tried {tried or 'no smaller team'}"


def _division(
    fs: FloorStructures,
    attempts: list[Attempt],
    drones: float,
    clearance_m: float,
    budget: Budget,
    min_guards: int,
    rooms_planned: RoomRoutes | None = None,
    t0: float | None = None,
) -> Division | None:
    """`divide` with at most `drones` drones; the attempt (timed from `t0`, default now) goes to `attempts`."""
    from planner.cooperation.division import divide

    t0 = budget.clock() if t0 is None else t0
    try:
        division = divide(
            fs,
            max_drones=drones,
            clearance_m=clearance_m,
            budget=budget,
            min_guards=min_guards,
            rooms_planned=rooms_planned,
        )
    except (NoPlanError, PlanningTimeout) as exc:
        attempts.append(Attempt(int(drones), "division by guards", _kind(exc), budget.clock() - t0, str(exc)))
        return None
    detail = f"{len(division.guards)} guards, {len(division.parts)} parts"
    attempts.append(Attempt(division.drones, "division by guards", "planned", budget.clock() - t0, detail))
    return division


def _fewer_guards(
    fs: FloorStructures, attempts: list[Attempt], lower: int, drones: float, clearance_m: float, budget: Budget
) -> Division | None:
    """A division with at most `drones` drones (and at least `lower`) over guard posts off
    G_v too (`fewest_guards`); the attempt goes to `attempts`."""
    from planner.cooperation.fewest_guards import fewer_guards

    guards = range(max(1, lower - 1), int(drones))
    if not guards:
        return None
    t0 = budget.clock()
    found = fewer_guards(fs, guards=guards, clearance_m=clearance_m, budget=budget.share())
    outcome = "planned" if found.division else "timeout" if found.timed_out else "no-plan"
    n = len(found.division.guards) + 1 if found.division else guards.start + 1  # the smallest team tried
    detail = f"{found.sets_tried} guard sets of {found.posts} posts planned, guard counts {list(found.sizes)}"
    attempts.append(Attempt(n, "division by guards (posts)", outcome, budget.clock() - t0, detail))
    return found.division


def _line(
    floor: Floor,
    attempts: list[Attempt],
    max_drones: float,
    clearance_m: float,
    sensor_range_m: float,
    position_error_m: float,
    budget: Budget,
    mapper: Callable,
) -> LineSweep | None:
    """The verified line sweep with at most `max_drones` (`line_sweep`); the attempt goes to `attempts`."""
    from planner.cooperation.line_sweep import line_sweep

    t0 = budget.clock()
    try:
        found = line_sweep(
            floor,
            sensor_range_m=sensor_range_m,
            position_error_m=position_error_m,
            clearance_m=clearance_m,
            max_drones=max_drones,
            check=budget.check,
            mapper=mapper,
        )
    except PlanningTimeout as exc:
        attempts.append(Attempt(int(max_drones), "line sweep", "timeout", budget.clock() - t0, str(exc)))
        return None
    if found is None:
        attempts.append(Attempt(int(max_drones), "line sweep", "no-plan", budget.clock() - t0, "none verified"))
        return None
    detail = f"{found.moves} team moves, sweeping at {found.angle_deg:g} deg"
    attempts.append(Attempt(len(found.drones), "line sweep", "planned", budget.clock() - t0, detail))
    return found


def _taking_off(division: Division, flyable, min_gap_m: float) -> Division:
    """`division` with each explorer that would start within `min_gap_m` of a guard's post or
    another explorer's start flown to its route from a take-off point that far off (`take_offs`;
    the start rule would otherwise judge the moved plan by verifying it, again and again)."""
    from planner.cooperation.division import Division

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


def widest_view(fs: FloorStructures) -> int:
    """The G_v node that sees the most area (where the sweep starts)."""
    return max(sorted(fs.gv.nodes), key=lambda n: fs.views[n].area)


def _kind(exc: Exception) -> str:
    from planner.cooperation.sweep import SweepFailed
    from planner.cooperation.team_search import StateCapReached

    if isinstance(exc, PlanningTimeout):
        return "timeout"
    if isinstance(exc, StateCapReached):
        return "state-cap"
    if isinstance(exc, SweepFailed):
        return "needs-more"
    return "no-plan"
