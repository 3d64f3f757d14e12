"""The surveillance graph G_s: information states (position in G_v, contaminated shadow
components there) linked by moves along G_v, searched with Dijkstra for the shortest path (in
metres) to a state with nothing contaminated. Moves that recontaminate are kept: some floors
can be cleared by one drone only by clearing an area twice.

A search from every critical point expands each of them at cost 0, so it computes the label
map of every G_v edge: `prefetch_relations` computes them all at once on worker processes.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import networkx as nx
from shapely.geometry import Polygon

from planner.budget import Budget
from planner.errors import NoPlanError, PlanningTimeout
from planner.search.moves import Apart, Relation, apply, move_relation, transpose
from planner.search.shadows import Shadow, shadow_at
from planner.search.space import Space
from planner.verifier.raster import auto_cell_m

MAX_STATES = 2_000_000
PREFETCH_CHUNK = 4  # G_v edges per task when the label maps are computed ahead
RECONTAMINATION_M2 = 1e-4
# Shadow components that a segment in the free space this many cells of the verifier's default
# raster long joins count as one (see `separation_m`).
SEPARATION_CELLS = 2.0


def separation_m(free: Polygon) -> float:
    """How wide a seen strip must be to keep a shadow clear beside a contaminated one on the
    free space `free` (`planner.search.shadows.Apart`): SEPARATION_CELLS cells of the raster the
    verifier checks it on by default. The worst case holds a thinner strip (it may narrow to
    nothing just as the contaminated side vanishes), but only for a drone exactly on its
    route; a raster of cells linked to their 8 neighbours lets the contamination across a
    strip narrower than sqrt(2) cells, and the verifier's steps move a drone up to a cell."""
    return SEPARATION_CELLS * auto_cell_m(free)


@dataclass
class SurveillanceGraph:
    """G_s built lazily over G_v: shadows per node and label maps per edge, cached; with
    `apart` a map also links the components it joins across a thin seen strip."""

    space: Space
    gv: nx.Graph
    shadows: dict[int, Shadow] = field(default_factory=dict)
    relations: dict[tuple[int, int], Relation] = field(default_factory=dict)
    sample_cache: dict = field(default_factory=dict)
    budget: Budget | None = None
    apart: Apart | None = None

    def shadow(self, node: int) -> Shadow:
        if node not in self.shadows:
            if self.budget is not None:
                self.budget.check()
            self.shadows[node] = shadow_at(self.space, [self.gv.nodes[node]["point"].xy])
        return self.shadows[node]

    def relation(self, u: int, v: int) -> Relation:
        """Label map of the move u -> v (the reverse move's map is its transpose)."""
        if (u, v) not in self.relations:
            check = self.budget.check if self.budget else None
            rel = move_relation(
                self.space, self.shadow(u), self.shadow(v), apart=self.apart, cache=self.sample_cache, check=check
            )
            self.relations[(u, v)] = rel
            self.relations[(v, u)] = transpose(rel, len(self.shadow(v).components))
        return self.relations[(u, v)]

    def prefetch_relations(self, mapper: Callable) -> None:
        """The label map of every G_v edge not known yet, in chunks run by `mapper` (a pool's
        map) within the time left; the tasks carry the shadows, so their labels are these."""
        edges = [(u, v) for u, v in self.gv.edges if (u, v) not in self.relations]
        if len(edges) <= 1:
            return
        for node in {n for edge in edges for n in edge}:
            self.shadow(node)  # here, within this budget: the tasks get them made
        left_s = None if self.budget is None else self.budget.left_s()
        limit_s = None if self.budget is None else self.budget.limit_s
        chunks = [edges[k : k + PREFETCH_CHUNK] for k in range(0, len(edges), PREFETCH_CHUNK)]
        jobs = [
            (
                self.space.free,
                self.space.sensor_range_m,
                self.space.position_error_m,
                [(self.shadows[u], self.shadows[v]) for u, v in c],
                left_s,
                limit_s,
                self.apart,
            )
            for c in chunks
        ]
        for chunk, rels in zip(chunks, mapper(_relations_of, jobs)):
            for (u, v), rel in zip(chunk, rels):
                self.relations[(u, v)] = rel
                self.relations[(v, u)] = transpose(rel, len(self.shadows[v].components))

    def contaminated_region(self, node: int, mask: int):
        return self.shadow(node).region(mask)

    def recontaminates(self, u: int, mask: int, v: int, new_mask: int) -> bool:
        """True when the move u -> v makes some area contaminated that was clear before."""
        grown = self.contaminated_region(v, new_mask).difference(self.contaminated_region(u, mask))
        return grown.area > RECONTAMINATION_M2


