"""Team move label maps factored through one drone's map and the guards' static shadow.

While drone m flies u -> v and the others hold still, an evader path that no drone sees
(1) is unseen by m alone, so it is an evader path of m's single-drone move: it starts in a
component M of m's shadow at u and ends in a component M' that m's single-drone map
(`planner.search.moves.move_relation`, sound) links to M; and (2) is never seen by the static
guards, so it stays inside one component G of the guards' shadow. A team component lies in
exactly one M and one G, so the map "i reaches j iff G(i) = G(j) and M(i) reaches M(j)" is a
sound, conservative team map. It reuses one drone's maps across every guard placement, and
needs no bisection of its own."""

from __future__ import annotations

from dataclasses import dataclass, field

import shapely

from planner.geometry.visibility import unseen_part
from planner.points import Point
from planner.search.moves import Relation
from planner.search.shadows import Shadow
from planner.search.space import Space
from planner.search.surveillance import SurveillanceGraph


@dataclass
class FactoredMaps:
    space: Space
    single: SurveillanceGraph  # one drone's shadows and move maps over G_v
    _guard_comps: dict = field(default_factory=dict)

    def guard_components(self, guards: tuple[Point, ...]) -> tuple:
        key = tuple(sorted(set(guards)))
        if key not in self._guard_comps:
            unseen = unseen_part(self.space.free, [self.space.view(p) for p in key])
            comps = [g for g in shapely.get_parts(unseen) if g.geom_type == "Polygon" and g.area > 1e-9]
            for c in comps:
                shapely.prepare(c)
            self._guard_comps[key] = tuple(comps)
        return self._guard_comps[key]

    def relation(self, team_before: Shadow, team_after: Shadow, mover: int, u: int, v: int) -> Relation:
        guards = tuple(p for k, p in enumerate(team_before.viewpoints) if k != mover)
        gcomps = self.guard_components(guards)
        single = self.single.relation(u, v)
        m_before = _owners(team_before, self.single.shadow(u).components)
        m_after = _owners(team_after, self.single.shadow(v).components)
        g_before = _owners(team_before, gcomps) if guards else [0] * len(team_before.components)
        g_after = _owners(team_after, gcomps) if guards else [0] * len(team_after.components)
        out = []
        for i in range(len(team_before.components)):
            mask = 0
            for j in range(len(team_after.components)):
                mi, mj = m_before[i], m_after[j]
                gi, gj = g_before[i], g_after[j]
                same_guard_part = gi is None or gj is None or gi == gj
                if same_guard_part and (mi is None or mj is None or single[mi] >> mj & 1):
                    mask |= 1 << j
            out.append(mask)
        return tuple(out)


def _owners(team: Shadow, parts) -> list[int | None]:
    """For each team component, the index of the part containing it (None: not found, which
    the caller treats as linked to everything: conservative)."""
    out: list[int | None] = []
    for c in team.components:
        p = c.representative_point()
        owner = next((k for k, g in enumerate(parts) if g.contains(p)), None)
        if owner is None:
            areas = [g.intersection(c).area for g in parts]
            owner = max(range(len(parts)), key=areas.__getitem__) if areas and max(areas) > 0.5 * c.area else None
        out.append(owner)
    return out
