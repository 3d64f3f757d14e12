"""The team sweep: an explorer helped at delegation points by teammates that hold them, drones
moving one at a time, on team move maps (`factored` or `sampled`; with `convoy` idle drones
follow the explorer). On a larger G_v it moves on a thinned G_v (`sparse_moves`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from planner.composed.structures import FloorStructures, sparse_moves
from planner.cooperation.synchronise import synchronised_drones
from planner.cooperation.team_method import Outcome, Planned, TeamContext, TeamResult
from planner.errors import PlanningTimeout

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from planner.cooperation.sweep import SweepResult

SPARSE_MOVES_NODES = 24  # G_v nodes above which the sweep moves on a thinned G_v


@dataclass(frozen=True, eq=False)
class SweepPlanned(Planned):
    sweep: SweepResult

    def cut_views(self, fs: FloorStructures) -> tuple[Polygon, ...]:
        """The views at the delegation points where the sweep asked for help and got it."""
        return tuple(fs.views[h.request.node] for h in self.sweep.help if h.chosen is not None)

    def debug_info(self) -> dict[str, Any]:
        swept = self.sweep
        return {
            "team_sweep": {
                "start": swept.starts[0],
                "moves": [[m.drone, m.from_node, m.to_node] for m in swept.moves],
                "delegation_points": [
                    {
                        "node": d.route[-1],
                        "route": list(d.route),
                        "length_m": round(d.length_m, 3),
                        "contaminated_m2": round(d.contaminated_m2, 3),
                        "sink": d.sink,
                        "clear": d.clear,
                    }
                    for d in swept.delegations
                ],
                "help": [
                    {
                        "round": h.request.round,
                        "at": h.request.node,
                        "helper": None if h.chosen is None else h.chosen.drone,
                        "offers": [
                            {
                                "drone": o.drone,
                                "role": o.role.value,
                                "distance_m": round(o.distance_m, 3),
                                "recontaminated_m2": round(o.recontaminated_m2, 4),
                            }
                            for o in h.offers
                        ],
                        "cut": {"kind": h.cut.kind.value, "parts": [sorted(p) for p in h.cut.parts]},
                    }
                    for h in swept.help
                ],
            }
        }


class TeamSweep:
    per_size = True

    def __init__(self, strategy: str, *, convoy: bool = False):
        self.strategy, self.convoy = strategy, convoy
        self.name = f"team sweep ({strategy}{', convoy' if convoy else ''})"

    def applies(self, context: TeamContext) -> bool:
        return True

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        from planner.cooperation.sweep import SweepFailed, sweep
        from planner.cooperation.team_search import TeamGraph

        fs = context.structures
        key = ("sweep moves", self.strategy)  # one graph per strategy, its maps kept over team sizes
        if key not in context.memo:
            moves_fs = sparse_moves(fs) if fs.gv.number_of_nodes() > SPARSE_MOVES_NODES else fs
            context.memo[key] = TeamGraph(moves_fs, strategy=self.strategy)
        tg = context.memo[key]
        start = 0 if context.start is not None else widest_view(fs)
        t0 = context.budget.clock()
        tg.budget = context.budget.share()
        try:
            swept = sweep(tg, drones, start, deliberate=context.deliberation(drones), convoy=self.convoy)
        except (SweepFailed, PlanningTimeout) as exc:
            context.failed(drones, self.name, exc, t0)
            return None
        context.tried(drones, self.name, Outcome.PLANNED, t0, f"{len(swept.help)} help requests")
        plans = synchronised_drones(tg.fs, swept.starts, swept.moves)
        return SweepPlanned("team sweep", plans, swept.length_m, swept.length_m, swept)


def widest_view(fs: FloorStructures) -> int:
    """The G_v node that sees the most area (where the sweep starts)."""
    return max(sorted(fs.gv.nodes), key=lambda n: fs.views[n].area)