def _relations_of(job) -> list[Relation]:
    """A prefetch task: the label maps of moves between given shadows, within the seconds
    left on this worker's own clock (module level, so worker processes can run it)."""
    free, sensor_range_m, position_error_m, pairs, left_s, limit_s, apart = job
    space = Space(free, sensor_range_m, position_error_m)
    budget = Budget.on_worker(left_s, limit_s)
    check = None if budget is None else budget.check
    cache: dict = {}
    return [move_relation(space, s0, s1, apart=apart, cache=cache, check=check) for s0, s1 in pairs]


@dataclass(frozen=True)
class SearchResult:
    path: tuple[int, ...]  # G_v nodes visited, start first
    length_m: float
    states_expanded: int
    relations_computed: int


def search(gs: SurveillanceGraph, starts: list[int], *, prune_recontamination: bool = False) -> SearchResult:
    """Dijkstra over G_s from every start (everything contaminated) to a clear state.

    `prune_recontamination` drops the moves that let a cleared area become contaminated again
    (the paper's pruned exploration); a complete search keeps them.
    """
    counter = itertools.count()
    heap: list[tuple] = []
    best: dict[tuple[int, int], float] = {}
    parent: dict[tuple[int, int], tuple[int, int] | None] = {}
    for s in starts:
        state = (s, gs.shadow(s).all_mask)
        best[state] = 0.0
        parent[state] = None
        heapq.heappush(heap, (0.0, next(counter), state))
    settled: dict[int, list[int]] = {}
    expanded = 0
    while heap:
        cost, _, state = heapq.heappop(heap)
        if cost > best.get(state, float("inf")):
            continue
        node, mask = state
        if not settle(settled, node, mask):
            continue
        if mask == 0:
            return SearchResult(_path(parent, state), cost, expanded, len(gs.relations) // 2)
        expanded += 1
        if gs.budget is not None:
            gs.budget.check()
        if len(best) > MAX_STATES:
            raise PlanningTimeout(f"surveillance graph exceeds {MAX_STATES} states")
        for nxt in gs.gv.neighbors(node):
            new_mask = apply(gs.relation(node, nxt), mask)
            if prune_recontamination and gs.recontaminates(node, mask, nxt, new_mask):
                continue
            new_state = (nxt, new_mask)
            new_cost = cost + gs.gv.edges[node, nxt]["weight"]
            if new_cost < best.get(new_state, float("inf")):
                best[new_state] = new_cost
                parent[new_state] = state
                heapq.heappush(heap, (new_cost, next(counter), new_state))
    raise NoPlanError(
        f"no single-drone plan: from every start, every route over the {gs.gv.number_of_nodes()} critical "
        f"points leaves some area contaminated ({expanded} states explored)"
    )


def settle(settled: dict, position, mask: int) -> bool:
    """Record a state popped from a best-first search; False when a state at the same position
    at least as clear (its contaminated set a subset of `mask`) was settled sooner."""
    masks = settled.setdefault(position, [])
    if any(m & ~mask == 0 for m in masks):
        return False
    masks.append(mask)
    return True


def _path(parent, state) -> tuple[int, ...]:
    out = []
    while state is not None:
        out.append(state[0])
        state = parent[state]
    return tuple(reversed(out))
