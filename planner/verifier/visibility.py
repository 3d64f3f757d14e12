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

Nearby viewpoints see much the same, so the wall each interval met at the last viewpoint
(a `Guess`) is tried first: where the ray meets it, walls farther from q than that point
cannot stop the ray and are not tested (an exact cull, with a margin far above rounding
error). The walls met, and so the polygon, are those of testing every pair: a guess
changes how fast a view is found, never the view.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from planner.verifier.raster import GridBlock, Raster, wall_segments

SPAN_EPS_RAD = 1e-9  # walls' angular spans are widened by this (a ray on a span's edge keeps the wall)
# A wall is not tested against a ray met nearer than the wall's distance from q less CULL_MARGIN
# of it and of the wall's length + 1 m. Rounding moves a computed meeting point by far less,
# except along rays nearly parallel to the wall: walls that a ray in their span meets at an
# angle whose sine is below CULL_SIN_MIN are always tested.
CULL_MARGIN = 1e-7
CULL_SIN_MIN = 1e-6
CULL_PAIRS_PER_RAY = 12  # culling pays when the rays are paired with more walls than this on average
CLOSE_WALLS = 32  # the walls nearest q, paired with every ray to bound how far each reaches
LEVEL_WALLS = 16  # walls farther out are paired by distance in levels: the nearest 16 of them,
LEVEL_GROWTH = 2.0  # then twice as many each level
RETRY_MIN_SHARE = 1 / 16  # when more rays than this reach no wall tried, they are done after the others


@dataclass(frozen=True, eq=False)
class Walls:
    """Wall segments `a[i]`-`b[i]` (m), their vectors `b - a` as `ex`, `ey` and their
    lengths (m), and the distinct wall vertices; `vertex_wall[v]` and `b_wall[i]` are a
    wall starting at vertex v and at b[i]. `hole[i]` is the hole whose ring wall i is on
    (-1: the outer ring), `hole_vertex[h]` a vertex of hole h."""

    a: np.ndarray
    b: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    length: np.ndarray
    vertices: np.ndarray
    vertex_wall: np.ndarray
    b_wall: np.ndarray
    hole: np.ndarray
    hole_vertex: np.ndarray


@dataclass(frozen=True, eq=False)
class Guess:
    """The wall met in the angular interval just after (`after[v]`) and just before
    (`before[v]`) wall vertex v's angle at some viewpoint, -1 for none: at a nearby
    viewpoint, most often the wall met there again."""

    after: np.ndarray
    before: np.ndarray


def walls_of(polygon: Polygon) -> Walls:
    a, b = wall_segments(polygon)
    ex, ey = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    vertices, inverse = np.unique(np.concatenate((a, b)), axis=0, return_inverse=True)  # each b is some a
    vertex_wall = np.empty(len(vertices), dtype=np.int64)
    vertex_wall[inverse[: len(a)]] = np.arange(len(a))
    sizes = [len(r.coords) - 1 for r in polygon.interiors]
    hole = np.repeat(np.arange(-1, len(sizes)), [len(polygon.exterior.coords) - 1, *sizes])
    hole_vertex = np.array([r.coords[0][:2] for r in polygon.interiors]).reshape(-1, 2)
    return Walls(
        a, b, ex, ey, np.hypot(ex, ey), vertices, vertex_wall, vertex_wall[inverse[len(a) :]], hole, hole_vertex
    )


