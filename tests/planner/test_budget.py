"""`Budget`: a time limit on an injected clock, shared out among attempts."""

import pytest

from planner.budget import Budget
from planner.errors import PlanningTimeout


def test_a_share_is_a_fraction_of_the_time_left_and_the_deadline_raises_with_the_limit():
    now = [10.0]
    budget = Budget(lambda: now[0], 70.0, 60.0)
    half = budget.share()
    assert (half.deadline_s, half.limit_s) == (40.0, 60.0) and budget.share(0.25).deadline_s == 25.0
    now[0] = 40.0
    assert half.expired and not budget.expired and half.left_s() == 0.0 and budget.left_s() == 30.0
    with pytest.raises(PlanningTimeout, match=r"time limit \(60 s\) reached"):
        half.check()
    budget.check()
