"""The driver's side of one re-planning: plan and verify in a worker thread (real clock, no I/O), then
the team's live deliberation (`Takeover`, on the coordinator's clock), then the new plan's
files in OUTDIR/replan-N/ and the upload of its missions; the result is the coordinator's
`Replanned` or `ReplanFailed` event.

    job = ReplanJob(need, context, pool)
    event = job.step(now, journal_write, show)   # None until decided (call it every loop)
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass, replace
from pathlib import Path

from fleet.manager.events import ReplanFailed, Replanned
from fleet.manager.run_state import ReplanNeed
from fleet.manager.takeover import Takeover
from missions.export import write_missions
from missions.mission_map import MissionMap
from missions.outdir import Outdir
from missions.upload import VehicleResult, load_missions
from planner.budget import Budget
from planner.errors import PlannerError, PlanningTimeout
from planner.plan_file import Plan, write_plan
from planner.replan import TeamReplan, assign, plan_floor, transit_costs
from planner.verifier import verify_plan


@dataclass(frozen=True)
class ReplanContext:
    """What every re-planning of a run shares: the first plan (floor, origin, sensor range),
    the missions' flavour, OUTDIR, and how to upload (`upload(dir, drones) -> results`)."""

    plan: Plan
    mission_map: MissionMap
    outdir: Path
    upload: Callable[[Path, Sequence[str]], list[VehicleResult]]
    time_limit_s: float = 30.0


PLANNING_SHARE = 0.75  # of the re-planning time limit, for the plan; the check and the transit routes get the rest
WATCHDOG_SLACK = 1.1  # a re-plan not decided by the limit + 10 % fails: the drones are holding meanwhile


def _plan_and_cost(context: ReplanContext, positions: Mapping[str, tuple[float, float]]):
    """In the worker thread: the fresh plan (or why there is none) and the transit costs,
    within `context.time_limit_s` in all."""
    mm = context.mission_map
    limit = context.time_limit_s
    budget = Budget(time.perf_counter, time.perf_counter() + limit, limit)
    planned = plan_floor(
        context.plan.environment,
        max_drones=len(positions),
        altitude_m=mm.altitude_m,
        speed_m_s=mm.speed_m_s,
        clearance_m=context.plan.clearance_m,
        time_limit_s=limit * PLANNING_SHARE,
        clock=time.perf_counter,
        sensor_range_m=context.plan.sensor_range_m,
        position_error_m=context.plan.position_error_m,
    )
    if isinstance(planned, str):
        return planned, {}
    if not verify_plan(planned.plan).cleared:  # as for the first plan: never fly an unchecked plan
        return "the fresh plan failed its own verification (a planner bug)", {}
    try:
        return planned, transit_costs(planned, positions, check=budget.check)
    except PlanningTimeout:
        return f"the transit routes took longer than the re-planning time limit ({limit:g} s)", {}
    except PlannerError as exc:
        return f"no transit route: {exc}", {}


class ReplanJob:
    def __init__(self, need: ReplanNeed, context: ReplanContext, pool: Executor):
        self.need = need
        self.context = context
        self.positions = {**need.team, **need.spares}
        self.future: Future = pool.submit(_plan_and_cost, context, self.positions)
        self.started: float | None = None  # the coordinator's time of the first step
        self.takeover: Takeover | None = None
        self.planned: TeamReplan | str | None = None
        self.costs: dict = {}

    def step(
        self, now: float, write: Callable[..., None], show: Callable[[str], None]
    ) -> Replanned | ReplanFailed | None:
        if self.takeover is None:
            self.started = now if self.started is None else self.started
            if not self.future.done():
                waited = now - self.started
                if waited > self.context.time_limit_s * WATCHDOG_SLACK:
                    self.future.cancel()
                    return ReplanFailed(
                        self.need.serial,
                        f"re-planning did not finish within {waited:.0f} s "
                        f"(limit {self.context.time_limit_s:g} s): every vehicle holds",
                    )
                return None
            self.planned, self.costs = self.future.result()
            planned = self.planned
            needed = planned.drones_needed if isinstance(planned, TeamReplan) else None
            write(
                "info",
                now,
                what="replan planning",
                serial=self.need.serial,
                index=self.need.index,
                drones_needed=needed,
                detail=planned
                if isinstance(planned, str)
                else f"{planned.plan.stats.get('method')}, {planned.planning_time_s:.2f} s",
            )
            show(
                f"replan {self.need.index}: "
                + (
                    f"the floor needs {needed} drone(s) ({len(self.need.team)} flying, {len(self.need.spares)} spare)"
                    if needed
                    else f"no plan: {planned}"
                )
            )
            costs = {
                v: min((c for (w, _), (_, c) in self.costs.items() if w == v), default=0.0) for v in self.positions
            }
            self.takeover = Takeover(
                team=sorted(self.need.team),
                spares=sorted(self.need.spares),
                needed=needed,
                costs=costs,
                trouble=self.need.troubles[-1],
                contaminated=planned.areas if isinstance(planned, TeamReplan) else frozenset(),
            )
        for env in self.takeover.poll(now):
            write("deliberation", now, message=env.to_json())
        result = self.takeover.result
        if result is None:
            return None
        if result.failure is not None:
            why = f" (planner: {self.planned})" if isinstance(self.planned, str) else ""
            return ReplanFailed(self.need.serial, result.failure + why)
        return self._fly(result.team, result.helper, result.joined, now, write, show)

    def _fly(self, team: Sequence[str], helper: str | None, joined: Sequence[str], now: float, write, show):
        ctx, index = self.context, self.need.index
        assert isinstance(self.planned, TeamReplan)  # the team decided to fly it: a plan was found
        plan, routes = assign(self.planned, team, self.costs)
        plan = replace(plan, origin=ctx.mission_map.origin, sensor_range_m=ctx.plan.sensor_range_m)
        folder = ctx.outdir / f"replan-{index}"
        folder.mkdir(parents=True, exist_ok=True)
        write_plan(plan, Outdir(folder).plan)
        write_missions(
            plan, folder, origin=ctx.mission_map.origin, firmware=ctx.mission_map.firmware, end=ctx.mission_map.end
        )
        mission_map, _ = load_missions(folder)
        flying = [d.id for d in plan.drones]
        plan_file = f"{folder.name}/plan.json"
        write(
            "info",
            now,
            what="replan",
            serial=self.need.serial,
            index=index,
            plan=plan_file,
            helper=helper,
            joined=list(joined),
            team=flying,
            routes={d: [list(p) for p in r] for d, r in routes.items()},
        )
        show(
            f"replan {index}: {helper} takes over from {self.need.troubles[-1].drone}; "
            f"flying {', '.join(flying)}" + (f" (spare {', '.join(joined)} joins)" if joined else "")
        )
        results = ctx.upload(folder, flying)
        write(
            "info",
            now,
            what="upload",
            plan=plan_file,
            results=[{"drone": r.drone, "ok": r.ok, "detail": r.detail} for r in results],
        )
        failed = [r.drone for r in results if not r.ok]
        if failed:
            return ReplanFailed(self.need.serial, f"upload of plan {index} failed for {', '.join(failed)}")
        waypoints = {d.id: tuple((w.x, w.y) for w in d.waypoints) for d in plan.drones}
        return Replanned(self.need.serial, index, plan_file, mission_map, waypoints, routes)
