"""Timings of a plan: when each drone reaches and leaves each waypoint.

Each drone starts at its waypoint 0 at its `takeoff_s` (0 but for spares) and flies segment k (waypoint k to k + 1) in
`length / (speed_m_s * scale[k])` seconds. It leaves waypoint k at the latest of its own
arrival there and the arrival of every (drone, waypoint) in `waypoints[k].wait_for`.
Waits that can never end (a cycle of waits) are a deadlock. A drone that `lands` leaves its
last waypoint as it would any other, and lands then.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.plan_file import Plan
from planner.verifier.tracks import Track

Event = tuple[str, int]  # (drone id, waypoint index): the drone reaches that waypoint


@dataclass(frozen=True)
class Timing:
    """A timing to check: `seed` None is the nominal one (every segment at plan speed)."""

    name: str
    seed: int | None = None


class Deadlock(Exception):
    """The plan's waits form a cycle; `cycle` lists arrival events, each needing the next."""

    def __init__(self, cycle: tuple[Event, ...]):
        super().__init__(" needs ".join(f"reaching ({d}, {k})" for d, k in (*cycle, cycle[0])))
        self.cycle = cycle


def timings(seeds: tuple[int, ...]) -> tuple[Timing, ...]:
    return (Timing("nominal"), *(Timing(f"seed {s}", s) for s in seeds))


def moving_drones(plan: Plan) -> int:
    """How many drones ever leave their first position."""
    return sum(any((w.x, w.y) != (d.waypoints[0].x, d.waypoints[0].y) for w in d.waypoints) for d in plan.drones)


def find_deadlock(plan: Plan) -> tuple[Event, ...] | None:
    """A cycle of waits, or None when every waypoint is eventually reached."""
    try:
        _arrival_order(plan)
    except Deadlock as exc:
        return exc.cycle
    return None


def plan_tracks(plan: Plan, timing: Timing) -> tuple[Track, ...]:
    """Each drone's track under `timing`; raises Deadlock for cyclic waits.

    Seeded timings scale each segment's speed by a factor drawn uniformly in [0.5, 1.5]
    from `numpy.random.default_rng(seed)`, drone by drone, segment by segment.
    """
    arrive, leave = event_times(plan, timing)
    return tuple(_track(plan, d.id, arrive, leave) for d in plan.drones)


def event_times(plan: Plan, timing: Timing) -> tuple[dict[Event, float], dict[Event, float]]:
    """When each drone reaches and leaves each waypoint under `timing` (a last waypoint is
    left when the drone `lands`, else never: then at its arrival)."""
    rng = None if timing.seed is None else np.random.default_rng(timing.seed)
    duration: dict[Event, float] = {}
    for d in plan.drones:
        w = d.waypoints
        scales = np.ones(len(w) - 1) if rng is None else rng.uniform(0.5, 1.5, len(w) - 1)
        for k in range(len(w) - 1):
            length = math.dist((w[k].x, w[k].y), (w[k + 1].x, w[k + 1].y))
            duration[(d.id, k)] = length / (plan.speed_m_s * scales[k])
    arrive: dict[Event, float] = {}
    leave: dict[Event, float] = {}
    for drone, k in _arrival_order(plan):  # each event after those it depends on
        if k == 0:
            arrive[(drone, 0)] = plan.drone(drone).takeoff_s
            continue
        waits = plan.drone(drone).waypoints[k - 1].wait_for
        leave[(drone, k - 1)] = max([arrive[(drone, k - 1)], *(arrive[(c.drone, c.waypoint)] for c in waits)])
        arrive[(drone, k)] = leave[(drone, k - 1)] + duration[(drone, k - 1)]
    for d in plan.drones:
        last = (d.id, len(d.waypoints) - 1)
        waits = d.waypoints[-1].wait_for if d.lands else ()
        leave[last] = max([arrive[last], *(arrive[(c.drone, c.waypoint)] for c in waits)])
    return arrive, leave


def _track(plan: Plan, drone: str, arrive: dict[Event, float], leave: dict[Event, float]) -> Track:
    d = plan.drone(drone)
    times: list[float] = []
    points: list[tuple[float, float]] = []
    for k, w in enumerate(d.waypoints):
        for t in (arrive[(drone, k)], leave[(drone, k)]):
            if times and t <= times[-1]:
                points[-1] = (w.x, w.y)  # zero-length segment or no wait: one point
            else:
                times.append(t)
                points.append((w.x, w.y))
    landing_s = leave[(drone, len(d.waypoints) - 1)] if d.lands else None
    return Track(drone, tuple(times), tuple(points), d.takeoff_s if d.takeoff_s else None, landing_s)


def _arrival_order(plan: Plan) -> list[Event]:
    """The arrival events in an order where each follows the ones it depends on.

    Reaching waypoint k + 1 depends on reaching waypoint k and on every event waypoint k
    waits for. Raises Deadlock with a cycle when no such order exists.
    """
    deps: dict[Event, list[Event]] = {}
    for d in plan.drones:
        for k in range(len(d.waypoints)):
            deps[(d.id, k)] = (
                [] if k == 0 else [(d.id, k - 1)] + [(c.drone, c.waypoint) for c in d.waypoints[k - 1].wait_for]
            )
    order: list[Event] = []
    state: dict[Event, int] = {}  # 1 on the DFS stack, 2 done
    for root, root_deps in deps.items():
        if state.get(root):
            continue
        stack = [(root, iter(root_deps))]
        state[root] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                state[node] = 2
                order.append(node)
            elif state.get(nxt) == 1:
                path = [n for n, _ in stack]
                raise Deadlock(tuple(path[path.index(nxt) :]))
            elif not state.get(nxt):
                state[nxt] = 1
                stack.append((nxt, iter(deps[nxt])))
    return order
