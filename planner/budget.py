"""A planning time limit, read from an injected clock, and shares of it for one attempt among many."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from planner.errors import PlanningTimeout


@dataclass(frozen=True)
class Budget:
    """Time limit for a search, read from an injected clock (seconds)."""

    clock: Callable[[], float]
    deadline_s: float
    limit_s: float | None = None  # for the message

    def share(self, fraction: float = 0.5) -> Budget:
        """A budget for `fraction` of the time left (half by default), so later attempts get a turn."""
        return Budget(self.clock, self.clock() + self.left_s() * fraction, self.limit_s)

    def left_s(self) -> float:
        """Seconds to the deadline (0 once it has passed)."""
        return max(self.deadline_s - self.clock(), 0.0)

    @staticmethod
    def on_worker(left_s: float | None, limit_s: float | None) -> Budget | None:
        """A budget of `left_s` seconds (None: no limit) on the clock of the process running a
        task: a worker's clock, on this machine or a Dask worker's, does not compare with ours."""
        return None if left_s is None else Budget(time.perf_counter, time.perf_counter() + left_s, limit_s)

    @property
    def expired(self) -> bool:
        return self.clock() >= self.deadline_s

    def check(self) -> None:
        """Raises PlanningTimeout once the deadline has passed (called in every planning loop)."""
        if self.expired:
            limit = f" ({self.limit_s:g} s)" if self.limit_s is not None else ""
            raise PlanningTimeout(f"planning time limit{limit} reached; allow more with --time-limit S")
