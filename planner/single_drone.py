"""One drone: floor -> flyable space -> CP -> G_v -> G_s search -> a clearing plan."""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx

from planner.critical_points import CriticalPoint
from planner.errors import NoPlanError
from planner.floors.floorplan import Floor
from planner.structures import floor_structures
from planner.surveillance import Budget, SearchResult, SurveillanceGraph, search


@dataclass(frozen=True)
class SingleDronePlan:
    """The route (G_v nodes) and the structures it was found on, for output and debugging."""

    waypoints: tuple[tuple[float, float], ...]
    length_m: float
    critical_points: tuple[CriticalPoint, ...]
    gv: nx.Graph
    result: SearchResult
    flyable: object  # shapely geometry of the component flown in


def plan_single_drone(
    floor: Floor, *, clearance_m: float = 0.3, start: tuple[float, float] | None = None, budget: Budget | None = None
) -> SingleDronePlan:
    """Shortest single-drone route that clears `floor` against the worst-case evader.

    Without `start` every critical point is a candidate start (multi-source Dijkstra), which
    gives the start of the shortest plan. Raises NoPlanError when one drone cannot clear it.
    """
    fs = floor_structures(floor, clearance_m, start, check=budget.check if budget else None)
    if floor.holes:
        raise NoPlanError(
            f"no single-drone plan: the floor has {len(floor.holes)} hole(s), "
            "and the shadow behind a hole never disappears"
        )
    gs = SurveillanceGraph(fs.space, fs.gv, budget=budget)
    starts = [0] if start is not None else list(fs.gv.nodes)
    result = search(gs, starts)
    pts = tuple(fs.xy(i) for i in result.path)
    return SingleDronePlan(pts, result.length_m, fs.cps, fs.gv, result, fs.flyable)
