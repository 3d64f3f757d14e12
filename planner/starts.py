"""Where a team starts: each drone's waypoint 0 at least `min_gap_m` (2 x clearance + 0.5 m by
default) from every other drone's, in the flyable space, so that real copters do not take off
from one spot. The plan's semantics put every drone at its waypoint 0 at t = 0.

    plan = separate_starts(plan, flyable, starts=[(1, 1)], min_gap_m=1.1, judge=verifier)

`starts` are the launch points asked for (`--start`, once, or once per drone): drone i starts
at `starts[i]`; the drones without one are placed near the first launch point (or, with none
given, near their own waypoint 0 when it is too close to a teammate's), on rings around it,
each in line of sight of it through flyable space. Then each drone whose launch point is not
its waypoint 0:
- flies from it to its old waypoint 0 (a flyable route), if that point is clear of the other
  drones' old waypoints 0. The old plan starts only once every such drone got there: each old
  waypoint 0 waits for all of them. Sound: when the old plan starts, every drone is where it
  started before and nothing is less contaminated than the old plan assumed;
- otherwise (team sweeps put the whole team on one point) starts at its launch point instead
  of its old waypoint 0 and flies on from there. That changes what it sees, so the verifier
  decides: `judge(plan, full)` says whether the plan clears and how close the drones come over
  the nominal timing (`full`: under every timing the verifier tries; asked only of the plan
  about to be returned, as each timing costs as much as the nominal one). Further launch points
  are tried until one clears with the drones never closer than `min_gap_m`, else the clearing
  one where they come closest the least.
`NoPlanError` when no launch points near enough keep the plan clearing.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import replace

import shapely
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint

from planner.errors import FloorPlanError, NoPlanError
from planner.floors.transit import transit_route
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint
from planner.points import Point

EXTRA_GAP_M = 0.5  # between two drones' disks at their starts
SAME_M = 1e-6
RINGS = 6  # rings of candidate launch points around a point, `min_gap_m` apart
PER_RING = 12
TRIES = 8  # launch points tried per drone that must start elsewhere than its old waypoint 0
MAX_EXACT = 6  # launch points assigned by trying every permutation up to this many drones


def min_gap(clearance_m: float) -> float:
    """Centre to centre, the least distance between two drones' starts."""
    return 2 * clearance_m + EXTRA_GAP_M


