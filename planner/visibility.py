"""Exact visibility polygons inside a polygon with holes, by angular ray casting (numpy).

Rays are cast at every wall-vertex angle and just beside it (plus and minus a tiny angle); the nearest wall hit of
each, joined in angular order, is the visibility polygon (up to `ANGLE_EPS_RAD` times the
distance). Viewpoints must lie strictly inside the free space (drones keep a clearance).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import Polygon

ANGLE_EPS_RAD = 1e-7
SEEN_SNAP_M = 1e-7  # views are closed up to this (see `unseen_part`)


@dataclass(frozen=True, eq=False)
class Walls:
    """All wall segments of a free-space polygon, as arrays (start `a`, end `b`)."""

    free: Polygon

    @cached_property
    def a(self) -> np.ndarray:
        return np.concatenate([np.asarray(r.coords)[:-1] for r in self._rings])

    @cached_property
    def b(self) -> np.ndarray:
        return np.concatenate([np.roll(np.asarray(r.coords)[:-1], -1, axis=0) for r in self._rings])

    @property
    def _rings(self):
        return [self.free.exterior, *self.free.interiors]


@dataclass(frozen=True, eq=False)
class WallSegments:
    """Some of a floor's wall segments (start `a`, end `b`): those a viewpoint may see, say."""

    a: np.ndarray
    b: np.ndarray


def ray_hits(walls: Walls | WallSegments, origin: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Distance from `origin` to the nearest wall along each ray angle."""
    return cast_rays(walls, origin, np.stack([np.cos(angles), np.sin(angles)], axis=1))[0]


def cast_rays(walls: Walls | WallSegments, origins: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For rays from `origins` ((2,) or (R, 2)) along unit directions `d` (R, 2): the distance
    to the nearest wall and the index of the wall segment hit (-1 when nothing is hit)."""
    e = walls.b - walls.a  # (M, 2)
    w = walls.a[None, :, :] - np.atleast_2d(origins)[:, None, :]  # (R or 1, M, 2)
    # origin + t d = a + u e  ->  t = cross(w, e) / cross(d, e), u = cross(w, d) / cross(d, e)
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (R, M)
    t_num = w[:, :, 0] * e[None, :, 1] - w[:, :, 1] * e[None, :, 0]
    u_num = w[:, :, 0] * d[:, None, 1] - w[:, :, 1] * d[:, None, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = t_num / den
        u = u_num / den
    ok = (np.abs(den) > 1e-15) & (t > 1e-12) & (u >= -1e-12) & (u <= 1 + 1e-12)
    t = np.where(ok, t, np.inf)
    edge = t.argmin(axis=1)
    dist = t[np.arange(len(t)), edge]
    return dist, np.where(np.isfinite(dist), edge, -1)


def _visibility_points(walls: Walls | WallSegments, viewpoint) -> np.ndarray:
    p = np.asarray(viewpoint, float)
    rel = walls.a - p
    base = np.arctan2(rel[:, 1], rel[:, 0])
    angles = np.sort(np.concatenate([base - ANGLE_EPS_RAD, base, base + ANGLE_EPS_RAD]))
    dist = ray_hits(walls, p, angles)
    if not np.all(np.isfinite(dist)):
        raise ValueError(f"viewpoint {tuple(p)} is not inside the free space")
    return p + dist[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def visibility_polygon(walls: Walls | WallSegments, viewpoint: tuple[float, float]) -> Polygon:
    """The region of `walls.free` seen from `viewpoint` (which must be inside it); with
    `WallSegments`, the region those walls leave in sight."""
    poly = Polygon(_visibility_points(walls, viewpoint))
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
        polys = [g for g in getattr(poly, "geoms", [poly]) if g.geom_type == "Polygon"]
        poly = max(polys, key=lambda g: g.area)
    return poly


def unseen_part(region: Polygon, views) -> Polygon:
    """`region` minus the `views`, each grown by `SEEN_SNAP_M`: ray hits along a wall carry
    float error, and without the snap what is left holds zero-width slivers along walls that
    join shadows which are apart."""
    views = list(views)
    if not views:
        return region
    return region.difference(shapely.union_all(views).buffer(SEEN_SNAP_M, quad_segs=1))


def visible_area(walls: Walls, viewpoint: tuple[float, float]) -> float:
    """Area of the visibility polygon (shoelace over the ray hits, no polygon built)."""
    pts = _visibility_points(walls, viewpoint)
    x, y = pts[:, 0], pts[:, 1]
    return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2)


def sees(free: Polygon, a, b) -> bool:
    """True when the straight segment from `a` to `b` lies in `free` (walls block sight)."""
    return bool(free.covers(shapely.LineString([a, b])))
