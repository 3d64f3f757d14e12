"""Re-planning mid-run keeps its time limit (the drones hold meanwhile): the fresh plan, the
transit routes and, as a last guard, the driver's watchdog."""

from __future__ import annotations

import sys
import time
from concurrent.futures import Future
from pathlib import Path

import pytest

from fleet.manager.events import ReplanFailed, Trouble, TroubleKind
from fleet.manager.replanning import ReplanContext, ReplanJob
from fleet.manager.run_state import ReplanNeed
from planner.budget import Budget
from planner.errors import PlanningTimeout
from planner.replan import plan_floor, transit_costs

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "planner"))
from test_time_limit import SLACK, corridor_office  # noqa: E402


def test_fresh_plan_of_a_big_floor_ends_at_the_limit():
    t0 = time.perf_counter()
    planned = plan_floor(corridor_office(), max_drones=3, altitude_m=2.0, speed_m_s=1.0, time_limit_s=3.0)
    assert time.perf_counter() - t0 <= 3.0 * SLACK
    assert planned == "planning failed: planning time limit (3 s) reached; allow more with --time-limit S"


def test_transit_routes_stop_at_the_limit():
    small = plan_floor(corridor_office(2), max_drones=3, altitude_m=2.0, speed_m_s=1.0, time_limit_s=60.0)
    spent = Budget(time.perf_counter, time.perf_counter(), 1.0)
    with pytest.raises(PlanningTimeout):
        transit_costs(small, {"a": (1.0, 1.0)}, check=spent.check)
    assert transit_costs(small, {"a": (1.0, 1.0)})  # with time: routes


class _Stuck:
    """An executor whose job never ends (a planner that does not keep its limit)."""

    def submit(self, fn, *args):
        return Future()


def test_watchdog_fails_a_replan_that_does_not_end():
    need = ReplanNeed(1, 2, (Trouble("d1", TroubleKind.LOST, 10.0),), {"d2": (1.0, 1.0)}, {})
    context = ReplanContext(plan=None, mission_map=None, outdir=Path("."), upload=None, time_limit_s=30.0)
    job = ReplanJob(need, context, _Stuck())
    assert job.step(100.0, lambda *a, **k: None, print) is None
    assert job.step(100.0 + 32.9, lambda *a, **k: None, print) is None
    failed = job.step(100.0 + 33.1, lambda *a, **k: None, print)
    assert isinstance(failed, ReplanFailed) and failed.serial == 1
    assert failed.reason == "re-planning did not finish within 33 s (limit 30 s): every vehicle holds"