def visibility_ring(walls: Walls, q: tuple[float, float], guess: Guess | None = None) -> tuple[np.ndarray, Guess]:
    """The visibility polygon of q as a closed ring, (k + 1, 2) array (q in the interior),
    and the guess it gives for nearby viewpoints; `guess` only makes it faster."""
    qx, qy = q
    wall_angles = np.arctan2(walls.a[:, 1] - qy, walls.a[:, 0] - qx)  # of each wall's start
    angles, first = np.unique(wall_angles[walls.vertex_wall], return_index=True)
    last = np.roll(first, -1)  # the vertex ending each interval
    bounds = np.append(angles, angles[0] + 2 * np.pi)
    mids = (bounds[:-1] + bounds[1:]) / 2
    tried = None if guess is None else np.stack((guess.after[first], guess.before[last]))
    seg = _nearest_hit(walls, qx, qy, np.cos(mids), np.sin(mids), tried, wall_angles)
    ex, ey = walls.ex[seg], walls.ey[seg]
    wx, wy = walls.a[seg, 0] - qx, walls.a[seg, 1] - qy
    ring = np.empty((2 * len(seg) + 1, 2))
    cos, sin = np.cos(bounds), np.sin(bounds)
    for j in range(2):  # where the rays of the interval's first (j = 0) and last bound meet the wall
        dx, dy = cos[j : len(seg) + j], sin[j : len(seg) + j]
        t = (wx * ey - wy * ex) / (dx * ey - dy * ex)
        ring[j:-1:2, 0] = qx + t * dx
        ring[j:-1:2, 1] = qy + t * dy
    ring[-1] = ring[0]
    after = np.full(len(walls.vertices), -1, dtype=np.int64)
    before = after.copy()
    after[first] = seg
    before[last] = seg
    return ring, Guess(after, before)


def visible_block(
    raster: Raster,
    walls: Walls,
    q: tuple[float, float],
    range_m: float | None = None,
    guess: Guess | None = None,
) -> tuple[GridBlock, Guess]:
    """The grid cells whose centre q sees (and, with `range_m`, lies within range_m of q,
    the boundary included), as a grid window, and the guess for nearby viewpoints."""
    ring, guess = visibility_ring(walls, q, guess)
    block = raster.polygon_block(ring)
    if range_m is not None:
        x, y = raster.block_centres(block)
        block = GridBlock(block.row, block.col, block.mask & ((x - q[0]) ** 2 + (y - q[1]) ** 2 <= range_m**2))
    return block, guess


@dataclass(frozen=True)
class _Cast:
    """Rays from q (directions, angles, their order by angle and the sorted angles) and
    the walls seen from q: b - a, a - q, the numerator of a ray's distance to each, the
    spans [lo, hi] (and [-pi, wrap_hi] past pi, -inf: none) and the sorted rays in each,
    `first[k]` to `stop[k]` - 1, unwrapped (k = 0) and wrapped (k = 1)."""

    dx: np.ndarray
    dy: np.ndarray
    phi: np.ndarray
    order: np.ndarray
    sphi: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    wx: np.ndarray
    wy: np.ndarray
    num: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    wrap_hi: np.ndarray
    first: np.ndarray
    stop: np.ndarray


def _cast(walls: Walls, qx: float, qy: float, dx: np.ndarray, dy: np.ndarray, ta: np.ndarray | None) -> _Cast:
    """`ta`: the angle of each wall's start seen from q, if known."""
    phi = np.arctan2(dy, dx)
    order = np.argsort(phi)
    sphi = phi[order]
    if ta is None:
        ta = np.arctan2(walls.a[:, 1] - qy, walls.a[:, 0] - qx)
    tb = ta[walls.b_wall]
    d = np.mod(tb - ta + np.pi, 2 * np.pi) - np.pi  # signed span, |d| < pi for a wall not through q
    lo = np.where(d >= 0, ta, tb) - SPAN_EPS_RAD
    hi = lo + np.abs(d) + 2 * SPAN_EPS_RAD
    wrap_hi = np.where(hi > np.pi, hi - 2 * np.pi, -np.inf)
    wx, wy = walls.a[:, 0] - qx, walls.a[:, 1] - qy
    first = np.stack((np.searchsorted(sphi, lo), np.full(len(lo), np.searchsorted(sphi, -np.pi))))
    stop = np.stack((np.searchsorted(sphi, hi, side="right"), np.searchsorted(sphi, wrap_hi, side="right")))
    stop = np.maximum(stop, first)
    num = wx * walls.ey - wy * walls.ex
    return _Cast(dx, dy, phi, order, sphi, walls.ex, walls.ey, wx, wy, num, lo, hi, wrap_hi, first, stop)


