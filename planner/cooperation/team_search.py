"""Search over team information states: (node of each drone, contaminated components of the
shadow of their joint view). One drone moves at a time along a G_v edge while the others hold
still as guards, so every move's label map is sound (see `team_shadows`) and any timing that
keeps the moves in order gives the same sequence of views. Moves that recontaminate are kept.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass, field

from planner.budget import Budget
from planner.composed.structures import FloorStructures
from planner.cooperation.factored import FactoredMaps
from planner.cooperation.team_shadows import (
    GuardedShadows,
    team_move_labels,
    team_shadow,
)
from planner.errors import NoPlanError, PlannerError
from planner.search.moves import Relation, apply, transpose
from planner.search.shadows import Shadow
from planner.search.surveillance import SurveillanceGraph, settle

Positions = tuple[int, ...]  # G_v node of each drone


class TeamSearchExhausted(NoPlanError):
    """Every reachable team state keeps some area contaminated."""


class StateCapReached(PlannerError):
    """The team search met its state cap before finding a clear state (inconclusive)."""

    exit_code = 3


@dataclass(frozen=True)
class Move:
    drone: int
    from_node: int
    to_node: int


@dataclass(frozen=True)
class TeamSearchResult:
    starts: Positions
    moves: tuple[Move, ...]
    length_m: float
    states_expanded: int
    relations_computed: int


@dataclass
class TeamGraph:
    """Team surveillance graph over G_v, built lazily: shadows per team position, label maps
    per (positions, mover, target)."""

    fs: FloorStructures
    budget: Budget | None = None
    shadows: dict[Positions, Shadow] = field(default_factory=dict)
    relations: dict[tuple[Positions, int, int], Relation] = field(default_factory=dict)
    samples: GuardedShadows | None = None
    labels: dict[tuple[Positions, int, int, int], int] = field(default_factory=dict)
    factored: FactoredMaps | None = None
    strategy: str = "factored"  # or "sampled": label-aware bisection of each team move

    def shadow(self, pos: Positions) -> Shadow:
        if pos not in self.shadows:
            if self.budget is not None:
                self.budget.check()
            self.shadows[pos] = team_shadow(self.fs.space, tuple(self.fs.xy(n) for n in pos))
        return self.shadows[pos]

    def relation(self, pos: Positions, mover: int, target: int) -> Relation:
        key = (pos, mover, target)
        if key not in self.relations:
            after = pos[:mover] + (target,) + pos[mover + 1 :]
            if self.factored is None:
                self.factored = FactoredMaps(self.fs.space, SurveillanceGraph(self.fs.space, self.fs.gv))
            self.factored.single.budget = self.budget
            rel = self.factored.relation(self.shadow(pos), self.shadow(after), mover, pos[mover], target)
            self.relations[key] = rel
            self.relations[(after, mover, pos[mover])] = transpose(rel, len(self.shadow(after).components))
        return self.relations[key]

    def move(self, pos: Positions, mover: int, target: int, mask: int) -> int:
        """Contaminated mask after drone `mover` flies from its node to `target` (label-aware)."""
        if self.strategy == "factored" or (pos, mover, target) in self.relations:
            return apply(self.relation(pos, mover, target), mask)
        key = (pos, mover, target, mask)
        if key not in self.labels:
            after = pos[:mover] + (target,) + pos[mover + 1 :]
            if self.samples is None:
                self.samples = GuardedShadows(self.fs.space)
            check = self.budget.check if self.budget else None
            self.labels[key] = team_move_labels(
                self.fs.space, self.shadow(pos), self.shadow(after), mover, mask, shadows=self.samples, check=check
            )
        return self.labels[key]


def team_search(
    tg: TeamGraph, starts: list[Positions], *, greed_m_per_m2: float = 0.0, max_states: int = 200_000
) -> TeamSearchResult:
    """Best-first search from the `starts` (everything contaminated) to a team state with
    nothing contaminated, ordered by metres flown by all drones plus `greed_m_per_m2` times the
    contaminated area: 0 is Dijkstra (shortest total flight); larger values reach a clear state
    after far fewer label maps, with a possibly longer plan."""

    def priority(cost: float, pos: Positions, mask: int) -> float:
        if not greed_m_per_m2:
            return cost
        comps = tg.shadow(pos).components
        return cost + greed_m_per_m2 * sum(c.area for i, c in enumerate(comps) if mask >> i & 1)

    counter = itertools.count()
    heap: list = []
    best: dict[tuple[Positions, int], float] = {}
    parent: dict[tuple[Positions, int], tuple[tuple[Positions, int], Move] | None] = {}
    for s in starts:
        state = (s, tg.shadow(s).all_mask)
        best[state] = 0.0
        parent[state] = None
        heapq.heappush(heap, (priority(0.0, *state), next(counter), 0.0, state))
    settled: dict[Positions, list[int]] = {}
    expanded = 0
    gv = tg.fs.gv
    while heap:
        _, _, cost, state = heapq.heappop(heap)
        if cost > best.get(state, float("inf")):
            continue
        pos, mask = state
        if not settle(settled, pos, mask):
            continue
        if mask == 0:
            start, moves = _unwind(parent, state)
            return TeamSearchResult(start, moves, cost, expanded, len(tg.relations) // 2)
        expanded += 1
        if tg.budget is not None:
            tg.budget.check()
        if len(best) > max_states:
            raise StateCapReached(f"team search with {len(pos)} drones exceeds {max_states} states")
        for mover, node in enumerate(pos):
            for nxt in gv.neighbors(node):
                new_pos = pos[:mover] + (nxt,) + pos[mover + 1 :]
                new_state = (new_pos, tg.move(pos, mover, nxt, mask))
                new_cost = cost + gv.edges[node, nxt]["weight"]
                if new_cost < best.get(new_state, float("inf")):
                    best[new_state] = new_cost
                    parent[new_state] = (state, Move(mover, node, nxt))
                    heapq.heappush(heap, (priority(new_cost, *new_state), next(counter), new_cost, new_state))
    raise TeamSearchExhausted(
        f"no {len(starts[0])}-drone plan from these starts: every reachable team state keeps some area "
        f"contaminated ({expanded} states explored)"
    )


def _unwind(parent, state) -> tuple[Positions, tuple[Move, ...]]:
    moves = []
    while parent[state] is not None:
        state, move = parent[state]
        moves.append(move)
    return state[0], tuple(reversed(moves))
