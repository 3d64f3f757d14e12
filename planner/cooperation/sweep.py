"""The team sweep: one explorer clears what it can without recontamination (pruned
exploration), the idle drones following it; at a delegation point it asks for help, and a
teammate (idle first, then a guard whose post it can leave) holds it while the explorer goes on. Drones fly one at
a time; the result is a move sequence for `synchronise`. Who helps is decided by a
`Deliberation` (the protocol of `planner.deliberation` in the offline planner)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import networkx as nx
import numpy as np
import shapely

from planner.cooperation.cuts import Cut, cut_at
from planner.cooperation.delegation import Contamination, Delegation, explore
from planner.cooperation.team_search import Move, Positions, TeamGraph
from planner.deliberation import Role
from planner.errors import NoPlanError

RECONTAMINATION_M2 = 1e-4


@dataclass(frozen=True)
class HelpRequest:
    """Type II help: hold `node` (the delegation point) so the explorer can go on."""

    explorer: int
    node: int
    point: tuple[float, float]
    contaminated_m2: float
    round: int
    cleared: frozenset[int] = frozenset()  # G_v nodes outside the contaminated area
    clear_part: bool = False  # Type I help (clear an independent part from `point`), else Type II (hold `point`)


@dataclass(frozen=True)
class Bid:
    """A drone's answer to a help request, as the planner prices it: its route there and what
    leaving its own post would recontaminate (the protocol's `Offer` carries the cost)."""

    drone: int
    role: Role
    distance_m: float
    recontaminated_m2: float
    route: tuple[int, ...]  # G_v nodes, the drone's node first
    recontaminated_points: int = 0  # critical points inside the recontaminated area
    lost: frozenset[int] = frozenset()  # those G_v nodes


Deliberation = Callable[[HelpRequest, dict[int, Role], list[Bid]], Bid | None]


def least_commitment(request: HelpRequest, roles: dict[int, Role], offers: list[Bid]) -> Bid | None:
    """Idle drones before guards; among them no recontamination first, then the shortest flight."""
    order = {Role.IDLE: 0, Role.GUARD: 1}
    ranked = sorted(
        offers,
        key=lambda o: (
            o.recontaminated_m2 > RECONTAMINATION_M2,
            order.get(o.role, 2),
            o.recontaminated_m2,
            o.distance_m,
            o.drone,
        ),
    )
    return ranked[0] if ranked else None


class SweepFailed(NoPlanError):
    """The team could not finish: more drones are needed (or the loop could not be broken)."""


@dataclass(frozen=True)
class HelpEvent:
    request: HelpRequest
    roles: dict
    offers: tuple[Bid, ...]
    chosen: Bid | None
    cut: Cut


@dataclass(frozen=True)
class SweepResult:
    starts: Positions
    moves: tuple[Move, ...]
    length_m: float
    help: tuple[HelpEvent, ...]
    delegations: tuple[Delegation, ...]


def sweep(
    tg: TeamGraph,
    drones: int,
    start: int,
    *,
    deliberate: Deliberation = least_commitment,
    convoy: bool = True,
    max_rounds: int | None = None,
) -> SweepResult:
    """Clear the floor with at most `drones`, all starting at G_v node `start`; SweepFailed when
    the team needs one more drone. `convoy`: idle drones follow the explorer (else they wait
    at the start until they are asked)."""
    gv = tg.fs.gv
    cont = Contamination(tg)
    pos: Positions = (start,) * drones
    mask = tg.shadow(pos).all_mask
    roles = {0: Role.EXPLORER, **{k: Role.IDLE for k in range(1, drones)}}
    moves: list[Move] = []
    helps: list[HelpEvent] = []
    delegations: list[Delegation] = []
    length = 0.0
    seen_requests: set = set()
    max_rounds = max_rounds or 2 * gv.number_of_nodes() + 2 * drones
    for rnd in range(max_rounds):
        followers = tuple(k for k in range(1, drones) if convoy and roles[k] is Role.IDLE and pos[k] == pos[0])
        best, sinks = explore(tg, cont, pos, mask, 0, followers=followers)
        if not best.clear and len(best.route) == 1:
            # No progress from here: go to the nearest other sink (a delegation point where a
            # guard lets the explorer on), as the paper does.
            best = next((d for d in sinks if len(d.route) > 1), best)
        delegations.append(best)
        for a, b in zip(best.route, best.route[1:]):
            moves.extend(Move(k, a, b) for k in (0, *followers))
            length += gv.edges[a, b]["weight"] * (1 + len(followers))
        pos, mask = best.positions, best.mask
        if best.clear:
            return SweepResult((start,) * drones, tuple(moves), length, tuple(helps), tuple(delegations))
        node = pos[0]
        request = HelpRequest(
            0, node, tg.fs.xy(node), best.contaminated_m2, rnd, _nodes_outside(tg, cont.region(pos, mask))
        )
        key = (pos, mask)
        if key in seen_requests:
            raise SweepFailed(f"{drones} drones loop: the team returns to a state it already asked help in")
        seen_requests.add(key)
        offers = [o for k in range(1, drones) if (o := _offer(tg, cont, pos, mask, k, node, roles[k])) is not None]
        chosen = deliberate(request, dict(roles), offers)
        helps.append(HelpEvent(request, dict(roles), tuple(offers), chosen, cut_at(tg.fs, node)))
        if chosen is None:
            raise SweepFailed(
                f"{drones} drones are not enough for this sweep: no teammate can hold the delegation point "
                f"at {request.point[0]:.2f},{request.point[1]:.2f}"
            )
        for a, b in zip(chosen.route, chosen.route[1:]):
            new_pos = pos[: chosen.drone] + (b,) + pos[chosen.drone + 1 :]
            mask = tg.move(pos, chosen.drone, b, mask)
            pos = new_pos
            moves.append(Move(chosen.drone, a, b))
            length += gv.edges[a, b]["weight"]
        roles[chosen.drone] = Role.GUARD
    raise SweepFailed(f"{drones} drones did not finish in {max_rounds} rounds")


def _offer(
    tg: TeamGraph, cont: Contamination, pos: Positions, mask: int, k: int, target: int, role: Role
) -> Bid | None:
    """Drone k's offer to fly to `target` (shortest G_v route, others holding), with the area its
    leaving would recontaminate; None if it cannot get there."""
    gv = tg.fs.gv
    try:
        route = tuple(nx.shortest_path(gv, pos[k], target, weight="weight"))
    except nx.NetworkXNoPath:
        return None
    p, m = pos, mask
    for b in route[1:]:
        m = tg.move(p, k, b, m)
        p = p[:k] + (b,) + p[k + 1 :]
    grown = cont.region(p, m).difference(cont.region(pos, mask)) if m else None
    area = grown.area if grown is not None else 0.0
    lost: frozenset = frozenset()
    if grown is not None and area > RECONTAMINATION_M2:
        lost = frozenset(gv.nodes) - _nodes_outside(tg, grown.buffer(1e-6))
    dist = sum(gv.edges[a, b]["weight"] for a, b in zip(route, route[1:]))
    released = role is Role.IDLE or area <= RECONTAMINATION_M2
    return Bid(k, Role.IDLE if released else Role.GUARD, dist, area, route, len(lost), lost)


def _nodes_outside(tg: TeamGraph, region) -> frozenset[int]:
    """The G_v nodes not inside `region` (how the protocol names areas)."""
    nodes = sorted(tg.fs.gv.nodes)
    if region is None or region.is_empty:
        return frozenset(nodes)
    inside = shapely.contains_xy(region, *np.asarray([tg.fs.xy(n) for n in nodes]).T)
    return frozenset(n for n, i in zip(nodes, inside) if not i)
