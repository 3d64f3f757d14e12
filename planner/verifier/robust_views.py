"""Views that hold wherever a drone may be: anywhere flyable within its position error M.

The model. A drone the plan puts at q may be anywhere in K = the flyable points within M of
q (flyable: at least the plan's clearance c from every wall). A cell centre x counts as seen
only if it is seen from every point of K (and lies within the sensor range R of every point
of K when a range is set). The check is conservative: K is replaced by a convex polygon P
that contains it, and x counts as seen only if it is seen from all of P.

The polygon P. Take the regular SIDES-gon circumscribing the disk D(q, M) (circumradius
M / cos(pi / SIDES)), intersected, for every wall segment s within that circumradius of q,
with the half-plane H_s = {y : (y - n_s).u_s >= DELTA_M}, n_s the point of s nearest q and
u_s = unit(q - n_s), d_s = |q - n_s|.

- P contains K when d_s^2 - 2 d_s DELTA_M >= M^2 - c^2 for every s (`min_wall_distance_m`
  is the least such d; it holds for every d_s when M <= c). K lies in D(q, M), which lies in
  the polygon. A point y = q + v of D (|v| <= M) cut off by H_s has d_s + v.u_s < DELTA_M,
  so |y - n_s|^2 = d_s^2 + 2 d_s v.u_s + |v|^2 < M^2 - d_s^2 + 2 d_s DELTA_M <= c^2: y is
  within c of a wall, not flyable.
- P is convex, holds q (d_s >= DELTA_M) and lies DELTA_M or more from every wall: a wall
  farther than the circumradius does not reach the polygon, and the segment s lies in
  {y : (y - n_s).u_s <= 0} (n_s is its point nearest q). So P is in the free space.

Seen from all of P. Then x is seen from every point of P iff the hull C = conv(P + x) is
wall-free (every sight line from P to x lies in C, and every point of C lies on one). C is
wall-free iff
  (a) x is seen from every vertex of P: C's boundary is part of P's boundary (free) and the
      two tangent segments from x to vertices of P (free iff those vertices see x); and
  (b) no hole (an obstacle island) lies inside C. An obstacle meeting C's interior but not
      its free boundary lies wholly inside C, being connected; the outer wall's obstacle is
      unbounded, so only a hole can. A hole h is inside C iff one chosen vertex w_h of it is
      in C, and w_h (on a wall, so not in P) is in C iff x = w_h + lam (w_h - k) for some k
      in P and lam >= 0: x lies in the cone at apex w_h between the directions w_h - k of
      the two vertices k of P extreme seen from w_h (`_cone_mask`).
Only holes with a wall that the first vertex v of P sees need (b): if a hole lies in C,
the first obstacle met along the segment from v (in C) to a point of that hole in C, at an
angle through no wall vertex, lies on a hole in C, and is where v's view ends.
With a range R: x within R of every vertex of P is within R of all of P (the distance to x
is convex). So the cells seen are those every vertex of P sees (the exact per-cell views
of `visibility.visible_block`), less those in the hole cones; (a) and (b) make that exactly
the cells seen from all of P, so the only approximation is P for K.

Along legs (the sweep's steps). Between samples s and s' (|s' - s| = l <= step_m) the sweep
keeps clear only the cells seen at both. A drone there is at some flyable p within M of a
point s_t = s + t (s' - s) of the step. It lies on the step translated by e = p - s_t, from
p0 = s + e to p1 = s' + e, whose ends are within M of s and s'. If p0 were cut from P(s) by
some H_w, then as above |p0 - n_w| < c' with c' the clearance the condition used, so
|p - n_w| < c' + t l: with c' = c - step_m that is below c, and p would not be flyable. So
p0 is in P(s), and p1 in P(s') alike (the condition is checked at c - step_m along legs and
at waypoints, `min_wall_distance_m(M, c - step_m)`). x seen at both samples is then seen
from p0 and p1 and so from p, by the point rule the sweep uses between samples (with its
proviso, a step being at most a cell long: no hole inside the triangle of the translated
step and x).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner.verifier.raster import GridBlock, Raster
from planner.verifier.visibility import Guess, Walls, visible_block

SIDES = 8  # of the polygon circumscribing the error disk
DELTA_M = 1e-6  # P keeps this far from every wall
_NONE = GridBlock(0, 0, np.zeros((0, 0), dtype=bool))


@dataclass(frozen=True)
class Sight:
    """How a drone's view is taken: the sensor range (None: unlimited) and the position error
    M (0: from the point itself)."""

    range_m: float | None = None
    error_m: float = 0.0


def min_wall_distance_m(error_m: float, clearance_m: float) -> float:
    """The least distance d from the walls at which d^2 - 2 d DELTA_M >= M^2 - c^2 (and d >=
    DELTA_M): a nominal position nearer a wall may have flyable positions outside P."""
    return DELTA_M + math.sqrt(max(0.0, DELTA_M**2 + error_m**2 - clearance_m**2))


def error_polygon(walls: Walls, q: tuple[float, float], error_m: float) -> np.ndarray:
    """P's vertices (k, 2), counter-clockwise: the SIDES-gon circumscribing D(q, error_m)
    cut by the half-planes H_s of the walls within its circumradius."""
    radius = error_m / math.cos(math.pi / SIDES)
    angles = 2 * math.pi * np.arange(SIDES) / SIDES
    poly = np.column_stack((q[0] + radius * np.cos(angles), q[1] + radius * np.sin(angles)))
    wx, wy = q[0] - walls.a[:, 0], q[1] - walls.a[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip((wx * walls.ex + wy * walls.ey) / walls.length**2, 0.0, 1.0)
    s = np.nan_to_num(s)
    nx, ny = walls.a[:, 0] + s * walls.ex, walls.a[:, 1] + s * walls.ey
    d = np.hypot(q[0] - nx, q[1] - ny)
    for i in np.flatnonzero(d <= radius):
        if d[i] == 0:
            return np.zeros((0, 2))
        u = np.array([q[0] - nx[i], q[1] - ny[i]]) / d[i]
        poly = _clip(poly, np.array([nx[i], ny[i]]), u)
        if len(poly) < 3:
            return np.zeros((0, 2))
    return poly


def _clip(poly: np.ndarray, origin: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The convex polygon `poly` cut to {y : (y - origin).u >= DELTA_M} (Sutherland-Hodgman)."""
    f = (poly - origin) @ u - DELTA_M
    nxt = np.roll(np.arange(len(poly)), -1)
    out: list[np.ndarray] = []
    for i, j in enumerate(nxt):
        if f[i] >= 0:
            out.append(poly[i])
        if (f[i] >= 0) != (f[j] >= 0):
            out.append(poly[i] + (poly[j] - poly[i]) * (f[i] / (f[i] - f[j])))
    return np.array(out).reshape(-1, 2)


