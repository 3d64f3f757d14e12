"""Reliefs checked make-before-break: the relieved drone leaves only after its relief arrived.

A plan's `reliefs` say who takes over from whom and where (`planner.plan_file.Relief`). A swap
holds when the relief's waypoint is the relieved drone's last waypoint (the same point), that
waypoint waits for the relief's arrival there (so no timing can break it), and under every
timing checked the relief arrives no later than the relieved drone leaves. A flown swap
(`flown_swap`, from a run's journal) holds when the relief arrived before the relieved drone left.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from planner.plan_file import Plan, Relief

Event = tuple[str, int]
Times = tuple[dict[Event, float], dict[Event, float]]  # arrivals and departures (`schedule.event_times`)

SAME_POINT_M = 1e-3


@dataclass(frozen=True)
class SwapCheck:
    """One relief: `gap_s` (the relieved drone's departure minus the relief's arrival) under
    the nominal timing and the least over the timings; `held` iff make-before-break always."""

    relief: str
    relieved: str
    point: tuple[float, float]
    nominal_gap_s: float
    least_gap_s: float
    waits: bool  # the relieved drone's last waypoint waits for the relief's arrival
    same_point: bool

    @property
    def held(self) -> bool:
        return self.waits and self.same_point and self.least_gap_s >= 0.0

    def problem(self) -> str:
        """Why the swap does not hold (for a report line)."""
        at = f"swap {self.relieved} -> {self.relief} at ({self.point[0]:.2f}, {self.point[1]:.2f})"
        if not self.same_point:
            return f"{at}: the relief's waypoint is not the relieved drone's last waypoint"
        if math.isinf(self.least_gap_s):
            return f"{at}: {self.relieved} left and {self.relief} never arrived"
        why = f"{self.relieved} may leave {-self.least_gap_s:.2f} s before {self.relief} arrives"
        return f"{at}: {why}" + ("" if self.waits else f" (its last waypoint does not wait for {self.relief})")


def flown_swap(relief: Relief, point: tuple[float, float], arrived_s: float | None, left_s: float) -> SwapCheck:
    """A swap as flown: the relief reached the point at `arrived_s` (None: never), the
    relieved drone left at `left_s`."""
    gap_s = left_s - (math.inf if arrived_s is None else arrived_s)
    return SwapCheck(relief.relief, relief.relieved, point, gap_s, gap_s, gap_s >= 0, True)


def check_swaps(plan: Plan, times: Sequence[Times]) -> tuple[SwapCheck, ...]:
    """Every relief of `plan` under the timings whose event `times` are given (the nominal one first)."""
    return tuple(_check(plan, r, times) for r in plan.reliefs)


def _check(plan: Plan, r: Relief, times: Sequence[Times]) -> SwapCheck:
    old = plan.drone(r.relieved).waypoints[r.waypoint]
    new = plan.drone(r.relief).waypoints[r.relief_waypoint]
    gaps = [leave[(r.relieved, r.waypoint)] - arrive[(r.relief, r.relief_waypoint)] for arrive, leave in times]
    waits = any(c.drone == r.relief and c.waypoint >= r.relief_waypoint for c in old.wait_for)
    return SwapCheck(
        relief=r.relief,
        relieved=r.relieved,
        point=(old.x, old.y),
        nominal_gap_s=gaps[0],
        least_gap_s=min(gaps),
        waits=waits,
        same_point=math.dist((old.x, old.y), (new.x, new.y)) <= SAME_POINT_M,
    )
