"""The line sweep at a sensor range (drones abreast, `line_sweep`): where it reaches the lower
bound nothing else is tried; elsewhere the methods after it must beat it (a method that needs
fewer drones wins) on a share of the time left."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from planner.cooperation.team_method import Outcome, Planned, TeamContext, TeamResult
from planner.errors import PlanningTimeout

if TYPE_CHECKING:
    from planner.cooperation.line_sweep import LineSweep

OTHERS_SHARE = 0.1  # of the time left, for methods that might beat a line sweep


@dataclass(frozen=True, eq=False)
class LinePlanned(Planned):
    line: LineSweep

    def debug_info(self) -> dict[str, Any]:
        return {"line_sweep": {"angle_deg": round(self.line.angle_deg, 3), "team_moves": self.line.moves}}


class LineSweepMethod:
    name = "line sweep"
    per_size = False

    def applies(self, context: TeamContext) -> bool:
        return context.sensor_range_m is not None and context.start is None and len(context.cover) > context.lower

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        from planner.cooperation.line_sweep import line_sweep

        assert context.sensor_range_m is not None
        t0 = context.budget.clock()
        try:
            found = line_sweep(
                context.floor,
                sensor_range_m=context.sensor_range_m,
                position_error_m=context.position_error_m,
                clearance_m=context.clearance_m,
                max_drones=drones,
                check=context.budget.check,
                mapper=context.mapper,
            )
        except PlanningTimeout as exc:
            context.tried(drones, self.name, Outcome.TIMEOUT, t0, str(exc))
            return None
        if found is None:
            context.tried(drones, self.name, Outcome.NO_PLAN, t0, "none verified")
            return None
        detail = f"{found.moves} team moves, sweeping at {found.angle_deg:g} deg"
        context.tried(len(found.drones), self.name, Outcome.PLANNED, t0, detail)
        if len(found.drones) > context.lower:  # the others must beat it, quickly
            context.limit = min(context.limit, len(found.drones) - 1)
            context.budget = context.budget.share(OTHERS_SHARE)
        return LinePlanned(self.name, found.drones, found.length_m, found.makespan_m, found)
