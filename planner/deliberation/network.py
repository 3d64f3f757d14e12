"""A deterministic in-memory event loop over agents: the simulated team of the offline planner
and of tests. Messages arrive after `latency_s`, in send order; every delivery is logged."""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable

from planner.deliberation.agent import Agent, Decision
from planner.deliberation.messages import BROADCAST, Envelope

MAX_STEPS = 100_000


class Network:
    def __init__(
        self,
        agents: list[Agent],
        *,
        latency_s: float = 0.01,
        now: float = 0.0,
        drop: Callable[[Envelope, str], bool] | None = None,
    ):
        self.agents = {a.id: a for a in agents}
        self.latency_s = latency_s
        self.now = now
        self.drop = drop  # (envelope, receiver) -> True to lose that copy
        self.log: list[dict] = []
        self.decisions: list[tuple[float, str, Decision]] = []
        self._queue: list = []
        self._seq = itertools.count()

    def run(self, *, until: Callable[[], bool] | None = None, max_steps: int = MAX_STEPS) -> None:
        """Deliver messages and fire deadlines until nothing is left (or `until()` holds)."""
        for _ in range(max_steps):
            self._collect()
            if until is not None and until():
                return
            times = [t for t in (a.next_deadline() for a in self.agents.values()) if t is not None]
            if self._queue:
                times.append(self._queue[0][0])
            if not times:
                return
            self.now = max(self.now, min(times))
            while self._queue and self._queue[0][0] <= self.now:
                _, _, receiver, env = heapq.heappop(self._queue)
                self.log.append({**env.to_json(), "delivered_s": round(self.now, 6), "at": receiver})
                self.agents[receiver].handle(env, self.now)
        raise RuntimeError(f"deliberation did not settle in {max_steps} steps")

    def _collect(self) -> None:
        for agent in self.agents.values():
            for env in agent.poll(self.now):
                receivers = [d for d in self.agents if d != env.sender] if env.receiver == BROADCAST else [env.receiver]
                for r in receivers:
                    if r in self.agents and not (self.drop and self.drop(env, r)):
                        heapq.heappush(self._queue, (env.time_s + self.latency_s, next(self._seq), r, env))
            while (d := agent.next_decision()) is not None:
                self.decisions.append((self.now, agent.id, d))
