"""Label maps for a team move: one drone flies a straight segment while the others hold still.

Soundness, extending `planner.search.moves`: let U be the region unseen at q or at q' (shadows of
the union of the mover's and the static guards' views). A point seen at both instants is seen
by a guard (then during the whole step) or by the mover at both ends (then during the whole
step once `planner.search.moves.step_sound` holds for the part the guards do not see; with a sensor range,
a point within range of both ends is within range of the whole step). So the evader stays
inside U during the step, and the overlap relation of `step_relation` (connectivity of U) is
a conservative map whatever happens inside the step. Steps are bisected until sound, and
further for precision until each step's map has no merge or split (or the step is shorter
than `min_step_m`). Such a map may still call a component contaminated that in truth
appeared clear where another vanished: conservative, never optimistic.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import shapely

from planner.errors import PlannerError
from planner.geometry.visibility import unseen_part
from planner.points import Point
from planner.search.moves import UNSOUND_STEP_M, Relation, apply, step_relation, step_sound
from planner.search.shadows import Shadow, gap_labels, shadow_at
from planner.search.space import MIN_COMPONENT_AREA_M2, Space, gap_probes

TEAM_MIN_STEP_M = 0.05  # coarser than one drone's: a team move's samples cost one difference each


def team_shadow(space: Space, points: tuple[Point, ...]) -> Shadow:
    """Shadow of the union of views from `points` (drone order: gap keys use that index)."""
    return shadow_at(space, points)


class GuardedShadows:
    """Shadows for one moving drone among static guards, reusing the guards' part: the region
    they leave unseen and their gap probes are computed once per guard placement."""

    def __init__(self, space: Space, *, max_samples: int = 50_000):
        self.space = space
        self._guards: dict = {}
        self._samples: dict = {}
        self.max_samples = max_samples

    def _guard_part(self, guards: tuple[tuple[int, Point], ...]):
        if guards not in self._guards:
            unique = sorted({p for _, p in guards})
            unseen = unseen_part(self.space.free, [self.space.view(p) for p in unique])
            shapely.prepare(unseen)
            probes = [kp for k, p in guards for kp in gap_probes(self.space, k, np.asarray(p))]
            self._guards[guards] = (unseen, probes)
        return self._guards[guards]

    def shadow(self, points: tuple[Point, ...], mover: int) -> Shadow:
        key = (points, mover)
        if key not in self._samples:
            if len(self._samples) >= self.max_samples:
                self._samples.clear()
            self._samples[key] = self._shadow(points, mover)
        return self._samples[key]

    def unseen_by(self, guards: tuple[tuple[int, Point], ...]):
        """The free space the guards (drone index, point) do not see."""
        return self._guard_part(guards)[0]

    def _shadow(self, points: tuple[Point, ...], mover: int) -> Shadow:
        guards = tuple((k, p) for k, p in enumerate(points) if k != mover)
        unseen, probes = self._guard_part(guards)
        q = points[mover]
        rest = unseen_part(unseen, [self.space.view(q)])
        comps = [g for g in shapely.get_parts(rest) if g.geom_type == "Polygon" and g.area > MIN_COMPONENT_AREA_M2]
        comps.sort(key=lambda g: (round(g.centroid.x, 6), round(g.centroid.y, 6)))
        probes = [*probes, *gap_probes(self.space, mover, np.asarray(q))] if comps else []
        return Shadow(tuple(points), tuple(comps), gap_labels(comps, probes))


def _one_to_one(rel: Relation) -> bool:
    """Each component reaches at most one, and is reached from at most one (no merge, no split)."""
    hit = 0
    for mask in rel:
        if mask & (mask - 1) or mask & hit:
            return False
        hit |= mask
    return True


def _settled(rel: Relation, contaminated: int, before: Shadow, after: Shadow) -> bool:
    """A finer sampling would give the same labels: every component the map calls contaminated
    overlaps a contaminated one that shares a gap with it (the evader behind that gap stays
    hidden over the step, so the label is not an artefact of a long step)."""
    reached = apply(rel, contaminated)
    j = 0
    while reached >> j:
        if reached >> j & 1 and not any(
            contaminated >> i & 1 and rel[i] >> j & 1 and before.gaps[i] & after.gaps[j] for i in range(len(rel))
        ):
            return False
        j += 1
    return True


def team_move_labels(
    space: Space,
    start: Shadow,
    end: Shadow,
    mover: int,
    contaminated: int,
    *,
    min_step_m: float = TEAM_MIN_STEP_M,
    shadows: GuardedShadows | None = None,
    check: Callable[[], None] | None = None,
) -> int:
    """Contaminated components of `end` after the move from `start` with `contaminated`: the
    shadow-union rule of the module doc, bisecting only where the labels need it."""
    if any(a != b for k, (a, b) in enumerate(zip(start.viewpoints, end.viewpoints)) if k != mover):
        raise ValueError("team_move_labels: only the mover may change position")
    if contaminated == 0:
        return 0
    p0 = np.asarray(start.viewpoints[mover])
    p1 = np.asarray(end.viewpoints[mover])
    length = float(np.hypot(*(p1 - p0)))
    shadows = shadows or GuardedShadows(space)
    guards = tuple((k, p) for k, p in enumerate(start.viewpoints) if k != mover)
    watched = shadows.unseen_by(guards)

    def shadow(t: float) -> Shadow:
        if check is not None:
            check()
        x, y = np.round(p0 + t * (p1 - p0), 9)
        q = (float(x), float(y))
        return shadows.shadow(start.viewpoints[:mover] + (q,) + start.viewpoints[mover + 1 :], mover)

    def refine(t0: float, s0: Shadow, m0: int, t1: float, s1: Shadow) -> int:
        if m0 == 0:
            return 0
        rel, exact = step_relation(s0, s1, space.sensor_range_m, space.error_reach_m if space.position_error_m else 0.0)
        seg = (t1 - t0) * length
        precise = seg <= min_step_m or exact or _one_to_one(rel) or _settled(rel, m0, s0, s1)
        if precise and step_sound(space, s0, s1, mover, watched):
            return apply(rel, m0)
        if seg <= UNSOUND_STEP_M:
            raise PlannerError(f"a step of {seg:.1e} m still passes a hole: the floor is degenerate")
        tm = (t0 + t1) / 2
        sm = shadow(tm)
        return refine(tm, sm, refine(t0, s0, m0, tm, sm), t1, s1)

    return refine(0.0, start, contaminated, 1.0, end)
