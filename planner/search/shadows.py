"""Shadow components: the unseen parts of the free space for drones at given points.

The information state of a search is a label per shadow component: contaminated (the evader
may be there) or clear; each component carries the gaps (`planner.search.gaps`) that bound
it, which `planner.search.moves` uses to map labels along a move.

With one viewpoint in a simply connected floor whose view the range does not cut, components
are built directly: each gap's pocket is bounded by its window and the wall chain behind it
(checked to tile the floor with the view, else polygon overlay is used).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.geometry.visibility import (
    cast_rays,
    unseen_part,
    vertex_sight,
    visible_area,
    within_range,
)
from planner.search.space import MIN_COMPONENT_AREA_M2, GapKey, Space, gap_probes, gaps_seen, probes, subset

POCKET_AREA_TOLERANCE = 1e-6  # relative: direct pockets and the view must tile the floor


@dataclass(frozen=True, eq=False)
class Shadow:
    """The shadow components of the free space not seen from any of `viewpoints`."""

    viewpoints: tuple[tuple[float, float], ...]
    components: tuple[Polygon, ...]
    gaps: tuple[frozenset, ...]  # per component, the GapKeys bounding it

    @cached_property
    def tree(self) -> shapely.STRtree:
        return shapely.STRtree(self.components)

    @property
    def all_mask(self) -> int:
        return (1 << len(self.components)) - 1

    def region(self, mask: int):
        """The union of the components in `mask` (the contaminated area, for a label mask)."""
        return shapely.union_all([c for i, c in enumerate(self.components) if mask >> i & 1])


def shadow_at(space: Space, viewpoints) -> Shadow:
    """Shadow components for drones at `viewpoints` (all strictly inside the free space)."""
    viewpoints = tuple((float(x), float(y)) for x, y in viewpoints)
    if len(viewpoints) == 1 and not space.free.interiors and space.position_error_m == 0.0:
        p = viewpoints[0]
        if within_range(space.sight_walls(p), p, space.sensor_range_m):
            pockets = _pockets(space, np.asarray(p))
            if pockets is not None:
                c = np.round(shapely.get_coordinates(shapely.centroid([poly for _, poly in pockets])), 6)
                order = np.lexsort((c[:, 1], c[:, 0])).tolist()
                pocket_polys = tuple(pockets[i][1] for i in order)
                return Shadow(viewpoints, pocket_polys, tuple(frozenset([pockets[i][0]]) for i in order))
    unseen = unseen_part(space.free, [space.view(p) for p in viewpoints])
    comps = [g for g in shapely.get_parts(unseen) if g.geom_type == "Polygon" and g.area > MIN_COMPONENT_AREA_M2]
    comps.sort(key=lambda g: (round(g.centroid.x, 6), round(g.centroid.y, 6)))
    probes = [kp for k, p in enumerate(viewpoints) for kp in _sight_probes(space, k, p)] if comps else []
    return Shadow(viewpoints, tuple(comps), gap_labels(comps, probes))


def _sight_probes(space: Space, k: int, p: tuple[float, float]) -> list[tuple[GapKey, shapely.Point]]:
    """The gap probes of drone k at `p`: of the gaps seen from p itself, or with a position
    error from the corners of its error polygon (a gap seen from a corner bounds a robust
    shadow: that shadow holds the corner's). Without a range the corners' sight walls are
    all walls, so their gaps are those the view was built from."""
    if space.position_error_m <= 0.0:
        return gap_probes(space, k, np.asarray(p))
    if space.sensor_range_m is None:
        gaps, strict = space.corner_gaps(p)
        return probes(space, k, subset(gaps, strict))
    return [kp for q in space.error_corners(p) for kp in gap_probes(space, k, q)]


def gap_labels(comps: list[Polygon], probes: list[tuple[GapKey, shapely.Point]]) -> tuple[frozenset, ...]:
    """Per component, the GapKeys whose probe point lies inside it (the components are apart,
    so each probe lies in one at most)."""
    gaps: list[set] = [set() for _ in comps]
    if comps and probes:
        inside, owner = shapely.STRtree(comps).query([q for _, q in probes], predicate="within")
        for i, c in zip(inside.tolist(), owner.tolist()):
            gaps[c].add(probes[i][0])
    return tuple(frozenset(g) for g in gaps)


def _pockets(space: Space, p: np.ndarray) -> list[tuple[GapKey, Polygon]] | None:
    """Shadow components seen from p in a simply connected floor, built directly: each gap's
    pocket is bounded by its window (the ray beyond the gap vertex, up to the wall it hits) and
    the wall chain from the vertex round to that wall. None when a pocket comes out invalid
    (the caller then uses polygon overlay)."""
    a = space.walls.a
    n = len(a)
    if space.sensor_range_m is None:  # the sight walls are all walls: one cast for gaps and tiling
        hits, seen_m2 = vertex_sight(space.walls, (float(p[0]), float(p[1])))
        gaps = gaps_seen(space, p, hits[space.reflex])
    else:
        seen_m2 = visible_area(space.walls, (float(p[0]), float(p[1])))
        gaps = gaps_seen(space, p)
    i = gaps.vertex
    if len(i) == 0:
        # Nothing hidden, unless a gap was missed: from a point on the line of a wall, that wall
        # is seen edge-on and its corner fails the gap test. The view must fill the floor.
        return [] if _tiles(space, seen_m2, 0.0) else None
    origins = a[i] + 1e-9 * gaps.u
    dist, k = cast_rays(space.walls, origins, gaps.u)
    if ((k < 0) | (k == i) | (k == (i - 1) % n)).any():  # no wall hit, or a window grazes its own wall
        return None
    # Each ring: the wall chain from the gap vertex round to the wall hit (forward along the
    # ring or backward, towards the hidden neighbour), then the window's far end (index n + g
    # into the window ends after `a`); all rings at once, each closed by linearrings.
    forward = gaps.hidden == (i + 1) % n
    chain = np.where(forward, (k - i) % n + 1, (i - k - 1) % n + 1)
    ring_of = np.repeat(np.arange(len(i)), chain + 1)
    pos = np.arange(len(ring_of)) - np.repeat(np.cumsum(chain + 1) - (chain + 1), chain + 1)
    idx = np.where(pos < chain[ring_of], (i[ring_of] + np.where(forward, 1, -1)[ring_of] * pos) % n, n + ring_of)
    points = np.vstack([a, origins + dist[:, None] * gaps.u])
    pockets = shapely.polygons(shapely.linearrings(points[idx], indices=ring_of))
    if not shapely.is_valid(pockets).all():
        return None
    areas = shapely.area(pockets)
    if not _tiles(space, seen_m2, float(areas.sum())):
        return None
    keys = [(0, v, sd) for v, sd in zip(i.tolist(), gaps.side.tolist())]
    return [(key, poly) for key, poly, area in zip(keys, pockets, areas) if area > MIN_COMPONENT_AREA_M2]


def _tiles(space: Space, seen_m2: float, pockets_m2: float) -> bool:
    """Whether a view of `seen_m2` (the line-of-sight view) and pockets of `pockets_m2` tile the
    floor; anything else (degenerate rays, missed gaps) goes to polygon overlay."""
    return abs(space.free.area - seen_m2 - pockets_m2) <= POCKET_AREA_TOLERANCE * space.free.area