def separate_starts(
    plan: Plan,
    flyable,
    *,
    starts: Sequence[Point] = (),
    min_gap_m: float,
    judge: Callable[[Plan, bool], tuple[bool, float | None]],
) -> Plan:
    """`plan` with every drone starting at least `min_gap_m` from every other (see the module)."""
    n = len(plan.drones)
    if len(starts) > n:
        raise FloorPlanError(f"{len(starts)} starts given for {n} drone(s): give --start once, or once per drone")
    for i, p in enumerate(starts):
        if not flyable.covers(ShapelyPoint(p)):
            raise FloorPlanError(f"start ({p[0]:.2f}, {p[1]:.2f}) is not flyable: outside the floor or too near a wall")
        for q in starts[:i]:
            if math.dist(p, q) < min_gap_m - SAME_M:
                raise FloorPlanError(
                    f"starts ({q[0]:.2f}, {q[1]:.2f}) and ({p[0]:.2f}, {p[1]:.2f}) are "
                    f"{math.dist(p, q):.2f} m apart: drones need {min_gap_m:.2f} m"
                )
    olds = [(d.waypoints[0].x, d.waypoints[0].y) for d in plan.drones]
    if not starts and _apart(olds, min_gap_m):
        return plan  # already apart, and nobody asked to start elsewhere
    shared = [any(math.dist(olds[i], olds[j]) < min_gap_m - SAME_M for j in range(n) if j != i) for i in range(n)]
    onward = [
        (d.waypoints[1].x, d.waypoints[1].y) if shared[i] and len(d.waypoints) > 1 else None
        for i, d in enumerate(plan.drones)
    ]
    anchors = [starts[0] if starts else olds[i] for i in range(n)]
    if len(starts) == 1:
        launches = _launch_site(starts[0], olds, flyable, min_gap_m)
    else:
        launches = list(starts)
        for i in range(len(starts), n):
            keep = not starts and all(math.dist(olds[i], q) >= min_gap_m - SAME_M for q in launches)
            near = [olds[i]] if keep else _near(anchors[i], launches, flyable, min_gap_m, onward[i])[:1]
            if not near:
                raise NoPlanError(
                    f"no flyable start {min_gap_m:.2f} m from the others near "
                    f"({anchors[i][0]:.2f}, {anchors[i][1]:.2f}) for {plan.drones[i].id}"
                )
            launches.append(near[0])
    fixed = len(starts) if len(starts) > 1 else 0  # given once per drone: not moved
    moved = [i for i in range(n) if shared[i] and math.dist(launches[i], olds[i]) > SAME_M]
    candidate = _with_launches(plan, launches, shared, flyable)
    if not moved:
        return candidate
    tried = {i: [launches[i]] for i in moved}
    best: tuple[float, Plan] | None = None
    for _ in range(TRIES):
        cleared, apart_m = judge(candidate, False)
        if cleared and (apart_m is None or apart_m >= min_gap_m):
            if judge(candidate, True)[0]:
                return candidate
        elif cleared and (best is None or (apart_m or 0.0) > best[0]):
            best = (apart_m or 0.0, candidate)
        changed = False
        for i in (i for i in moved if i >= fixed):  # each drone that starts elsewhere: another launch point
            others = [q for k, q in enumerate(launches) if k != i]
            fresh = [c for c in _near(anchors[i], others, flyable, min_gap_m, onward[i]) if c not in tried[i]]
            if fresh:
                launches[i], changed = fresh[0], True
                tried[i].append(fresh[0])
        if not changed:
            break
        candidate = _with_launches(plan, launches, shared, flyable)
    if best is not None and judge(best[1], True)[0]:
        return best[1]  # clearing, though the drones pass closer than at their starts
    names = ", ".join(plan.drones[i].id for i in moved)
    hint = f"start {names} nearer the others" if any(i < fixed for i in moved) else "give each drone a --start"
    raise NoPlanError(
        f"the plan has {names} start where a teammate does, and no start near it at least {min_gap_m:.2f} m "
        f"apart keeps the plan clearing: {hint}"
    )


def spots_near(anchor: Point, taken: Sequence[Point], flyable, gap: float) -> list[Point]:
    """Where drones may wait on the ground side by side: `anchor` and the flyable points on
    rings round it in its line of sight, nearest first, each `gap` from every `taken` point
    and from every spot before it."""
    out: list[Point] = []
    for p in [anchor, *_near(anchor, taken, flyable, gap, None)]:
        if all(math.dist(p, q) >= gap - SAME_M for q in (*taken, *out)):
            out.append(p)
    return out


def _apart(points: Sequence[Point], gap: float) -> bool:
    return all(math.dist(a, b) >= gap - SAME_M for i, a in enumerate(points) for b in points[:i])


def _launch_site(start: Point, olds: Sequence[Point], flyable, gap: float) -> list[Point]:
    """`start` and flyable points around it, `gap` apart, one per drone: each drone given the
    one that makes its flight to its old waypoint 0 short (the longest first, then the total)."""
    pts = [start]
    for p in _near(start, pts, flyable, gap, None):
        if len(pts) == len(olds):
            break
        if all(math.dist(p, q) >= gap for q in pts):
            pts.append(p)
    if len(pts) < len(olds):
        raise NoPlanError(f"no room for {len(olds)} drones {gap:.2f} m apart near ({start[0]:.2f}, {start[1]:.2f})")
    if len(olds) <= MAX_EXACT:
        order = min(
            itertools.permutations(range(len(pts))),
            key=lambda perm: _cost([math.dist(olds[i], pts[k]) for i, k in enumerate(perm)]),
        )
    else:  # greedy: the drones in turn, each the nearest launch point left
        left, order_list = list(range(len(pts))), []
        for o in olds:
            k = min(left, key=lambda k: math.dist(o, pts[k]))
            left.remove(k)
            order_list.append(k)
        order = tuple(order_list)
    return [pts[k] for k in order]


