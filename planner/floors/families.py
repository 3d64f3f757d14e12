"""Seeded simply connected floors of families nobody tuned the exact search on, for property
tests and benchmarks (tests/planner/test_exact_sound.py, benchmarks/exact_sound.py).

    simple_floor("spiral", 3)       # the same floor for the same family and seed

Families: C and U shapes with long reflex walls, spirals, combs, zig-zag corridors, star-ish
polygons and random orthogonal polygons; all in metres, corridors at least about 1.2 m wide.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box

from planner.floors.floorplan import Floor, checked_floor

FAMILIES = ("c_shape", "spiral", "comb", "zigzag", "starish", "orthogonal")


def simple_floor(family: str, seed: int) -> Floor:
    """One floor of `family`, the same for the same seed (ValueError: the seed gave none)."""
    rng = np.random.default_rng(seed)
    poly = _BUILDERS[family](rng)
    poly = shapely.set_precision(poly, 0.01)
    if poly.geom_type != "Polygon" or poly.interiors or not poly.is_valid or poly.area < 4.0:
        raise ValueError(f"{family} seed {seed}: not one simply connected area")
    return checked_floor(poly.exterior.coords[:-1], name=f"{family}-{seed}")


def _c_shape(rng) -> Polygon:
    """An arc of a ring (C or U), its walls polygonal with jittered vertices: the inner wall is
    a long chain of reflex vertices."""
    r_in = rng.uniform(2.5, 5.0)
    r_out = r_in + rng.uniform(1.5, 3.5)
    span = rng.uniform(math.radians(180), math.radians(300))
    k = int(rng.integers(3, 7))
    a = np.linspace(-span / 2, span / 2, k + 1)
    jitter = rng.uniform(-0.08, 0.08, size=(2, k + 1)) * span / k
    inner = [(r_in * math.cos(t), r_in * math.sin(t)) for t in a + jitter[0]]
    outer = [(r_out * math.cos(t), r_out * math.sin(t)) for t in a + jitter[1]]
    return Polygon(outer + inner[::-1]).buffer(0)


def _corridor(points, width_m: float) -> Polygon:
    return LineString(points).buffer(width_m / 2, cap_style="flat", join_style="mitre", mitre_limit=3.0)


def _spiral(rng) -> Polygon:
    """A square spiral corridor, 1.5 to 2.5 turns."""
    w = rng.uniform(1.2, 1.8)
    gap = w + rng.uniform(0.6, 1.2)
    legs = int(rng.integers(6, 10))
    pts, x, y, step = [(0.0, 0.0)], 0.0, 0.0, gap
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    for k in range(legs):
        if k % 2 == 0 and k:
            step += gap
        dx, dy = dirs[k % 4]
        x, y = x + dx * (step + gap), y + dy * (step + gap)
        pts.append((x, y))
    return _corridor(pts, w)


def _comb(rng) -> Polygon:
    """A corridor with dead-end bays on both sides, of random widths, depths and slants."""
    w = rng.uniform(1.2, 2.0)
    teeth = int(rng.integers(2, 5))
    length = teeth * rng.uniform(2.5, 4.0)
    parts = [box(0, 0, length, w)]
    for k in range(teeth):
        x = (k + 0.5) * length / teeth
        tw = rng.uniform(1.0, 1.6)
        depth = rng.uniform(1.5, 3.5)
        slant = rng.uniform(-1.0, 1.0)
        up = bool(rng.integers(0, 2))
        y0, y1 = (w - 0.05, w + depth) if up else (0.05, -depth)
        parts.append(Polygon([(x - tw / 2, y0), (x + tw / 2, y0), (x + tw / 2 + slant, y1), (x - tw / 2 + slant, y1)]))
    return shapely.union_all(parts)


def _zigzag(rng) -> Polygon:
    """A corridor turning at random angles (60 to 150 degrees) left and right."""
    w = rng.uniform(1.2, 1.8)
    legs = int(rng.integers(3, 6))
    heading = 0.0
    pts = [(0.0, 0.0)]
    for k in range(legs):
        length = rng.uniform(3.0, 5.0)
        x, y = pts[-1]
        pts.append((x + length * math.cos(heading), y + length * math.sin(heading)))
        turn = rng.uniform(math.radians(40), math.radians(110))
        heading += turn if k % 2 == 0 else -turn
    return _corridor(pts, w)


def _starish(rng) -> Polygon:
    """A polygon round a centre with random radii: spikes and notches, often no kernel."""
    n = int(rng.integers(6, 11))
    a = np.linspace(0, 2 * math.pi, n, endpoint=False) + rng.uniform(-0.2, 0.2, n)
    r = np.where(np.arange(n) % 2 == 0, rng.uniform(5.0, 9.0, n), rng.uniform(1.5, 3.5, n))
    return Polygon(np.column_stack([r * np.cos(a), r * np.sin(a)])).buffer(0)


def _orthogonal(rng) -> Polygon:
    """A random walk of grid cells (1.5 to 2.5 m) grown into a room-and-corridor shape."""
    cell = rng.uniform(1.5, 2.5)
    cells = {(0, 0)}
    frontier = [(0, 0)]
    for _ in range(int(rng.integers(6, 14))):
        cx, cy = frontier[int(rng.integers(0, len(frontier)))]
        dx, dy = [(1, 0), (-1, 0), (0, 1), (0, -1)][int(rng.integers(0, 4))]
        c = (cx + dx, cy + dy)
        cells.add(c)
        frontier.append(c)
    return shapely.union_all([box(x * cell, y * cell, (x + 1) * cell, (y + 1) * cell) for x, y in cells])


_BUILDERS = {
    "c_shape": _c_shape,
    "spiral": _spiral,
    "comb": _comb,
    "zigzag": _zigzag,
    "starish": _starish,
    "orthogonal": _orthogonal,
}
