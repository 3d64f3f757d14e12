"""Which cell centres a point sees: an exact visibility test, vectorised with numpy.

Seen from a viewpoint q inside the free space, sort the wall vertices by angle. Between
two consecutive vertex angles no wall ends, so along every ray of that angular interval
the nearest wall is the same segment; one ray cast at the interval's middle finds it, and
that segment clipped to the interval is one edge of q's visibility polygon (consecutive
edges are joined along the rays through the vertices). A middle ray is tested only against
the walls whose angular span seen from q holds its angle (no other wall can stop it), so a
sample costs about the walls plus those pairs instead of vertices x walls. The polygon is
then rasterised by scanlines over its bounding box only. A cell counts as seen when its
centre is inside the polygon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from planner.verifier.raster import GridBlock, Raster, wall_segments

SPAN_EPS_RAD = 1e-9  # walls' angular spans are widened by this (a ray on a span's edge keeps the wall)


@dataclass(frozen=True, eq=False)
class Walls:
    """Wall segments `a[i]`-`b[i]` (m) and the distinct wall vertices."""

    a: np.ndarray
    b: np.ndarray
    vertices: np.ndarray


def walls_of(polygon: Polygon) -> Walls:
    a, b = wall_segments(polygon)
    return Walls(a=a, b=b, vertices=np.unique(a, axis=0))


def visibility_ring(walls: Walls, q: tuple[float, float]) -> np.ndarray:
    """The visibility polygon of q as a closed ring, (k + 1, 2) array; q in the interior."""
    qx, qy = q
    angles = np.unique(np.arctan2(walls.vertices[:, 1] - qy, walls.vertices[:, 0] - qx))
    bounds = np.append(angles, angles[0] + 2 * np.pi)
    mids = (bounds[:-1] + bounds[1:]) / 2
    seg = _nearest_hit(walls, qx, qy, np.cos(mids), np.sin(mids))
    a, e = walls.a[seg], walls.b[seg] - walls.a[seg]
    wx, wy = a[:, 0] - qx, a[:, 1] - qy
    ring = np.empty((2 * len(seg) + 1, 2))
    for j, theta in enumerate((bounds[:-1], bounds[1:])):  # where the interval's rays meet the wall
        dx, dy = np.cos(theta), np.sin(theta)
        t = (wx * e[:, 1] - wy * e[:, 0]) / (dx * e[:, 1] - dy * e[:, 0])
        ring[j:-1:2, 0] = qx + t * dx
        ring[j:-1:2, 1] = qy + t * dy
    ring[-1] = ring[0]
    return ring


def visible_block(raster: Raster, walls: Walls, q: tuple[float, float], range_m: float | None = None) -> GridBlock:
    """The grid cells whose centre q sees (and, with `range_m`, lies within range_m of q,
    the boundary included), as a grid window."""
    block = raster.polygon_block(visibility_ring(walls, q))
    if range_m is not None:
        x, y = raster.block_centres(block)
        block = GridBlock(block.row, block.col, block.mask & ((x - q[0]) ** 2 + (y - q[1]) ** 2 <= range_m**2))
    return block


def _nearest_hit(walls: Walls, qx: float, qy: float, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Index of the wall segment each ray q + t (dx, dy), t > 0, meets first.

    A ray can meet only the walls whose angular span seen from q holds its angle: rays are
    sorted by angle and each wall is paired with the rays inside its span (found by binary
    search, a span that wraps round split in two), so the work is about the walls plus the
    pairs, not the walls times the rays; each ray's nearest pair is found without sorting
    the pairs (`minimum.at`)."""
    phi = np.arctan2(dy, dx)
    order = np.argsort(phi)
    sphi = phi[order]
    ta = np.arctan2(walls.a[:, 1] - qy, walls.a[:, 0] - qx)
    tb = np.arctan2(walls.b[:, 1] - qy, walls.b[:, 0] - qx)
    d = np.mod(tb - ta + np.pi, 2 * np.pi) - np.pi  # signed span, |d| < pi for a wall not through q
    lo = np.where(d >= 0, ta, tb) - SPAN_EPS_RAD
    hi = lo + np.abs(d) + 2 * SPAN_EPS_RAD
    starts = [np.searchsorted(sphi, lo), np.searchsorted(sphi, lo + 2 * np.pi)]
    ends = [np.searchsorted(sphi, hi, side="right"), np.searchsorted(sphi, hi - 2 * np.pi, side="right")]
    starts[1] = np.where(hi > np.pi, np.searchsorted(sphi, -np.pi), starts[1])
    ends[1] = np.where(hi > np.pi, ends[1], starts[1])
    ends[0] = np.maximum(ends[0], starts[0])
    wall = np.concatenate([np.repeat(np.arange(len(lo)), e - s) for s, e in zip(starts, ends)])
    ray = np.concatenate([order[_ranges(s, e)] for s, e in zip(starts, ends)])
    ax, ay = walls.a[wall, 0], walls.a[wall, 1]
    ex, ey = walls.b[wall, 0] - ax, walls.b[wall, 1] - ay
    wx, wy = ax - qx, ay - qy
    rdx, rdy = dx[ray], dy[ray]
    denom = rdx * ey - rdy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / denom
        u = (wx * rdy - wy * rdx) / denom
    t = np.where((denom != 0) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf)
    nearest = np.full(len(dx), np.inf)
    np.minimum.at(nearest, ray, t)
    # Among the walls met at that distance, the first pair's (the span not wrapped first, then by index).
    first = np.full(len(dx), len(wall))
    tie = np.flatnonzero(t == nearest[ray])
    np.minimum.at(first, ray[tie], tie)
    seg = np.zeros(len(dx), dtype=np.int64)
    paired = first < len(wall)
    seg[paired] = wall[first[paired]]
    return seg


def _ranges(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The concatenated integer ranges starts[i] .. ends[i] - 1."""
    counts = ends - starts
    offsets = np.repeat(starts - np.concatenate(([0], np.cumsum(counts)[:-1])), counts)
    return np.arange(counts.sum()) + offsets