def _nearest_hit(
    walls: Walls,
    qx: float,
    qy: float,
    dx: np.ndarray,
    dy: np.ndarray,
    tried: np.ndarray | None = None,
    wall_angles: np.ndarray | None = None,
) -> np.ndarray:
    """Index of the wall segment each ray q + t (dx, dy), t > 0, meets first.

    A ray can meet only the walls whose angular span seen from q holds its angle: rays are
    sorted by angle and each wall is paired with the rays inside its span (found by binary
    search, a span that wraps round split in two), so the work is about the walls plus the
    pairs, not the walls times the rays; each ray's nearest pair is found without sorting
    the pairs (`minimum.at`). On a tie, the lowest wall paired in its span's unwrapped part,
    else in its wrapped part.

    `wall_angles`: the angle of each wall's start seen from q, if known.

    With `tried` (k x rays wall indices, -1 none: walls likely met) and many pairs per ray,
    a ray is not paired with the walls farther from q than it reaches (see `_meet`): the
    nearest it meets among the CLOSE_WALLS walls nearest q (paired with every ray first)
    and its tried walls. When many rays reach no wall so, they are done after the others,
    trying the walls met by their nearest neighbours in angle among those."""
    c = _cast(walls, qx, qy, dx, dy, wall_angles)
    n, m = len(c.lo), len(dx)
    if tried is None or int((c.stop - c.first).sum()) <= CULL_PAIRS_PER_RAY * m:
        nearest, first = _meet(c, np.arange(n))
    else:
        near = _nearest_distance(walls, c)
        by_distance = np.argsort(near)
        far = by_distance[CLOSE_WALLS:]
        level = _levels(len(far))
        thresholds = near[far[np.flatnonzero(np.diff(level)) + 1]]  # each level's nearest wall
        nearest, first = _meet(c, by_distance[:CLOSE_WALLS])
        reach = np.minimum(nearest, _met(c, tried))
        done = np.isfinite(reach[c.order])  # over the sorted rays
        if (~done).sum() <= RETRY_MIN_SHARE * m:
            done[:] = True
        nearest, first = _merge(nearest, first, *_meet(c, far, done, _Cull(near, reach, thresholds, level)))
        if not done.all():  # the rest try the walls their nearest done neighbours in angle met
            tried = np.full((2, m), -1, dtype=np.int64)
            tried[:, c.order] = _beside(np.where(done, first[c.order] % n, -1))
            reach = np.minimum(reach, _met(c, tried))
            nearest, first = _merge(nearest, first, *_meet(c, far, ~done, _Cull(near, reach, thresholds, level)))
    seg = np.zeros(m, dtype=np.int64)
    paired = first < 2 * n
    seg[paired] = first[paired] % n
    return seg


@dataclass(frozen=True)
class _Cull:
    """Walls' distances from q less the margin, rays' reach, and the walls' levels (as
    `_levels`) with each level's least distance (from level 1)."""

    near: np.ndarray
    reach: np.ndarray
    thresholds: np.ndarray
    level: np.ndarray


@functools.cache
def _levels(k: int) -> np.ndarray:
    """The level of each of k walls sorted by distance: LEVEL_WALLS in level 0, then
    LEVEL_GROWTH times as many in each next level."""
    sizes: list[int] = []
    total = 0
    while total < k:
        sizes.append(min(k - total, int(LEVEL_WALLS * LEVEL_GROWTH ** len(sizes))))
        total += sizes[-1]
    out = np.repeat(np.arange(len(sizes)), sizes)
    out.setflags(write=False)
    return out


