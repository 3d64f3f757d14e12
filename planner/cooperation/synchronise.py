"""Team moves -> per-drone waypoints with `wait_for`: each move starts only after the previous
move (by another drone) has arrived, so at any time at most one drone flies and every timing
that respects `wait_for` shows the evader the same sequence of views as the search did."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner.composed.structures import FloorStructures
from planner.plan_file import DronePlan, WaitFor, Waypoint

if TYPE_CHECKING:
    from planner.cooperation.team_search import Move, Positions


def drone_ids(n: int) -> tuple[str, ...]:
    return tuple(f"d{k + 1}" for k in range(n))


def synchronised_drones(fs: FloorStructures, starts: Positions, moves: tuple[Move, ...]) -> tuple[DronePlan, ...]:
    ids = drone_ids(len(starts))
    points: list[list[tuple[float, float]]] = [[fs.xy(n)] for n in starts]
    waits: list[list[tuple[WaitFor, ...]]] = [[()] for _ in starts]
    last: tuple[int, int] | None = None  # (drone, waypoint index) of the previous arrival
    for m in moves:
        if last is not None and last[0] != m.drone:
            waits[m.drone][-1] = waits[m.drone][-1] + (WaitFor(ids[last[0]], last[1]),)
        points[m.drone].append(fs.xy(m.to_node))
        waits[m.drone].append(())
        last = (m.drone, len(points[m.drone]) - 1)
    return tuple(
        DronePlan(ids[d], tuple(Waypoint(x, y, w) for (x, y), w in zip(points[d], waits[d])))
        for d in range(len(starts))
    )
