"""Who takes over after a trouble: the deliberation protocol run live by the team (sans-IO).

One `planner.deliberation.Agent` per live vehicle of the team, all holding their positions
(guards), driven by the coordinator's clock. The first of the team asks for Type I help
(clear the part of the drone in trouble; everything counts as contaminated again); a drone
offers when the team as it stands is enough for the fresh plan (`needed` drones), at the cost
of its transit to the plan slot nearest to it. No offer (the team is too small): "one more
drone" — a spare joins as an idle agent and the team deliberates again; without a spare left
the deliberation fails. Messages are exchanged in memory at once; `poll(now)` returns every
envelope delivered, for the journal.

    t = Takeover(team=("d2",), spares=("s1",), needed=2, costs={"d2": 9.0, "s1": 14.0},
                 trouble=trouble, contaminated=frozenset({"cp0", "cp1"}))
    t.poll(now)  -> [Envelope, ...];  t.result  -> TakeoverResult once decided
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from fleet.manager.events import Trouble
from planner.deliberation import (
    Agent,
    AssistanceRequest,
    Cost,
    DroneNeeded,
    Envelope,
    GiveUpCall,
    HelpFound,
    HelpType,
    Role,
    TeamState,
)
from planner.deliberation.messages import BROADCAST

MAX_DELIVERIES = 10_000


@dataclass(frozen=True)
class TakeoverResult:
    """`team`: every vehicle that flies the new plan (joined spares included); `helper`: the
    one whose offer won; `failure`: why no team can finish (then team is empty)."""

    team: tuple[str, ...]
    joined: tuple[str, ...]
    helper: str | None
    failure: str | None = None


class _Capability:
    def __init__(self, takeover: Takeover, drone: str):
        self.takeover = takeover
        self.drone = drone

    def offer(self, request: AssistanceRequest, role: Role) -> Cost | None:
        t = self.takeover
        if t.needed is None or len(t.members) < t.needed:
            return None
        return Cost(round(t.costs[self.drone], 3))

    def released(self) -> bool:
        return False  # everything is contaminated again: no guard's view is clear

    def give_up(self, call: GiveUpCall) -> None:
        return None  # holding in place is no task to give up: a new plan replaces every task


class Takeover:
    def __init__(
        self,
        *,
        team: Sequence[str],
        spares: Sequence[str],
        needed: int | None,
        costs: Mapping[str, float],
        trouble: Trouble,
        contaminated: frozenset[str],
    ):
        self.needed = needed
        self.costs = dict(costs)
        self.trouble = trouble
        self.state = TeamState(frozenset(), contaminated)
        self.members = list(team)
        self.spares = list(spares)
        self.joined: list[str] = []
        self.result: TakeoverResult | None = None
        self._agents: dict[str, Agent] = {}
        self._started = False

    def _round(self, now: float) -> None:
        """(Re)start the deliberation over the current members."""
        team = tuple(self.members)
        self._agents = {
            d: Agent(d, team, _Capability(self, d), role=Role.IDLE if d in self.joined else Role.GUARD) for d in team
        }
        requester = self._agents[team[0]]
        requester.role = Role.EXPLORER
        requester.request_help(HelpType.CLEAR_PART, (), self.state, now)

    def _join_spare(self, now: float) -> bool:
        if not self.spares:
            return False
        spare = self.spares.pop(0)
        self.members.append(spare)
        self.joined.append(spare)
        self._round(now)
        return True

    def poll(self, now: float) -> list[Envelope]:
        """Runs the deliberation as far as it goes at `now`; the envelopes delivered."""
        log: list[Envelope] = []
        if self.result is not None:
            return log
        if not self._started:
            self._started = True
            if not self.members and not self._join_spare(now):
                self.result = TakeoverResult((), (), None, "no drone is left and no spare")
                return log
            if self.members and not self.joined:
                self._round(now)
        for _ in range(MAX_DELIVERIES):
            decided = self._decide(now)
            out = self._deliver(now)  # after a decision: its accept and rejects
            log += out
            if decided or not out:
                break  # decided, or waiting for an answer until an agent's deadline
        return log

    def _deliver(self, now: float) -> list[Envelope]:
        out = [env for a in self._agents.values() for env in a.poll(now)]
        for env in out:
            receivers = [d for d in self._agents if d != env.sender] if env.receiver == BROADCAST else [env.receiver]
            for r in receivers:
                if r in self._agents:
                    self._agents[r].handle(env, now)
        return out

    def _decide(self, now: float) -> bool:
        """Reads the requester's decision; True once the result is known."""
        requester = self._agents[self.members[0]]
        decision = requester.next_decision()
        while decision is not None and not isinstance(decision, (HelpFound, DroneNeeded)):
            decision = requester.next_decision()
        if isinstance(decision, HelpFound):
            self.result = TakeoverResult(tuple(self.members), tuple(self.joined), decision.helper)
        elif isinstance(decision, DroneNeeded) and len(self.members) == 1 and self.needed == 1:
            self.result = TakeoverResult(tuple(self.members), tuple(self.joined), self.members[0])  # alone, enough
        elif isinstance(decision, DroneNeeded) and not self._join_spare(now):
            why = (
                f"the floor needs {self.needed} drones, {len(self.members)} can fly"
                if self.needed is not None
                else "no plan for the drones left and the spares"
            )
            self.result = TakeoverResult((), tuple(self.joined), None, f"{why}: {decision.reason}")
        return self.result is not None

    def next_deadline(self) -> float | None:
        times = [t for t in (a.next_deadline() for a in self._agents.values()) if t is not None]
        return min(times, default=None)
