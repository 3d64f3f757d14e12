"""Label maps for a team move: one drone flies a straight segment while the others hold still.

Soundness, extending `planner.shadows`: let U be the region unseen at q or at q' (shadows of
the union of the mover's and the static guards' views). A point seen at both instants is seen
by a guard (then during the whole step) or by the mover at both ends (then, as for one drone,
during the whole step when it is simply connected or shorter than `space.max_step_m`). So the
evader stays inside U during the step and the overlap relation of `step_relation` is a
conservative map. Steps are cut at the mover's own visibility events and bisected until
each step's map is exact or shorter than `min_step_m`; no step is matched by gaps alone,
because guard boundaries add events that the mover's event rays do not list.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planner.shadows import EVENT_BRACKET_M, MIN_STEP_M, Relation, Shadow, Space, compose, shadow_at, step_relation

Point = tuple[float, float]


def team_shadow(space: Space, points: tuple[Point, ...]) -> Shadow:
    """Shadow of the union of views from `points` (drone order: gap keys use that index)."""
    return shadow_at(space, points)


def team_move_relation(
    space: Space,
    start: Shadow,
    end: Shadow,
    mover: int,
    *,
    min_step_m: float = MIN_STEP_M,
    cache: dict | None = None,
    check: Callable[[], None] | None = None,
) -> Relation:
    """Conservative label map from `start` to `end`, shadows of the same team where only drone
    `mover` has a different viewpoint (the others are static guards)."""
    p0 = np.asarray(start.viewpoints[mover])
    p1 = np.asarray(end.viewpoints[mover])
    others = start.viewpoints
    if any(a != b for k, (a, b) in enumerate(zip(start.viewpoints, end.viewpoints)) if k != mover):
        raise ValueError("team_move_relation: only the mover may change position")
    length = float(np.hypot(*(p1 - p0)))
    cache = {} if cache is None else cache
    min_step_m = min(min_step_m, space.max_step_m)

    def shadow(t: float) -> Shadow:
        q = tuple(float(v) for v in np.round(p0 + t * (p1 - p0), 9))
        pts = others[:mover] + (q,) + others[mover + 1 :]
        if pts not in cache:
            if check is not None:
                check()
            cache[pts] = shadow_at(space, pts)
        return cache[pts]

    def refine(t0: float, s0: Shadow, t1: float, s1: Shadow) -> Relation:
        rel, exact = step_relation(s0, s1)
        seg = (t1 - t0) * length
        if seg <= min_step_m or (exact and seg <= space.max_step_m):
            return rel
        tm = (t0 + t1) / 2
        sm = shadow(tm)
        return compose(refine(t0, s0, tm, sm), refine(tm, sm, t1, s1))

    bounds = [0.0]
    half = EVENT_BRACKET_M / max(length, 1e-12)
    for te in space.events_along(p0, p1):
        for t in (te - half, te + half):
            if bounds[-1] < t < 1.0:
                bounds.append(float(t))
    bounds.append(1.0)
    samples = [start] + [shadow(t) for t in bounds[1:-1]] + [end]
    rel: Relation | None = None
    for k in range(len(bounds) - 1):
        step = refine(bounds[k], samples[k], bounds[k + 1], samples[k + 1])
        rel = step if rel is None else compose(rel, step)
    return rel
