"""A part's one-drone plan that ran out of time is no verdict on the part."""

import time

from planner.budget import Budget
from planner.composed.structures import floor_structures
from planner.cooperation import division
from planner.errors import PlanningTimeout
from planner.floors import catalogue


def test_a_part_plan_out_of_time_is_tried_again(monkeypatch):
    """The first plan of a part runs out of its share: no route that time, but a later try
    (another guard set with the same part, issue 22: suites-41 at M = 0.3) plans it."""
    fs = floor_structures(catalogue.zigzag(), 0.3)
    part = fs.space.free
    assert all(part.difference(v).area > division.MIN_PART_M2 for v in fs.views.values())  # no one stop
    real, calls = division.plan_single_drone, []

    def first_out_of_time(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise PlanningTimeout("share spent")
        return real(*args, **kwargs)

    monkeypatch.setattr(division, "plan_single_drone", first_out_of_time)
    cache: dict = {}
    budget = Budget(time.perf_counter, time.perf_counter() + 60.0)
    assert division._clear(fs, part, 0.3, budget, cache) is None
    found = division._clear(fs, part, 0.3, budget, cache)
    assert found is not None and len(found.route) > 1
    assert division._clear(fs, part, 0.3, budget, cache) is found  # a found route is kept
