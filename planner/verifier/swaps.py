"""Reliefs checked make-before-break: the relieved drone leaves only after its relief arrived.

A plan's `reliefs` say who takes over from whom and where (`planner.plan_file.Relief`). A swap
holds when
- the relief's `relief_waypoint` is the relieved drone's post (its `waypoint`: the same point);
- the post waits for the relief's arrival at its stand-off (`approach_waypoint`), so no timing
  can break it, and under every timing checked the relief is there no later than the relieved
  drone leaves (make-before-break);
- the relieved drone flies on from the post only to its last waypoint, where it lands, and the
  relief's stand-off waits for that (out of the way before the relief moves onto the post).
Whether the drones keep their separation meanwhile is `separation`'s (over the whole tracks),
and whether the hand-over keeps the information state is the sweep's. A flown swap
(`flown_swap`, from a run's journal) holds when the relief reached its stand-off before the
relieved drone left its post.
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
    waits: bool  # the relieved drone's post waits for the relief's arrival at its stand-off
    same_point: bool
    clears: bool = True  # the relieved drone lands just after its post, and the relief waits for that

    @property
    def held(self) -> bool:
        return self.waits and self.same_point and self.clears and self.least_gap_s >= 0.0

    def problem(self) -> str:
        """Why the swap does not hold (for a report line)."""
        at = f"swap {self.relieved} -> {self.relief} at ({self.point[0]:.2f}, {self.point[1]:.2f})"
        if not self.same_point:
            return f"{at}: the relief's waypoint is not the relieved drone's post"
        if not self.clears:
            return (
                f"{at}: {self.relief} may move onto the post before {self.relieved} reached its landing point "
                "(its stand-off does not wait for it, or the post is not the waypoint before that point)"
            )
        if math.isinf(self.least_gap_s):
            return f"{at}: {self.relieved} left and {self.relief} never arrived"
        why = f"{self.relieved} may leave {-self.least_gap_s:.2f} s before {self.relief} arrives"
        return f"{at}: {why}" + ("" if self.waits else f" (its post does not wait for {self.relief})")


def flown_swap(
    relief: str, relieved: str, point: tuple[float, float], arrived_s: float | None, left_s: float
) -> SwapCheck:
    """A swap as flown (planned, or live on a low battery): `relief` reached its stand-off at
    `arrived_s` (None: never), `relieved` left its post at `left_s`."""
    gap_s = left_s - (math.inf if arrived_s is None else arrived_s)
    return SwapCheck(relief, relieved, point, gap_s, gap_s, gap_s >= 0, True)


def check_swaps(plan: Plan, times: Sequence[Times]) -> tuple[SwapCheck, ...]:
    """Every relief of `plan` under the timings whose event `times` are given (the nominal one first)."""
    return tuple(_check(plan, r, times) for r in plan.reliefs)


def _check(plan: Plan, r: Relief, times: Sequence[Times]) -> SwapCheck:
    relieved = plan.drone(r.relieved)
    old = relieved.waypoints[r.waypoint]
    new = plan.drone(r.relief).waypoints[r.relief_waypoint]
    gaps = [leave[(r.relieved, r.waypoint)] - arrive[(r.relief, r.approach_waypoint)] for arrive, leave in times]
    waits = any(c.drone == r.relief and c.waypoint >= r.approach_waypoint for c in old.wait_for)
    last = len(relieved.waypoints) - 1
    stand_off = plan.drone(r.relief).waypoints[r.approach_waypoint]
    out = r.waypoint == last or (  # a hand-over at the post itself (a plan without stand-offs)
        r.waypoint == last - 1 and any(c.drone == r.relieved and c.waypoint >= last for c in stand_off.wait_for)
    )
    return SwapCheck(
        relief=r.relief,
        relieved=r.relieved,
        point=(old.x, old.y),
        nominal_gap_s=gaps[0],
        least_gap_s=min(gaps),
        waits=waits,
        same_point=math.dist((old.x, old.y), (new.x, new.y)) <= SAME_POINT_M,
        clears=out and r.approach_waypoint <= r.relief_waypoint,
    )
