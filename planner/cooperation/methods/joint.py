"""The joint team search on a small G_v: any drone may move next (best-first over team states)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from planner.cooperation.synchronise import synchronised_drones
from planner.cooperation.team_method import Outcome, Planned, TeamContext, TeamResult
from planner.errors import PlanningTimeout

if TYPE_CHECKING:
    from planner.cooperation.team_search import TeamSearchResult

MAX_JOINT_SEARCH_NODES = 16
MAX_TEAM_STATES = 200_000


@dataclass(frozen=True, eq=False)
class JointPlanned(Planned):
    search: TeamSearchResult

    def debug_info(self) -> dict[str, Any]:
        found = self.search
        return {
            "team_search": {
                "starts": list(found.starts),
                "moves": [[m.drone, m.from_node, m.to_node] for m in found.moves],
                "states_expanded": found.states_expanded,
                "move_maps_computed": found.relations_computed,
            }
        }


class JointSearch:
    name = "team search"
    per_size = True

    def applies(self, context: TeamContext) -> bool:
        return context.structures.gv.number_of_nodes() <= MAX_JOINT_SEARCH_NODES

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        from planner.cooperation.team_search import StateCapReached, TeamGraph, TeamSearchExhausted, team_search

        fs = context.structures
        starts = [0] if context.start is not None else sorted(fs.gv.nodes)
        t0 = context.budget.clock()
        joint = TeamGraph(fs, budget=context.budget.share())
        try:
            found = team_search(
                joint,
                [(v,) * drones for v in starts],
                greed_m_per_m2=context.greed_m_per_m2,
                max_states=MAX_TEAM_STATES,
            )
        except (TeamSearchExhausted, StateCapReached, PlanningTimeout) as exc:
            context.failed(drones, self.name, exc, t0)
            return None
        context.tried(drones, self.name, Outcome.PLANNED, t0, f"{found.states_expanded} states")
        plans = synchronised_drones(fs, found.starts, found.moves)
        return JointPlanned(self.name, plans, found.length_m, found.length_m, found)
