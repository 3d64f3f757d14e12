"""A line of drones abreast that sweeps a floor at a limited sensor range, splitting round
racks and joining again (issue 27), and the range lower bound it is measured against.

The sweep. Along one of the floor's principal axes a line steps from one wall to the other.
At each station the free cross-section is a set of intervals; an interval of length L holds
n >= ceil(L / 2 rho) drones spread evenly along it, rho = sqrt(R^2 - s^2 / 4), where R is the
sensor range less the position error's reach and a margin (what a drone surely sees all round)
and s the least step: neighbours at most 2 rho apart stay within 2 R of each other over a step
of s (the distance between two points on two straight legs is largest at the legs' ends), so
the views of the line overlap at every moment and hold the frontier. Drones move from station
to station together, each leaving only once every drone has reached the station (`wait_for`).
Where an interval splits round a rack its drones split, in order (first sideways on the
station before the rack, then forward); where intervals join they join (forward, then
sideways). How many drones each interval holds is a flow over the stations: drones are
carried on, a drone with no interval to hold parks where it is (behind the frontier, in cleared
space), and a drone needed where none can come waits at its post from the start; the flow
uses the fewest drones. The argument above is the design; the proof is the verifier: a sweep
is returned only if `planner.verifier.verify_plan` clears it at its range and position error.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import networkx as nx
import shapely
from shapely import affinity
from shapely.geometry import LineString, Polygon

from planner.cooperation.synchronise import drone_ids
from planner.floors.floorplan import Floor
from planner.geometry.robust import corner_reach_m
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint

RANGE_MARGIN_M = 0.1  # the range is shrunk by this besides the position error (cells, range polygon)
WALL_GAP_M = 0.05  # stations and posts keep the flyable clearance plus this from the walls
MIN_STEP_M = 1.0  # the least step between stations (sets rho)
MAX_STEP_M = 2.5
RETRY_REACH = (1.0, 0.85)  # the reach, then shrunk, where no candidate verifies
MAX_VERIFIED = 4  # candidates judged at most (a verification takes seconds)
VERIFY_SEEDS = (0,)  # the nominal timing and one seeded timing (plan_floors checks all of them)
SQUARE_TOL_M = 0.01  # the bound's square search stops this close to the largest square
Interval = tuple[float, float]
XY = tuple[float, float]


@dataclass(frozen=True)
class RangeBound:
    """At least `drones` drones at range r: the free space holds an axis-parallel square of
    side `side_m`, and fewer than side / 2r drones never clear it (`range_lower_bound`)."""

    drones: int
    side_m: float


def range_lower_bound(floor: Floor, sensor_range_m: float) -> RangeBound:
    """The range lower bound: ceil(s / 2r) for the largest square of side s in the free space
    that we find, parallel to the axes or to the floor's principal axes (any square in the free
    space gives a valid bound).

    Why. A drone sees nothing beyond r, so whatever k drones see at a moment projects onto
    either side of the square in at most k intervals of length 2r. If 2kr < s, some line across
    the square parallel to each side is unseen, and the two cross at a point: an unseen cross
    touching all four sides. The drones move continuously, so a cross stays unseen for a while;
    finitely many such while-intervals cover the search, and two crosses of overlapping
    intervals meet (a line of one crosses a line of the other), so an arbitrarily fast evader
    moves from cross to cross and is never seen. Hence k >= s / 2r for any clearing plan,
    whatever the rest of the floor (the evader never leaves the square)."""
    side = 0.0
    for angle in {0.0, _principal_angles(floor.polygon)[0]}:
        poly = affinity.rotate(floor.polygon, -angle, origin=(0, 0), use_radians=True)
        lo, hi = 0.0, min(poly.bounds[2] - poly.bounds[0], poly.bounds[3] - poly.bounds[1]) / 2
        while hi - lo > SQUARE_TOL_M / 2:
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if _fits_square(poly, mid) else (lo, mid)
        side = max(side, 2 * lo)
    return RangeBound(max(1, math.ceil(side / (2 * sensor_range_m) - 1e-9)), side)


def _fits_square(poly: Polygon, half_m: float) -> bool:
    """Does an axis-parallel square of half-side `half_m` fit in `poly`? Its centre must be in
    `poly` and off the Minkowski sum of the boundary with the square (the hull of each wall
    edge moved to the square's four corners)."""
    corners = ((-half_m, -half_m), (-half_m, half_m), (half_m, half_m), (half_m, -half_m))
    rings = [poly.exterior, *poly.interiors]
    blocks = []
    for ring in rings:
        pts = list(ring.coords)
        for (ax, ay), (bx, by) in zip(pts, pts[1:]):
            hull = [(ax + dx, ay + dy) for dx, dy in corners] + [(bx + dx, by + dy) for dx, dy in corners]
            blocks.append(shapely.MultiPoint(hull).convex_hull)
    return not poly.difference(shapely.union_all(blocks)).is_empty


@dataclass(frozen=True)
class LineSweep:
    """A verified sweep: `drones` plans, the sweep direction (degrees from the x axis), how
    many team `moves`, `length_m` flown by all, `makespan_m` of the longest flight."""

    drones: tuple[DronePlan, ...]
    angle_deg: float
    moves: int
    length_m: float
    makespan_m: float


def line_sweep(
    floor: Floor,
    *,
    sensor_range_m: float,
    position_error_m: float,
    clearance_m: float,
    plan_clearance_m: float = 0.3,
    max_drones: float = math.inf,
    check: Callable[[], None] = lambda: None,
    mapper: Callable = map,
) -> LineSweep | None:
    """The verified line sweep of `floor` with the fewest drones we find over both principal
    axes and both directions (None: none verified with at most `max_drones`). `clearance_m`
    is the flyable clearance the posts keep from walls; `plan_clearance_m` the plan's own.
    Candidates are judged fewest drones first; where one fails, the next is tried, then all
    again with a shorter reach (more drones, shorter steps), at most `MAX_VERIFIED` in all."""
    from planner.verifier import verify_plan  # the judge, loaded only when a sweep is tried

    reach_m = sensor_range_m - corner_reach_m(position_error_m) - RANGE_MARGIN_M
    tried = 0
    for shrink in RETRY_REACH:
        if reach_m * shrink <= MIN_STEP_M:
            return None
        candidates = []
        for angle in _principal_angles(floor.polygon):
            for reverse in (False, True):
                check()
                turned = _turned(floor.polygon, angle, reverse)
                configs = _sweep_configs(turned, reach_m * shrink, clearance_m + WALL_GAP_M)
                if configs is None or len(configs[0]) > max_drones:
                    continue
                back = [[_turned_back(p, angle, reverse) for p in c] for c in configs]
                candidates.append((len(configs[0]), len(configs), angle, back))
        for _, _, angle, configs in sorted(candidates, key=lambda c: c[:2]):
            if tried == MAX_VERIFIED:
                return None
            check()
            tried += 1
            drones = synchronised_line(configs)
            plan = Plan(
                floor,
                drones,
                clearance_m=plan_clearance_m,
                sensor_range_m=sensor_range_m,
                position_error_m=position_error_m,
            )
            if verify_plan(plan, seeds=VERIFY_SEEDS, mapper=mapper).cleared:
                lengths = [d.path_length_m for d in drones]
                return LineSweep(drones, math.degrees(angle), len(configs) - 1, sum(lengths), max(lengths))
    return None


def _principal_angles(poly: Polygon) -> tuple[float, float]:
    """The directions (radians) of the sides of the floor's least rotated rectangle."""
    rect = list(poly.minimum_rotated_rectangle.exterior.coords)
    (ax, ay), (bx, by) = rect[0], rect[1]
    a = math.atan2(by - ay, bx - ax) % (math.pi / 2)
    if min(a, math.pi / 2 - a) < 1e-6:
        a = 0.0
    return a, a + math.pi / 2


def _turned(poly: Polygon, angle: float, reverse: bool) -> Polygon:
    """`poly` turned so that the sweep runs up the y axis (along `angle`, or against it)."""
    turn = math.pi / 2 - angle + (math.pi if reverse else 0.0)
    return affinity.rotate(poly, turn, origin=(0, 0), use_radians=True)


def _turned_back(p: XY, angle: float, reverse: bool) -> XY:
    turn = -(math.pi / 2 - angle + (math.pi if reverse else 0.0))
    c, s = math.cos(turn), math.sin(turn)
    return (c * p[0] - s * p[1], s * p[0] + c * p[1])


def _intervals(geom, y: float) -> list[Interval]:
    x0, _, x1, _ = geom.bounds
    cut = geom.intersection(LineString([(x0 - 1, y), (x1 + 1, y)]))
    parts = [cut] if cut.geom_type == "LineString" else list(getattr(cut, "geoms", []))
    out = []
    for part in parts:
        if part.geom_type == "LineString" and part.length > 1e-6:
            xs = [c[0] for c in part.coords]
            out.append((min(xs), max(xs)))
    merged: list[Interval] = []
    for a, b in sorted(out):  # a line through a vertex comes in pieces
        if merged and a - merged[-1][1] < 1e-6:
            merged[-1] = (merged[-1][0], max(b, merged[-1][1]))
        else:
            merged.append((a, b))
    return merged


def _stations(poly: Polygon, gap_m: float, steps: Callable[[float], float]) -> list[tuple[float, bool]]:
    """Line positions, each with whether it is the middle of a gap narrower than 2 `gap_m`
    between the y's of the floor's vertices (a wall's thickness, staggered rack ends): just
    inside every wider gap, and between them no farther apart than `steps(y)` allows."""
    ys = sorted({round(y, 6) for ring in (poly.exterior, *poly.interiors) for _, y in ring.coords})
    out: list[tuple[float, bool]] = []
    for e0, e1 in zip(ys, ys[1:]):
        if e1 - e0 <= 2 * gap_m + 1e-3:
            out.append(((e0 + e1) / 2, True))
            continue
        lo, hi = e0 + gap_m, e1 - gap_m
        k = max(1, math.ceil((hi - lo) / steps((lo + hi) / 2) - 1e-9))
        out += [(lo + (hi - lo) * i / k, False) for i in range(k + 1)]
    return out


def _open_between(poly: Polygon, a, b) -> bool:
    """Is every link between stations `a` and `b` (y, intervals, ...) open: the rectangle of
    the two intervals' overlap between the two lines free of walls?"""
    for i, j in _links(a[1], b[1]):
        lo, hi = max(a[1][i][0], b[1][j][0]), min(a[1][i][1], b[1][j][1])
        if shapely.box(lo, a[0], hi, b[0]).difference(poly).area > 1e-9:
            return False
    return True


def _need(length_m: float, rho_m: float) -> int:
    return max(1, math.ceil(length_m / (2 * rho_m) - 1e-9))


def _sweep_configs(poly: Polygon, reach_m: float, gap_m: float) -> list[list[XY]] | None:
    """The drones' positions, one list per team move (all drones in each), for the line
    sweeping `poly` up the y axis; None if some station cannot be held."""
    rho = math.sqrt(reach_m**2 - MIN_STEP_M**2 / 4)
    flyable = poly.buffer(-gap_m)
    if flyable.is_empty:
        return None

    def step(y: float) -> float:
        worst = min((reach_m**2 - ((b - a) / (2 * _need(b - a, rho))) ** 2 for a, b in _intervals(poly, y)), default=0)
        return min(MAX_STEP_M, 2 * math.sqrt(max(worst, MIN_STEP_M**2 / 4)))

    found = []
    for y, middle in _stations(poly, gap_m + WALL_GAP_M, step):
        free, fly = _intervals(poly, y), _intervals(flyable, y)
        holds = [[f for f in fly if a <= f[0] and f[1] <= b] for a, b in free]
        if all(holds):
            found.append(((y, free, holds), middle))
    # A station in a narrow gap sits next to a wall the line is about to meet, where its posts
    # spread as if the wall were not there: it is kept only where the line cannot step over it
    # (a door in a wall), not where it only parts staggered ends.
    stations = [found[0][0]] if found else []
    for k in range(1, len(found)):
        st, middle = found[k]
        if not (middle and k + 1 < len(found) and _open_between(poly, stations[-1], found[k + 1][0])):
            stations.append(st)
    if not stations:
        return None
    counts = _counts(stations, rho, 2 * gap_m)
    if counts is None:
        return None
    return _moves(stations, counts)


def _links(a: Sequence[Interval], b: Sequence[Interval]) -> list[tuple[int, int]]:
    return [(i, j) for i, (a0, a1) in enumerate(a) for j, (b0, b1) in enumerate(b) if min(a1, b1) - max(a0, b0) > 1e-9]


def _counts(stations, rho: float, apart_m: float) -> dict[tuple[int, int], int] | None:
    """Drones per interval (station k, interval j): a least-cost flow with at least
    ceil(L / 2 rho) drones in each interval and no more than fit `apart_m` apart on its
    flyable part (a door takes one), drones carried from interval to linked interval, parking
    free only where an interval ends, a drone starting anywhere costing the most."""
    g = nx.DiGraph()
    new_cost, park_cost = 1000, 1
    for k, (_, free, holds) in enumerate(stations):
        later = _links(free, stations[k + 1][1]) if k + 1 < len(stations) else []
        for j, (a, b) in enumerate(free):
            need = _need(b - a, rho)
            g.add_node(("in", k, j), demand=need)
            g.add_node(("out", k, j), demand=-need)
            room = 1 + math.floor(sum(f1 - f0 for f0, f1 in holds[j]) / apart_m)
            g.add_edge(("in", k, j), ("out", k, j), weight=0, capacity=max(0, room - need))
            g.add_edge("s", ("in", k, j), weight=new_cost)
            ends = not any(i == j for i, _ in later)
            g.add_edge(("out", k, j), "t", weight=0 if ends else park_cost)
        for i, j in later:
            g.add_edge(("out", k, i), ("in", k + 1, j), weight=0)
    g.add_edge("t", "s", weight=0)
    g.add_node("s", demand=0)
    g.add_node("t", demand=0)
    try:
        flow = nx.min_cost_flow(g)
    except nx.NetworkXUnfeasible:
        return None
    return {
        (k, j): flow[("in", k, j)][("out", k, j)] + _need(b - a, rho)
        for k, (_, free, _) in enumerate(stations)
        for j, (a, b) in enumerate(free)
    }


def _posts(interval: Interval, holds: Sequence[Interval], n: int) -> list[float]:
    """`n` posts spread evenly over `interval`, each moved to the nearest flyable point."""
    a, b = interval
    out = []
    for i in range(n):
        x = a + (b - a) * (i + 0.5) / n
        out.append(min((min(max(x, f0), f1) for f0, f1 in holds), key=lambda p: abs(p - x)))
    return out


def _moves(stations, counts: dict[tuple[int, int], int]) -> list[list[XY]]:
    """Team moves station to station; drones follow their intervals in order. Where intervals
    join a drone goes ahead first, elsewhere sideways on the old station first (a split) where
    its new post is flyable there; spare drones park; a drone wanted where none comes waits at
    its post from the start."""
    y0, free0, holds0 = stations[0]
    where: list[tuple[int, int] | None] = []  # the (station, interval) each drone holds; None: parked
    pos: list[XY] = []
    for j, iv in enumerate(free0):
        for x in _posts(iv, holds0[j], counts[(0, j)]):
            where.append((0, j))
            pos.append((x, y0))
    configs = [list(pos)]
    for k in range(1, len(stations)):
        y, free, holds = stations[k]
        old_holds = stations[k - 1][2]
        side, ahead = list(pos), list(pos)  # sideways on the old station, then on the new one
        final = list(pos)
        for parents, children in _groups(_links(stations[k - 1][1], free)):
            drones = sorted(
                (d for d, w in enumerate(where) if w is not None and w[0] == k - 1 and w[1] in parents),
                key=lambda d: pos[d][0],
            )
            posts = [(x, j) for j in children for x in _posts(free[j], holds[j], counts[(k, j)])]
            pairs = [(drones[i], t) for i, t in _in_order([pos[d][0] for d in drones], [x for x, _ in posts])]
            for d, t in pairs:
                x, j = posts[t]
                where[d], final[d] = (k, j), (x, y)
                # a join goes ahead first (each old interval keeps its own line till the walls
                # between them end), anything else sideways first, where it can
                ahead_first = len(parents) > 1 or not any(_within(x, old_holds[i]) for i in parents)
                if ahead_first and _within(pos[d][0], holds[j]):
                    ahead[d] = (pos[d][0], y)
                else:
                    side[d], ahead[d] = (x, pos[d][1]), (x, y)
            for d in set(drones) - {d for d, _ in pairs}:
                where[d] = None
            for t in set(range(len(posts))) - {t for _, t in pairs}:
                x, j = posts[t]
                where.append((k, j))
                for c in (pos, side, ahead, final, *configs):
                    c.append((x, y))
        for step in (side, ahead, final):
            if step != configs[-1]:
                configs.append(list(step))
        pos = final
    return configs


def _within(x: float, holds: Sequence[Interval]) -> bool:
    return any(f0 - 1e-9 <= x <= f1 + 1e-9 for f0, f1 in holds)


def _groups(links: Sequence[tuple[int, int]]) -> list[tuple[list[int], list[int]]]:
    """The linked intervals of two stations in connected groups: (old ones, new ones)."""
    g = nx.Graph()
    g.add_edges_from((("a", i), ("b", j)) for i, j in links)
    out = []
    for comp in nx.connected_components(g):
        out.append((sorted(i for s, i in comp if s == "a"), sorted(j for s, j in comp if s == "b")))
    return sorted(out)


def _in_order(xs: Sequence[float], posts: Sequence[float]) -> list[tuple[int, int]]:
    """An order-keeping matching of drones at `xs` to `posts` (both sorted), as many pairs as
    the shorter list, least total sideways distance: (drone index, post index) pairs."""
    n, m = len(xs), len(posts)
    pairs = min(n, m)
    inf = math.inf
    # best[i][j][p]: least cost over the first i drones and j posts with p pairs made
    best = [[[inf] * (pairs + 1) for _ in range(m + 1)] for _ in range(n + 1)]
    for i in range(n + 1):
        for j in range(m + 1):
            best[i][j][0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            for p in range(1, min(i, j, pairs) + 1):
                best[i][j][p] = min(
                    best[i - 1][j][p], best[i][j - 1][p], best[i - 1][j - 1][p - 1] + abs(xs[i - 1] - posts[j - 1])
                )
    out = []
    i, j, p = n, m, pairs
    while p > 0:
        if best[i][j][p] == best[i - 1][j][p]:
            i -= 1
        elif best[i][j][p] == best[i][j - 1][p]:
            j -= 1
        else:
            out.append((i - 1, j - 1))
            i, j, p = i - 1, j - 1, p - 1
    return out[::-1]


def synchronised_line(configs: Sequence[Sequence[XY]]) -> tuple[DronePlan, ...]:
    """Team moves -> waypoints: a drone that moves from config t-1 to t leaves only once
    every other drone has reached its position of config t-1."""
    n = len(configs[0])
    ids = drone_ids(n)
    points: list[list[XY]] = [[configs[0][d]] for d in range(n)]
    waits: list[list[list[WaitFor]]] = [[[]] for _ in range(n)]
    for prev, cur in zip(configs, configs[1:]):
        movers = [d for d in range(n) if cur[d] != prev[d]]
        arrived = {d: len(points[d]) - 1 for d in range(n)}
        for d in movers:
            waits[d][-1] += [WaitFor(ids[e], arrived[e]) for e in range(n) if e != d and arrived[e] > 0]
            points[d].append(cur[d])
            waits[d].append([])
    return tuple(
        DronePlan(ids[d], tuple(Waypoint(x, y, tuple(w)) for (x, y), w in zip(points[d], waits[d]))) for d in range(n)
    )