def _cost(legs: Sequence[float]) -> tuple[float, float]:
    return (max(legs), sum(legs))


def _near(anchor: Point, taken: Sequence[Point], flyable, gap: float, onward: Point | None) -> list[Point]:
    """Flyable points on rings around `anchor`, nearest first, `gap` from every taken point
    and in line of sight of `anchor` (and of `onward`, if given) through flyable space."""
    out = []
    for ring in range(1, RINGS + 1):
        r = ring * gap
        for k in range(PER_RING * ring):
            a = 2 * math.pi * k / (PER_RING * ring)
            p = (anchor[0] + r * math.cos(a), anchor[1] + r * math.sin(a))
            if all(math.dist(p, q) >= gap for q in taken):
                out.append(p)
    if not out:
        return []
    ok = shapely.covers(flyable, [LineString([anchor, p]) for p in out])
    if onward is not None:
        ok &= shapely.covers(flyable, [LineString([p, onward]) for p in out])
    return [p for p, good in zip(out, ok) if good]


def _with_launches(plan: Plan, launches: Sequence[Point], shared: Sequence[bool], flyable) -> Plan:
    """Each drone from its launch point: its old waypoint 0 flown to, or (`shared`) replaced."""
    gathered: dict[str, int] = {}  # drone -> index of its old waypoint 0 in the new plan
    prefix: dict[str, tuple[Waypoint, ...]] = {}
    offset: dict[str, int] = {}
    for d, p, share in zip(plan.drones, launches, shared):
        w0 = d.waypoints[0]
        if math.dist(p, (w0.x, w0.y)) <= SAME_M:
            offset[d.id] = 0
        elif share:
            offset[d.id] = 0
            prefix[d.id] = ()
        else:
            route = transit_route(flyable, p, (w0.x, w0.y))
            prefix[d.id] = (Waypoint(*p), *(Waypoint(x, y) for x, y in route))
            offset[d.id] = gathered[d.id] = len(prefix[d.id])
    drones = []
    for d, p in zip(plan.drones, launches):
        k0 = offset[d.id]
        waits = tuple(WaitFor(e, k) for e, k in gathered.items() if e != d.id)
        wps = [
            replace(w, wait_for=tuple(WaitFor(c.drone, c.waypoint + offset[c.drone]) for c in w.wait_for))
            for w in d.waypoints
        ]
        if d.id in prefix and k0 == 0:  # starts at its launch point instead of its old waypoint 0
            wps[0] = replace(wps[0], x=p[0], y=p[1])
        # the old plan starts when every drone flying to its old waypoint 0 is there
        wps[0] = replace(wps[0], wait_for=wps[0].wait_for + waits)
        drones.append(DronePlan(d.id, (*(prefix[d.id] if k0 else ()), *wps)))
    # nominal figures: the way to the old starts comes first, at plan speed
    lead_m = max(_length(d.waypoints[: offset[d.id] + 1]) for d in drones)
    stats = dict(plan.stats)
    if "path_length_m" in stats:
        stats["path_length_m"] = round(sum(d.path_length_m for d in drones), 3)
    if "makespan_s" in stats:
        stats["makespan_s"] = round(stats["makespan_s"] + lead_m / plan.speed_m_s, 3)
    return replace(plan, drones=tuple(drones), stats=stats)


def _length(wps: Sequence[Waypoint]) -> float:
    return sum(math.dist((a.x, a.y), (b.x, b.y)) for a, b in zip(wps, wps[1:]))