def robust_block(
    raster: Raster,
    walls: Walls,
    q: tuple[float, float],
    sight: Sight,
    guesses: Sequence[Guess | None] = (),
) -> tuple[GridBlock, list[Guess | None]]:
    """The grid cells whose centre is seen from every point of P (within the range when set),
    and the guesses for the next views (one per vertex slot; they only make it faster). At
    error 0, the view from q itself."""
    if sight.error_m == 0:
        block, guess = visible_block(raster, walls, q, sight.range_m, guesses[0] if guesses else None)
        return block, [guess]
    poly = error_polygon(walls, q, sight.error_m)
    if len(poly) == 0:
        return _NONE, list(guesses)
    blocks: list[GridBlock] = []
    out: list[Guess | None] = []
    for k, v in enumerate(poly):
        block, guess = visible_block(
            raster, walls, (float(v[0]), float(v[1])), sight.range_m, guesses[k] if k < len(guesses) else None
        )
        blocks.append(block)
        out.append(guess)
    block = _intersection(blocks)
    met = out[0].after if out[0] is not None else np.zeros(0, dtype=np.int64)
    holes = np.unique(walls.hole[met[met >= 0]])
    holes = holes[holes >= 0]
    if holes.size and block.mask.any():
        x, y = raster.block_centres(block)
        block = GridBlock(block.row, block.col, block.mask & ~_cone_mask(poly, walls.hole_vertex[holes], x, y))
    return block, out


def _intersection(blocks: list[GridBlock]) -> GridBlock:
    """The cells in every block, as one window."""
    r0 = max(b.row for b in blocks)
    c0 = max(b.col for b in blocks)
    r1 = min(b.row + b.mask.shape[0] for b in blocks)
    c1 = min(b.col + b.mask.shape[1] for b in blocks)
    if r0 >= r1 or c0 >= c1:
        return _NONE
    mask = np.ones((r1 - r0, c1 - c0), dtype=bool)
    for b in blocks:
        mask &= b.mask[r0 - b.row : r1 - b.row, c0 - b.col : c1 - b.col]
    return GridBlock(r0, c0, mask)


def _cone_mask(poly: np.ndarray, apexes: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Cells (x (1, w), y (h, 1)) in any cone {w + lam (w - k) : k in P, lam >= 0}, one per
    apex w (not in P), boundary included: those whose hull with P holds w."""
    out = np.zeros(np.broadcast_shapes(x.shape, y.shape), dtype=bool)
    centre = poly.mean(axis=0)  # inside P
    for w in apexes:
        d0 = w - centre
        dirs = w - poly  # each w - k, within less than a half-turn of d0
        rel = np.arctan2(d0[0] * dirs[:, 1] - d0[1] * dirs[:, 0], dirs @ d0)
        lo, hi = dirs[np.argmin(rel)], dirs[np.argmax(rel)]
        rx, ry = x - w[0], y - w[1]
        out |= (lo[0] * ry - lo[1] * rx >= 0) & (rx * hi[1] - ry * hi[0] >= 0)
    return out
