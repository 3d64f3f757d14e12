"""One drone, the best outcome: most of the time, or with a division in hand a share and
only where the composed tour finds it (in a second or two, or it fails in ten)."""

from __future__ import annotations

from planner.cooperation.team_method import Outcome, Planned, TeamContext, TeamResult
from planner.errors import NoPlanError, PlanningTimeout
from planner.plan_file import DronePlan, Waypoint
from planner.single_drone import plan_single_drone

SINGLE_SHARE = 0.75  # of the time limit, for the one-drone attempt
COMPOSED_SHARE = 0.25  # of the time left, for the composed one-drone plan once a division is found


class OneDrone:
    name = "single drone"
    per_size = False

    def applies(self, context: TeamContext) -> bool:
        return context.lower == 1 and len(context.cover) > 1

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        t0 = context.budget.clock()
        try:
            single = plan_single_drone(
                context.floor,
                clearance_m=context.clearance_m,
                start=context.start,
                budget=context.budget.share(SINGLE_SHARE if context.best is None else COMPOSED_SHARE),
                mapper=context.mapper,
                progress=context.progress,
                sensor_range_m=context.sensor_range_m,
                structures=None if context.rooms else context.structures,
                position_error_m=context.position_error_m,
                exact=context.best is None,
                rooms_planned=context.rooms_planned,
            )
        except (NoPlanError, PlanningTimeout) as exc:
            context.failed(1, self.name, exc, t0)
            return None
        context.tried(1, self.name, Outcome.PLANNED, t0)
        wps = tuple(Waypoint(x, y) for x, y in single.waypoints)
        return Planned(self.name, (DronePlan("d1", wps),), single.length_m, single.length_m)
