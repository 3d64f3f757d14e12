"""Where a guard of a division may hold: G_v nodes and points along the flyable space's edge.

A guard of a division never moves: it is at its post at t = 0 and stays, so the post needs no
G_v edge, only to be flyable. Critical points sit at reflex corners, but what cuts every loop
round a row of racks is often a point no corner gives: the end of the aisle above the racks on
the line of a rack's side sees that aisle whole and down the side. The candidates here are the
G_v nodes, then points spaced evenly along the boundary of the flyable space (the clearance
line along the walls and round the rack ends), moved `INSET_M` inside it.

`PostViews` keeps each candidate's view and what one guard there leaves unseen (its parts,
and how many holes they enclose), computed once per candidate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.composed.structures import FloorStructures
from planner.geometry.visibility import unseen_part
from planner.points import Point

INSET_M = 0.01  # posts this far inside the flyable space's boundary
SPACING_M = 1.0  # between posts along that boundary (longer on large floors, see MAX_POSTS)
MAX_POSTS = 800  # boundary posts per floor at most
MIN_PART_M2 = 1e-4  # as in `division`: smaller unseen slivers are no part


def boundary_posts(fs: FloorStructures, *, spacing_m: float = SPACING_M, max_posts: int = MAX_POSTS) -> list[Point]:
    """Points `spacing_m` apart (more on a floor whose flyable boundary is long) along every
    ring of the flyable space moved `INSET_M` inside."""
    inner = fs.flyable.buffer(-INSET_M)
    rings = [r for g in shapely.get_parts(inner) for r in (g.exterior, *g.interiors)]
    total = sum(r.length for r in rings)
    step = max(spacing_m, total / max_posts) if total else spacing_m
    out: list[Point] = []
    for ring in rings:
        for d in np.arange(0.0, ring.length, step):
            p = ring.interpolate(float(d))
            out.append((round(p.x, 6), round(p.y, 6)))
    return out


@dataclass(frozen=True)
class Single:
    """What one guard leaves unseen: `parts` (largest first) enclosing `enclosed` holes."""

    view: Polygon
    parts: tuple[Polygon, ...]
    enclosed: int


@dataclass
class PostViews:
    """Candidate posts (G_v nodes first) with their views, built lazily."""

    fs: FloorStructures
    posts: tuple[Point, ...] = ()
    nodes: dict[int, int] = field(default_factory=dict)  # post index -> G_v node
    _views: dict[int, Polygon] = field(default_factory=dict)
    _singles: dict[int, Single] = field(default_factory=dict)

    @classmethod
    def of(cls, fs: FloorStructures) -> PostViews:
        node_posts = [(n, fs.xy(n)) for n in sorted(fs.gv.nodes)]
        posts = [p for _, p in node_posts]
        posts += [p for p in boundary_posts(fs) if all(math.dist(p, q) > INSET_M for q in posts[: len(node_posts)])]
        return cls(fs, tuple(posts), {i: n for i, (n, _) in enumerate(node_posts)})

    @property
    def at_nodes(self) -> range:
        return range(len(self.nodes))

    @property
    def off_nodes(self) -> range:
        return range(len(self.nodes), len(self.posts))

    def view(self, i: int) -> Polygon:
        node = self.nodes.get(i)
        if node is not None:
            return self.fs.views[node]
        if i not in self._views:
            self._views[i] = self.fs.view_at(self.posts[i])
        return self._views[i]

    def single(self, i: int) -> Single:
        if i not in self._singles:
            view = self.view(i)
            parts = unseen_parts(self.fs.space.free, [view])
            self._singles[i] = Single(view, parts, sum(len(p.interiors) for p in parts))
        return self._singles[i]


def unseen_parts(free: Polygon, views) -> tuple[Polygon, ...]:
    """The connected parts of `free` that none of `views` sees, largest first."""
    unseen = unseen_part(free, views)
    return tuple(
        sorted(
            (g for g in shapely.get_parts(unseen) if g.geom_type == "Polygon" and g.area > MIN_PART_M2),
            key=lambda g: -g.area,
        )
    )
