"""Delegation points: the explorer's pruned exploration (moves that would let a cleared area
become contaminated again are dropped) with the other drones holding still; a state from which
every move recontaminates is a sink, and its position a delegation point p_d, where the explorer
needs help to go on. Each comes with its shortest trajectory from the current state."""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass

from planner.cooperation.team_search import Positions, TeamGraph
from planner.search.surveillance import settle

RECONTAMINATION_M2 = 1e-4


@dataclass(frozen=True)
class Delegation:
    """A state the exploration reached: team positions, contaminated mask, the explorer's route
    to it (G_v nodes, current node first), its length and contaminated area. `clear` when the
    mask is 0; `sink` when every move from it recontaminates."""

    positions: Positions
    mask: int
    route: tuple[int, ...]
    length_m: float
    contaminated_m2: float
    sink: bool

    @property
    def clear(self) -> bool:
        return self.mask == 0


class Contamination:
    """Contaminated regions and areas of team states, cached."""

    def __init__(self, tg: TeamGraph):
        self.tg = tg
        self._regions: dict = {}

    def region(self, pos: Positions, mask: int):
        key = (pos, mask)
        if key not in self._regions:
            self._regions[key] = self.tg.shadow(pos).region(mask)
        return self._regions[key]

    def area(self, pos: Positions, mask: int) -> float:
        comps = self.tg.shadow(pos).components
        return sum(c.area for i, c in enumerate(comps) if mask >> i & 1)

    def recontaminates(self, pos: Positions, mask: int, new_pos: Positions, new_mask: int) -> bool:
        if new_mask == 0:
            return False
        return self.region(new_pos, new_mask).difference(self.region(pos, mask)).area > RECONTAMINATION_M2


def explore(
    tg: TeamGraph,
    cont: Contamination,
    pos: Positions,
    mask: int,
    explorer: int,
    *,
    followers: tuple[int, ...] = (),
    max_states: int = 5_000,
) -> tuple[Delegation, list[Delegation]]:
    """Pruned exploration by drone `explorer` from (pos, mask), the others static except the
    `followers` (idle drones at the explorer's node), which fly each of its moves after it,
    one after the other.

    Returns the best state reached (clear if possible, else least contaminated area, then
    shortest) and the sinks found (nearest first)."""
    gv = tg.fs.gv
    counter = itertools.count()
    start = (pos, mask)
    best_cost = {start: 0.0}
    parent: dict = {start: None}
    heap = [(0.0, next(counter), start)]
    settled: dict[Positions, list[int]] = {}
    reached: list[tuple[float, tuple]] = []
    sinks: list[tuple[float, tuple]] = []
    while heap and len(reached) < max_states:
        cost, _, state = heapq.heappop(heap)
        if cost > best_cost[state]:
            continue
        p, m = state
        if not settle(settled, p, m):
            continue
        reached.append((cost, state))
        if m == 0:
            break
        if tg.budget is not None:
            tg.budget.check()
        node = p[explorer]
        moved = False
        for nxt in gv.neighbors(node):
            np_, nm = p, m
            for k in (explorer, *followers):
                nm = tg.move(np_, k, nxt, nm)
                np_ = np_[:k] + (nxt,) + np_[k + 1 :]
            if cont.recontaminates(p, m, np_, nm):
                continue
            moved = True
            new = (np_, nm)
            c = cost + gv.edges[node, nxt]["weight"]
            if c < best_cost.get(new, float("inf")):
                best_cost[new] = c
                parent[new] = state
                heapq.heappush(heap, (c, next(counter), new))
        if not moved:
            sinks.append((cost, state))

    def delegation(cost: float, state, sink: bool) -> Delegation:
        route = []
        s = state
        while s is not None:
            route.append(s[0][explorer])
            s = parent[s]
        return Delegation(state[0], state[1], tuple(reversed(route)), cost, cont.area(*state), sink)

    sink_states = {s for _, s in sinks}
    best = min(reached, key=lambda cs: (cont.area(*cs[1]), cs[0]))
    return delegation(best[0], best[1], best[1] in sink_states), [
        delegation(c, s, True) for c, s in sorted(sinks, key=lambda cs: cs[0])
    ]