def _meet(
    c: _Cast, ws: np.ndarray, rays: np.ndarray | None = None, cull: _Cull | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per ray, the distance to the nearest of the walls `ws` it meets and the first such
    wall, as wall + n for a pair in a wrapped part (inf and 2n: none paired), for the rays
    of `rays` (a mask over the rays sorted by angle; None: all).

    With `cull` (`ws` sorted by distance), a pair is culled when the wall's distance from q
    exceeds the ray's reach, and a level's walls are paired only with the rays reaching
    its nearest wall, found from prefix counts of those rays over the sorted rays."""
    n, m = len(c.lo), len(c.sphi)
    if cull is None or rays is None:
        starts, stops = c.first[:, ws].ravel(), c.stop[:, ws].ravel()
        sorted_ray = c.order
    else:
        levels = len(cull.thresholds) + 1
        members = np.empty((levels, m), dtype=bool)
        members[0] = rays
        members[1:] = rays & (cull.reach[c.order] >= cull.thresholds[:, None])
        before = np.zeros((levels, m + 1), dtype=np.int64)
        np.cumsum(members, axis=1, out=before[:, 1:])
        flat = before.ravel()
        row = cull.level * (m + 1)
        offset = np.concatenate(([0], np.cumsum(before[:, -1])[:-1]))[cull.level]
        starts = (flat[row + c.first[:, ws]] + offset).ravel()
        stops = (flat[row + c.stop[:, ws]] + offset).ravel()
        sorted_ray = np.tile(c.order, levels)[members.ravel()]
    counts = stops - starts
    wall = np.repeat(np.concatenate((ws, ws)), counts)
    key = np.repeat(np.concatenate((ws, ws + n)), counts)
    ray = sorted_ray[_ranges(starts, stops)]
    if cull is not None:
        keep = cull.near[wall] <= cull.reach[ray]
        wall, ray, key = wall[keep], ray[keep], key[keep]
    rdx, rdy = c.dx[ray], c.dy[ray]
    denom = rdx * c.ey[wall] - rdy * c.ex[wall]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = c.num[wall] / denom
        u = (c.wx[wall] * rdy - c.wy[wall] * rdx) / denom
    t = np.where((denom != 0) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf)
    nearest = np.full(m, np.inf)
    np.minimum.at(nearest, ray, t)
    first = np.full(m, 2 * n)
    tie = np.flatnonzero(t == nearest[ray])
    np.minimum.at(first, ray[tie], key[tie])
    return nearest, first


def _merge(t1: np.ndarray, f1: np.ndarray, t2: np.ndarray, f2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two `_meet` results over disjoint pairs, as one."""
    return np.minimum(t1, t2), np.where(t1 < t2, f1, np.where(t2 < t1, f2, np.minimum(f1, f2)))


def _met(c: _Cast, tried: np.ndarray) -> np.ndarray:
    """Each ray's distance to the nearest of its `tried` walls (k x rays, -1: none) that
    holds it in its span and that it meets, computed as for any pair (inf: none)."""
    w = np.maximum(tried, 0)
    dx, dy, phi = c.dx[None, :], c.dy[None, :], c.phi[None, :]
    ex, ey = c.ex[w], c.ey[w]
    denom = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = c.num[w] / denom
        u = (c.wx[w] * dy - c.wy[w] * dx) / denom
    held = ((c.lo[w] <= phi) & (phi <= c.hi[w])) | (phi <= c.wrap_hi[w])
    met = (tried >= 0) & held & (denom != 0) & (t > 0) & (u >= 0) & (u <= 1)
    return np.where(met, t, np.inf).min(axis=0)


def _nearest_distance(walls: Walls, c: _Cast) -> np.ndarray:
    """Each wall's distance from q less the culling margin (a lower bound on any computed
    meeting distance), -inf for a wall some ray of its span may meet nearly edge-on: the
    sine at which a ray meets a wall is least at the span's ends, |num| / (|e| |p - q|)
    for the endpoint p farther from q."""
    wx, wy, ex, ey, length = c.wx, c.wy, c.ex, c.ey, walls.length
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip(-(wx * ex + wy * ey) / length**2, 0.0, 1.0)
    dist = np.hypot(wx + s * ex, wy + s * ey)
    farthest = np.maximum(np.hypot(wx, wy), np.hypot(wx + ex, wy + ey))
    steep = (np.abs(c.num) >= CULL_SIN_MIN * length * farthest) & (length > 0)
    return np.where(steep, dist * (1 - CULL_MARGIN) - CULL_MARGIN * (length + 1), -np.inf)


def _beside(seg: np.ndarray) -> np.ndarray:
    """For each entry, the nearest entry >= 0 before it and after it (-1: none), 2 x len."""
    m = len(seg)
    at = np.arange(m)
    left = np.maximum.accumulate(np.where(seg >= 0, at, -1))
    right = np.minimum.accumulate(np.where(seg >= 0, at, m)[::-1])[::-1]
    return np.stack((np.where(left >= 0, seg[left], -1), np.where(right < m, seg[np.minimum(right, m - 1)], -1)))


def _ranges(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The concatenated integer ranges starts[i] .. ends[i] - 1."""
    counts = ends - starts
    offsets = np.repeat(starts - np.concatenate(([0], np.cumsum(counts)[:-1])), counts)
    return np.arange(counts.sum()) + offsets
