"""One drone: floor -> flyable space -> CP -> G_v -> G_s search -> a clearing plan."""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx

from planner.critical_points import CriticalKind, CriticalPoint, critical_points, seen_by, unseen_regions
from planner.errors import NoPlanError
from planner.floorplan import Floor
from planner.flyable import flyable_space
from planner.shadows import Space
from planner.surveillance import Budget, SearchResult, SurveillanceGraph, search
from planner.visibility_graph import visibility_graph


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
    flyable = flyable_space(floor, clearance_m, start=start).reachable
    space = Space(floor.polygon)
    cps = list(critical_points(space, flyable, clearance_m))
    if start is not None:
        cps.insert(0, CriticalPoint(float(start[0]), float(start[1]), CriticalKind.START))
    unseen = unseen_regions(space, seen_by(space, cps))
    if unseen:
        c = unseen[0].representative_point()
        raise NoPlanError(
            f"no plan: {sum(g.area for g in unseen):.2f} m2 of the floor (e.g. near {c.x:.2f},{c.y:.2f}) "
            f"is seen from none of the flyable positions tried (a door narrower than {2 * clearance_m:.2f} m?)"
        )
    cps, gv = visibility_graph(tuple(cps), flyable)
    if floor.holes:
        raise NoPlanError(
            f"no single-drone plan: the floor has {len(floor.holes)} hole(s), and the shadow behind a hole never disappears"
        )
    gs = SurveillanceGraph(space, gv, budget=budget)
    starts = [0] if start is not None else list(gv.nodes)
    result = search(gs, starts)
    pts = tuple(gv.nodes[i]["point"].xy for i in result.path)
    return SingleDronePlan(pts, result.length_m, cps, gv, result, flyable)
