"""Robust views: what a drone surely sees when it may be anywhere within its position error.

The model. A plan puts a drone at nominal positions (waypoints, guard posts, every point of
every leg); the drone is really anywhere in the flyable space within `error_m` (M) of the
nominal position of the moment (an autopilot's acceptance radius, an indoor position
estimate's drift). A point x counts as seen only if it is seen from every such position (and
within the sensor range R of each). Point plans are M = 0.

Positions. Nominal positions keep at least R + `NOMINAL_MARGIN_M` from every wall, R = M /
cos(pi / SIDES) the circumradius of P below (the planner flies in the free space eroded by
max(clearance, R + margin)), so the disk D(q, M) and the tube of radius M round every leg lie
strictly inside the free space F, and no wall cuts P at a nominal position. (A P cut by both
walls of a corner hugs them: it hides both sides of the corner, and the two shadows meet at
its vertex across a seen wedge of nearly a half-turn, which a raster check may cross. A floor
without a reflex vertex has no such corner: there nominal positions keep M + margin.)

A polygon round the disk. P(q) is the regular `SIDES`-gon circumscribing D(q, M), cut by the
half-plane {y : (y - n_s) . u_s >= `DELTA_M`} of every wall segment s that comes within its
circumradius (n_s the point of s nearest q, u_s the unit vector from n_s to q). Each such
half-plane holds D(q, M) (|q - n_s| > M + DELTA_M) and keeps s outside, so P is convex, holds
every position the drone may take at q, and lies in F, DELTA_M from the walls it was cut by.

Seeing from all of a convex set. For x outside P, conv(P + x) is the union of the segments
from P to x, so x is seen from all of P iff conv(P + x) is wall-free. Its boundary is part of
P's boundary (free) and the two segments from x to the tangent vertices of P: free when x is
seen from every vertex of P. An obstacle that meets the hull's interior without crossing its
free boundary lies wholly inside it; the outer wall is unbounded, so only a hole can: x is
robustly seen iff x is seen from every vertex of P and no hole h lies in conv(P + x). A vertex
w of h lies in conv(P + x) iff x lies in the cone {w + t (w - k) : k in P, t >= 0}
(`hole_cone`), and then h, which cannot cross the hull's boundary, lies wholly inside. So

    robust view(q) = (intersection of the views from P's vertices) less one cone per hole,

with each vertex's view clipped to its range polygon when a range is set (the distance to x is
convex, so x within R of every vertex of P is within R of all of P). The result is the exact
set seen from all of P: a subset of what the drone surely sees.

A step. Over a straight step from q to q' with robust views at both ends, an arbitrarily fast
evader can reach any point unseen at q or at q' (the shadow-union rule) provided every x seen
robustly from both ends is seen from every position the drone takes on the way. A position at
nominal s lies in the tube T = conv(D(q, M) + D(q', M)), which is in F. conv(T + x) is bounded
by parts of T's boundary (free) and the segments from x to its tangent points on D(q, M) or
D(q', M) (free: x is seen from all of P(q) and P(q')). So, as for points, only a hole lying
wholly inside conv(T + x) can hide x, and that needs every hull vertex c of the hole in
conv(T + x): x in the intersection over c of the cones from T through c (`step_danger`,
computed with conv(P(q) + P(q')), which holds T: a superset, so conservative). A step whose
danger zones, outside both shadows, are empty is sound (`planner.search.moves.step_sound`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.errors import PositionErrorError
from planner.geometry.visibility import Walls, WallSegments, in_range, visibility_polygon

# P is the verifier's polygon (`planner.verifier.robust_views`: an 8-gon, its corners 8 % of M
# beyond the disk, cut alike): what the planner counts seen from all of P the verifier counts
# seen too. Views from two polygons that both hold the disk can differ by square metres where a
# sight line grazes a wall: with a 12-gon, 9 of 60 seeded simply connected floors' plans at
# M = 0.3 failed verification (benchmarks/exact_sound.py).
SIDES = 8
DELTA_M = 1e-6  # P keeps this far from the walls it is cut by
NOMINAL_MARGIN_M = 0.002  # nominal positions keep P's circumradius + this from the walls
MAX_FAN_STEP_RAD = math.pi / 6  # a cone is drawn as a fan of sectors no wider than this
_UNIT = np.stack(
    [np.cos(np.arange(SIDES) * 2 * math.pi / SIDES), np.sin(np.arange(SIDES) * 2 * math.pi / SIDES)], axis=1
) / math.cos(math.pi / SIDES)


def nominal_clearance_m(clearance_m: float, error_m: float, reflex: bool = True) -> float:
    """How far from the walls nominal positions must stay: the drone's own clearance, and P's
    circumradius plus `NOMINAL_MARGIN_M` (see the module doc); on a floor without a reflex
    vertex (`reflex` False), where no corner hides anything, M plus the margin."""
    if error_m <= 0.0:
        return clearance_m
    return max(clearance_m, (corner_reach_m(error_m) if reflex else error_m) + NOMINAL_MARGIN_M)


def error_polygon(walls: Walls | WallSegments, q: Sequence[float], error_m: float) -> np.ndarray:
    """The vertices (k x 2, counter-clockwise) of P(q): a convex polygon in the free space that
    holds every position within `error_m` of `q` (see the module doc)."""
    p = np.asarray(q, float)
    poly = p + error_m * _UNIT
    a, e = walls.a, walls.e
    w = p - a
    t = np.clip(np.einsum("ij,ij->i", w, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-300), 0.0, 1.0)
    nearest = a + t[:, None] * e
    off = p - nearest
    d = np.hypot(off[:, 0], off[:, 1])
    if d.size and d.min() <= error_m + DELTA_M:
        k = int(d.argmin())
        raise PositionErrorError(
            f"({p[0]:.3f}, {p[1]:.3f}) is {d[k]:.3f} m from a wall: its {error_m:g} m error disk leaves the free space"
        )
    for s in np.flatnonzero(d <= error_m / math.cos(math.pi / SIDES)):
        poly = _clip(poly, nearest[s], off[s] / d[s], DELTA_M)
    return poly


def _clip(poly: np.ndarray, n: np.ndarray, u: np.ndarray, delta: float) -> np.ndarray:
    """The convex polygon `poly` cut to {y : (y - n) . u >= delta} (one Sutherland-Hodgman pass)."""
    s = (poly - n) @ u - delta
    out = []
    for i in range(len(poly)):
        j = (i + 1) % len(poly)
        if s[i] >= 0:
            out.append(poly[i])
        if (s[i] >= 0) != (s[j] >= 0):
            out.append(poly[i] + (s[i] / (s[i] - s[j])) * (poly[j] - poly[i]))
    return np.asarray(out)


def hole_cone(corners: np.ndarray, w: np.ndarray, reach_m: float) -> Polygon:
    """{w + t (w - k) : k in conv(corners), t >= 0} within `reach_m` of w (w outside the hull)."""
    d = w - corners
    return _fan(w, np.arctan2(d[:, 1], d[:, 0]), math.atan2(float(d[:, 1].sum()), float(d[:, 0].sum())), reach_m)


def _tube_cone(c: np.ndarray, ends: np.ndarray, error_m: float, reach_m: float) -> Polygon | None:
    """{c + t (c - y) : y in T, t >= 0} within `reach_m`, T the tube of radius `error_m` round
    the segment `ends` (2 x 2); None when c is in T. T is convex and its boundary is two arcs
    of the end disks and two straight sides, so its tangents from c touch the end disks: the
    cone lies between the extreme tangents to the two disks."""
    d = c - ends
    dist = np.hypot(d[:, 0], d[:, 1])
    seg = ends[1] - ends[0]
    length2 = float(seg @ seg)
    t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, float((c - ends[0]) @ seg) / length2))
    if float(np.hypot(*(c - ends[0] - t * seg))) <= error_m:
        return None
    ang = np.arctan2(d[:, 1], d[:, 0])
    half = np.arcsin(np.clip(error_m / dist, 0.0, 1.0))
    mid = math.atan2(float(d[:, 1].sum()), float(d[:, 0].sum()))
    return _fan(c, np.concatenate([ang - half, ang + half]), mid, reach_m)


def _fan(apex: np.ndarray, angles: np.ndarray, mid: float, reach_m: float) -> Polygon:
    """The cone from `apex` spanning `angles` (an arc of less than pi round `mid`), drawn as a
    fan whose outer edges lie `reach_m` or more from the apex."""
    rel = (angles - mid + math.pi) % (2 * math.pi) - math.pi
    lo, hi = float(rel.min()), float(rel.max())
    steps = max(1, math.ceil((hi - lo) / MAX_FAN_STEP_RAD))
    fan = mid + np.linspace(lo, hi, steps + 1)
    r = reach_m / math.cos((hi - lo) / steps / 2)
    return Polygon(np.vstack([apex, apex + r * np.stack([np.cos(fan), np.sin(fan)], axis=1)]))


def corner_reach_m(error_m: float) -> float:
    """How far a corner of P may be from its nominal position (P's circumradius)."""
    return error_m / math.cos(math.pi / SIDES) + 1e-9


def robust_view(
    q: tuple[float, float],
    walls: Walls | WallSegments,
    window_a: np.ndarray,
    window_b: np.ndarray,
    range_m: float | None,
    corner_reach: float,
    corners: np.ndarray,
    hole_points: np.ndarray,
    reach_m: float,
) -> Polygon:
    """What is seen from every point of P = conv(`corners`) round `q` (see the module doc).

    P's points all see q's star-shaped robust view R, so R is what q sees when, besides the
    `walls`, every window of a gap seen from a corner (`window_a` to `window_b`: from the gap's
    vertex away from the corner, up to the wall it meets) is opaque: a point x that q sees but
    a corner v does not has a wall vertex w that the sight line from v to some point y of
    [q, x] grazes first, and [q, x] crosses w's window from v at y. Less one cone per hole
    (`hole_cone` of one vertex of each, `hole_points`, within `reach_m`), and with a range R
    kept within R - `corner_reach` of q (then within R of every corner). Windows cross one
    another, so rays are cast through their crossings too (`crossings`)."""
    sight = WallSegments(np.concatenate([walls.a, window_a]), np.concatenate([walls.b, window_b]))
    seen = visibility_polygon(sight, q, None, distinct=True, through=crossings(window_a, window_b))
    if range_m is not None:
        if range_m <= corner_reach:
            return Polygon()
        seen = in_range(seen, q, range_m - corner_reach)
    if len(hole_points):
        cones = [hole_cone(corners, w, reach_m) for w in hole_points]
        meet = [c for c in cones if c.intersects(seen)]
        if meet:
            seen = seen.difference(shapely.union_all(meet))
    return _largest(seen)


def fan_sides(vertex: np.ndarray, u: np.ndarray, wall: np.ndarray) -> np.ndarray:
    """Which windows `robust_view` needs, of windows from wall vertices `vertex` along unit
    directions `u` (away from corners of one error polygon P), each up to the wall `wall` it
    meets (-1: none): all but those inside a run, in angle round their vertex, ending on one wall.

    The windows at a vertex w point into the cone C = {t (w - k) : k in P, t >= 0}, which is
    pointed (w is outside P), and q, in P, lies in w - C, apart from w + C but for w. Take a run
    of windows [w, e_a], ..., [w, e_b] (in angle) whose ends all lie on one wall s: the fan
    polygon F = (w, e_a, ..., e_b) lies in w + C and is bounded by its two outer windows and
    its chain e_a ... e_b, which lies on s. A sight line from q that meets a window of the run
    enters F from outside, so it first meets F's boundary: an outer window, or the wall s.
    Keeping the outer two windows of every run blocks what all of them block, so the robust
    view is the same."""
    keep = np.ones(len(vertex), dtype=bool)
    if len(vertex) < 3:
        return keep
    groups, g = np.unique(vertex, return_inverse=True)
    mid = np.zeros((len(groups), 2))
    np.add.at(mid, g, u)
    m = mid[g]
    angle = np.arctan2(m[:, 0] * u[:, 1] - m[:, 1] * u[:, 0], m[:, 0] * u[:, 0] + m[:, 1] * u[:, 1])
    order = np.lexsort((angle, g))
    gs, ws = g[order], wall[order]
    same = (gs[1:] == gs[:-1]) & (ws[1:] == ws[:-1]) & (ws[1:] >= 0)  # sorted window i+1 continues i's run
    inner = np.zeros(len(order), dtype=bool)
    inner[1:-1] = same[:-1] & same[1:]
    keep[order[inner]] = False
    return keep


def crossings(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Where the segments from `a` to `b` (n x 2 each) cross one another inside both (m x 2)."""
    e = b - a
    den = e[:, None, 0] * e[None, :, 1] - e[:, None, 1] * e[None, :, 0]  # cross(e_i, e_j)
    w = a[None, :, :] - a[:, None, :]  # a_j - a_i
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den  # along segment i
        s = (w[..., 0] * e[:, None, 1] - w[..., 1] * e[:, None, 0]) / den  # along segment j
    i, j = np.nonzero(np.triu((np.abs(den) > 1e-15) & (t > 0) & (t < 1) & (s > 0) & (s < 1), 1))
    return a[i] + t[i, j, None] * e[i]


def step_danger(ends: np.ndarray, error_m: float, hulls: Sequence[np.ndarray], reach_m: float) -> list[Polygon]:
    """Per hole (the corners of its convex hull) that could lie wholly inside conv(T + x) for
    some x, T the tube of radius `error_m` round the step `ends` (2 x 2): the region of such x
    (the intersection over the hull's corners of their cones from T), within `reach_m`."""
    out = []
    for hull in hulls:
        zone: Polygon | None = None
        for c in hull:
            cone = _tube_cone(c, ends, error_m, reach_m)
            if cone is None:
                raise PositionErrorError(f"the step {ends.tolist()} passes within {error_m:g} m of a hole")
            zone = cone if zone is None else zone.intersection(cone)
            if zone.is_empty:
                break
        if zone is not None and not zone.is_empty and zone.area > 0.0:
            out.append(zone)
    return out


def _largest(geom) -> Polygon:
    """The largest polygon of `geom` (a subset: what is left out is counted unseen)."""
    if geom.geom_type == "Polygon":
        return geom if geom.is_valid else _largest(shapely.make_valid(geom))
    polys = [g for g in getattr(geom, "geoms", []) if g.geom_type == "Polygon" and g.area > 0]
    if not polys:
        polys = [
            g for part in getattr(geom, "geoms", []) for g in getattr(part, "geoms", []) if g.geom_type == "Polygon"
        ]
    return max(polys, key=lambda g: g.area) if polys else Polygon()
