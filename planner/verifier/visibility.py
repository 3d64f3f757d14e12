"""Which cell centres a point sees: an exact visibility test, vectorised with numpy.

Seen from a viewpoint q inside the free space, sort the wall vertices by angle. Between
two consecutive vertex angles no wall ends, so along every ray of that angular interval
the nearest wall is the same segment; one ray cast at the interval's middle finds it, and
that segment clipped to the interval is one edge of q's visibility polygon (consecutive
edges are joined along the rays through the vertices). The exact polygon costs
O(vertices x walls); it is then rasterised by scanlines over its bounding box only.
A cell counts as seen when its centre is inside the polygon.

Two savings keep it exact. The nearest wall changes only at the angle of a vertex q sees
(the end of the nearest wall, or of a nearer one), so a vertex whose sight line clearly
crosses one of the walls near it (a wall within `LOCAL_M` of the vertex, crossed at both
segments' interiors by more than a rounding margin) is left out: a vertex kept needlessly
only adds an interval. And middle rays are cast against the walls within `NEAR_M` of q
first: a hit there at t <= NEAR_M is the nearest of all (a wall met at t is within t of q);
only the other rays meet every wall.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.verifier.raster import GridBlock, Raster, wall_segments

LOCAL_M = 5.0  # a vertex's sight lines are tested against the walls this close to it
CROSS_MARGIN_M = 1e-9  # a crossing counts only with every end this far from the other line
NEAR_M = 6.0  # rays are cast against the walls this close to the viewpoint first


@dataclass(frozen=True, eq=False)
class Walls:
    """Wall segments `a[i]`-`b[i]` (m), the distinct wall vertices, and for the pairs
    (`local_vertex[k]`, `local_wall[k]`) the walls within `LOCAL_M` of each vertex that do
    not end at it."""

    a: np.ndarray
    b: np.ndarray
    vertices: np.ndarray
    local_vertex: np.ndarray
    local_wall: np.ndarray


def walls_of(polygon: Polygon) -> Walls:
    a, b = wall_segments(polygon)
    vertices = np.unique(a, axis=0)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    vi, wi = shapely.STRtree(lines).query(shapely.points(vertices), predicate="dwithin", distance=LOCAL_M)
    ends = np.all(a[wi] == vertices[vi], axis=1) | np.all(b[wi] == vertices[vi], axis=1)
    return Walls(a=a, b=b, vertices=vertices, local_vertex=vi[~ends], local_wall=wi[~ends])


def visibility_ring(walls: Walls, q: tuple[float, float]) -> np.ndarray:
    """The visibility polygon of q as a closed ring, (k + 1, 2) array; q in the interior."""
    qx, qy = q
    v = walls.vertices[_maybe_seen(walls, qx, qy)]
    angles = np.unique(np.arctan2(v[:, 1] - qy, v[:, 0] - qx))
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
    """The grid cells whose centre q sees (within `range_m` if given), as a grid window."""
    block = raster.polygon_block(visibility_ring(walls, q))
    if range_m is not None:
        x, y = raster.block_centres(block)
        block = GridBlock(block.row, block.col, block.mask & ((x - q[0]) ** 2 + (y - q[1]) ** 2 <= range_m**2))
    return block


def _maybe_seen(walls: Walls, qx: float, qy: float) -> np.ndarray:
    """Mask of the vertices q may see: False only where the sight line q-v clearly crosses a
    wall near v (both segments' ends strictly on either side of the other's line)."""
    v = walls.vertices[walls.local_vertex]
    a, b = walls.a[walls.local_wall], walls.b[walls.local_wall]
    q = np.array([qx, qy])

    def side(p, r, x):  # orientation of x against the line p -> r, scaled by |r - p|
        d = r - p
        cross = d[:, 0] * (x[..., 1] - p[..., 1]) - d[:, 1] * (x[..., 0] - p[..., 0])
        return cross / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)

    qq = np.broadcast_to(q, v.shape)
    s1, s2 = side(qq, v, a), side(qq, v, b)
    s3, s4 = side(a, b, qq), side(a, b, v)
    crosses = (s1 * s2 < 0) & (s3 * s4 < 0)
    crosses &= np.minimum.reduce([np.abs(s1), np.abs(s2), np.abs(s3), np.abs(s4)]) > CROSS_MARGIN_M
    seen = np.ones(len(walls.vertices), dtype=bool)
    seen[walls.local_vertex[crosses]] = False
    return seen


def _nearest_hit(walls: Walls, qx: float, qy: float, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Index of the wall segment each ray q + t (dx, dy), t > 0, meets first (the walls
    within `NEAR_M` of q first; rays that meet none of them within NEAR_M, every wall)."""
    ax, ay = walls.a[:, 0], walls.a[:, 1]
    ex, ey = walls.b[:, 0] - ax, walls.b[:, 1] - ay
    wx, wy = ax - qx, ay - qy
    length2 = ex * ex + ey * ey
    s = np.clip(-(wx * ex + wy * ey) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    near = np.flatnonzero(np.hypot(wx + s * ex, wy + s * ey) <= NEAR_M)
    seg = np.zeros(len(dx), dtype=np.int64)
    rest = np.arange(len(dx))
    if 0 < len(near) < len(ax):
        t, k = _hits(wx[near], wy[near], ex[near], ey[near], dx, dy)
        ok = t <= NEAR_M
        seg[ok] = near[k[ok]]
        rest = np.flatnonzero(~ok)
    if len(rest):
        seg[rest] = _hits(wx, wy, ex, ey, dx[rest], dy[rest])[1]
    return seg


def _hits(wx, wy, ex, ey, dx: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance to the first of these walls along each ray, and its index among them."""
    dxc, dyc = dx[:, None], dy[:, None]
    denom = dxc * ey - dyc * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / denom
        u = (wx * dyc - wy * dxc) / denom
    hit = (denom != 0) & (t > 0) & (u >= 0) & (u <= 1)
    t = np.where(hit, t, np.inf)
    k = t.argmin(axis=1)
    return t[np.arange(len(k)), k], k
