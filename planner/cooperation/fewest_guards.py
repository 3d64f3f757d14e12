"""Divisions with fewer guards than the greedy choice, over ranked sets of guard posts.

`division.divide` adds guards one at a time at G_v nodes and keeps the first set whose parts
all have clearing routes. On rack halls that often ends one guard above what is needed: the
first post it picks leaves a part no route clears, and it adds a guard rather than moving the
first. Here the guard sets of each size k, fewest first, are tried in turn among the candidate
posts of `guard_posts` (G_v nodes and points along the flyable space's edge):

- k = 1: every post whose view leaves no hole enclosed by the unseen floor, those that leave
  the smallest largest part first (small parts are quick to plan and to clear);
- k > 1: a beam of the sets of k - 1 posts that leave the fewest holes enclosed and the least
  unseen, each extended by the posts whose view reaches a hole still enclosed.

A set is tried exactly as `division` builds a division: the guards never move, each part is
bounded by walls and guarded views, and it is cleared by one stop or by a one-drone plan of the
part taken as a floor of its own. Its soundness is the division's; only the choice of posts is
new. Once a set works, more sets of the same size are tried, up to `IMPROVE_SETS` more that
work and within the budget's share, and the shortest explorer flight is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry import Polygon

from planner.budget import Budget
from planner.composed.structures import FloorStructures
from planner.cooperation.division import Division, division_at, floor_router
from planner.cooperation.guard_posts import Point, PostViews, unseen_parts
from planner.errors import PlanningTimeout

BEAM = 4  # sets of k - 1 posts extended to size k
EXTEND = 24  # posts tried as the k-th guard of each set in the beam
ATTEMPT_SHARE = 0.25  # of the search's time left, for one set's parts
IMPROVE_SETS = 2  # working sets, after the first, compared for a shorter flight
IMPROVE_TRIES = 8  # sets tried after the first working one, at most
SPREAD_M = 2.0  # sets compared for a shorter flight have some post this far from those tried
TOUCH_M = 1e-6  # a view this close to a hole reaches it


@dataclass(frozen=True)
class GuardSearch:
    """What the search found (`division`, None if nothing) and what it tried, for the report."""

    division: Division | None
    posts: int  # candidate posts
    sets_tried: int  # guard sets whose parts were planned
    sizes: tuple[int, ...]  # guard counts searched, fewest first
    timed_out: bool


def fewer_guards(
    fs: FloorStructures,
    *,
    guards: range,
    clearance_m: float,
    budget: Budget,
    posts: PostViews | None = None,
) -> GuardSearch:
    """The division with the fewest guards in `guards` found among the candidate posts, with
    the shortest explorer flight among the few working sets of that size compared."""
    posts = posts or PostViews.of(fs)
    trial = _Trial(fs, posts, clearance_m, budget)
    sizes: list[int] = []
    beam: list[tuple[int, ...]] = []
    try:
        for k in range(1, guards.stop):
            budget.check()
            if k == 1:
                sets = _singles(posts, budget, range(len(posts.posts))) if guards.start <= 1 else []
                beam = _first_beam(posts, budget) if guards.stop > 2 else []
            else:
                sets, beam = _sets_of(posts, beam, budget)
            if k < guards.start:
                continue
            sizes.append(k)
            trial.run(sets)
            if trial.best is not None:
                return trial.result(sizes, False)
    except PlanningTimeout:
        return trial.result(sizes, True)
    return trial.result(sizes, False)


class _Trial:
    """Guard sets tried in turn: the first that works, then up to `IMPROVE_SETS` more of
    them, none with every post within `SPREAD_M` of a set tried before (near posts give near
    routes), for the shortest explorer flight."""

    def __init__(self, fs: FloorStructures, posts: PostViews, clearance_m: float, budget: Budget):
        self.fs, self.posts, self.clearance_m, self.budget = fs, posts, clearance_m, budget
        self.cache: dict = {}
        self.router = floor_router(fs, budget.check)
        self.best: Division | None = None
        self.tried = 0
        self._working = 0
        self._after = 0
        self._done: list[list[Point]] = []

    def run(self, sets: list[Candidate]) -> None:
        for chosen, parts in sets:
            if self.best is not None and (self._working > IMPROVE_SETS or self._after >= IMPROVE_TRIES):
                return
            self.budget.check()  # each set's parts cost a plan each, even once its own share is spent
            points = [self.posts.posts[i] for i in chosen]
            if self.best is not None and any(_near(points, done) for done in self._done):
                continue
            self._done.append(points)
            self.tried += 1
            self._after += self.best is not None
            share = self.budget.share(ATTEMPT_SHARE)
            found = division_at(self.fs, points, parts, self.clearance_m, share, self.cache, self.router)
            if found is not None:
                self._working += 1
                if self.best is None or found.makespan_m < self.best.makespan_m - 1e-9:
                    self.best = found

    def result(self, sizes: list[int], timed_out: bool) -> GuardSearch:
        return GuardSearch(self.best, len(self.posts.posts), self.tried, tuple(sizes), timed_out and self.best is None)


def _near(a: list[Point], b: list[Point]) -> bool:
    return len(a) == len(b) and all(min(math.dist(p, q) for q in b) <= SPREAD_M for p in a)


Candidate = tuple[tuple[int, ...], tuple[Polygon, ...]]  # post indices, the parts they leave unseen


def _singles(posts: PostViews, budget: Budget, indices: range) -> list[Candidate]:
    """One-guard sets among `indices` that leave no hole enclosed, smallest largest part first."""
    holes = _holes(posts.fs)
    out: list[Candidate] = []
    for i in indices:
        budget.check()
        view = posts.view(i)
        if holes and not shapely.dwithin(view, holes, TOUCH_M).all():
            continue  # a hole its view does not reach stays enclosed by the unseen floor
        s = posts.single(i)
        if s.enclosed == 0:
            out.append(((i,), s.parts))
    out.sort(key=lambda c: (c[1][0].area if c[1] else 0.0, c[0]))
    return out


def _first_beam(posts: PostViews, budget: Budget) -> list[tuple[int, ...]]:
    """The single posts to extend into pairs: those that leave the fewest holes enclosed,
    then the least unseen."""
    scored = []
    for i in range(len(posts.posts)):
        budget.check()
        s = posts.single(i)
        scored.append((s.enclosed, sum(p.area for p in s.parts), i))
    return [(i,) for _, _, i in sorted(scored)[:BEAM]]


def _sets_of(
    posts: PostViews, beam: list[tuple[int, ...]], budget: Budget
) -> tuple[list[Candidate], list[tuple[int, ...]]]:
    """Sets one post larger than those of `beam`: those that enclose no hole (smallest
    largest part first), and the next beam."""
    holes = _holes(posts.fs)
    scored = []
    seen: set = set()
    for chosen in beam:
        views = [posts.view(i) for i in chosen]
        parts = unseen_parts(posts.fs.space.free, views)
        rings = [Polygon(r) for p in parts for r in p.interiors]
        enclosed = [h for h in holes if any(r.contains(h.representative_point()) for r in rings)]
        unseen = shapely.union_all(list(parts))
        reach = []
        for j in range(len(posts.posts)):
            budget.check()
            if j in chosen:
                continue
            view = posts.view(j)
            if enclosed and not any(view.dwithin(h, TOUCH_M) for h in enclosed):
                continue
            reach.append((-view.intersection(unseen).area, j))
        for _, j in sorted(reach)[:EXTEND]:
            key = tuple(sorted((*chosen, j)))
            if key in seen:
                continue
            seen.add(key)
            budget.check()
            new_parts = unseen_parts(posts.fs.space.free, [*views, posts.view(j)])
            n_enclosed = sum(len(p.interiors) for p in new_parts)
            scored.append(((n_enclosed, sum(p.area for p in new_parts)), key, new_parts))
    sets = sorted(
        ((key, parts) for (n, _), key, parts in scored if n == 0),
        key=lambda c: (c[1][0].area if c[1] else 0.0, c[0]),
    )
    scored.sort(key=lambda s: (s[0], s[1]))
    return sets, [key for _, key, _ in scored[:BEAM]]


def _holes(fs: FloorStructures) -> list[Polygon]:
    return [Polygon(r) for r in fs.space.free.interiors]
