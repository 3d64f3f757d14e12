"""The free space as a grid of cells whose adjacency respects walls.

A cell belongs to the free space when its centre lies in the interior of the polygon.
Two of the 8 neighbouring cells are linked only when the segment joining their centres
lies in the free space, so contamination never crosses a wall, however thin.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.verifier.errors import VerifierInputError

# Aim for about this many cells; the cell size stays within the bounds below.
TARGET_CELLS = 25_000
MIN_CELL_M = 0.05
MAX_CELL_M = 0.25
# Grid cells over the bounding box, at most: keeps memory bounded (about 40 bytes a cell).
MAX_CELLS = 2_000_000
# The grid is shifted by these fractions of a cell, different in x and y: walls through round
# coordinates, axis-parallel or at 45 degrees (or slopes 2, 1/2), then never pass exactly
# through cell centres, where seen or not is a tie.
GRID_SHIFT_X, GRID_SHIFT_Y = 0.0123, 0.0371

# The 8 neighbour offsets (row, column); opposite directions are 7 - k apart.
_OFFSETS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def auto_cell_m(polygon: Polygon) -> float:
    """About TARGET_CELLS free cells, clamped to [MIN_CELL_M, MAX_CELL_M], then coarser if
    the grid over the bounding box would exceed MAX_CELLS."""
    size = min(MAX_CELL_M, max(MIN_CELL_M, math.sqrt(polygon.area / TARGET_CELLS)))
    xmin, ymin, xmax, ymax = polygon.bounds
    size = max(size, 1.01 * math.sqrt((xmax - xmin) * (ymax - ymin) / MAX_CELLS))
    return math.ceil(size * 1000) / 1000  # whole millimetres


@dataclass(frozen=True, eq=False)
class Raster:
    """Free cells of a grid: centres `x`, `y` (m) and a neighbour table.

    The grid has `rows` x `cols` square cells of side `cell_m`, cell (r, c) centred at
    (x0 + (c + 0.5) cell_m, y0 + (r + 0.5) cell_m); `index[r, c]` numbers the free cells
    0..n-1 and holds the sentinel n elsewhere; `flat[i]` is cell i's r * cols + c. `neighbours[i]` holds the
    cells linked to cell i, padded with n. Masks over cells have n + 1 entries, the last one False.
    """

    cell_m: float
    x0: float
    y0: float
    index: np.ndarray
    flat: np.ndarray
    x: np.ndarray
    y: np.ndarray
    neighbours: np.ndarray

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def cell_area_m2(self) -> float:
        return self.cell_m * self.cell_m

    def polygon_block(self, ring: np.ndarray) -> GridBlock:
        """The grid cells whose centre lies inside the closed ring (k + 1, 2), free or not.

        Scanline parity over the ring's bounding box: each edge toggles, in every grid
        column it crosses (half-open in x), the cells whose centre is above the crossing.
        """
        h = self.cell_m
        rows, cols = self.index.shape
        fx = (ring[:, 0] - self.x0) / h - 0.5  # in units of cells, 0 at column 0's centre
        fy = (ring[:, 1] - self.y0) / h - 0.5
        r_lo = max(0, math.ceil(fy.min()))
        r_hi = min(rows - 1, math.floor(fy.max()))
        c_lo = max(0, math.ceil(fx.min()))
        c_hi = min(cols - 1, math.floor(fx.max()))
        if r_lo > r_hi or c_lo > c_hi:
            return GridBlock(0, 0, np.zeros((0, 0), dtype=bool))
        x0, x1 = fx[:-1], fx[1:]
        y0, y1 = fy[:-1], fy[1:]
        first = np.ceil(np.minimum(x0, x1)).astype(np.int64)  # columns with lo <= col < hi
        count = np.maximum(0, np.ceil(np.maximum(x0, x1)).astype(np.int64) - first)
        edge = np.repeat(np.arange(len(count)), count)
        col = first[edge] + np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count)
        keep = (col >= c_lo) & (col <= c_hi)
        edge, col = edge[keep], col[keep]
        cross = y0[edge] + (col - x0[edge]) * (y1[edge] - y0[edge]) / (x1[edge] - x0[edge])
        width, height = c_hi - c_lo + 1, r_hi - r_lo + 2
        row = np.clip(np.ceil(cross).astype(np.int64) - r_lo, 0, height - 1)
        toggles = np.bincount(row * width + (col - c_lo), minlength=height * width).astype(np.uint8)
        inside = np.bitwise_xor.accumulate(toggles.reshape(height, width), axis=0)[:-1] & 1
        return GridBlock(r_lo, c_lo, inside.view(bool))

    def block_centres(self, block: GridBlock) -> tuple[np.ndarray, np.ndarray]:
        """x of the block's columns (1, w) and y of its rows (h, 1), to broadcast."""
        rows, cols = block.mask.shape
        x = self.x0 + (block.col + np.arange(cols) + 0.5) * self.cell_m
        y = self.y0 + (block.row + np.arange(rows) + 0.5) * self.cell_m
        return x[None, :], y[:, None]

    def cells_mask(self, blocks: Iterable[GridBlock]) -> np.ndarray:
        """Mask over the free cells (n + 1 entries) of the union of `blocks`."""
        grid = np.zeros(self.index.shape, dtype=bool)
        for b in blocks:
            h, w = b.mask.shape
            grid[b.row : b.row + h, b.col : b.col + w] |= b.mask
        out = np.empty(self.n + 1, dtype=bool)
        out[:-1] = grid.ravel()[self.flat]
        out[-1] = False
        return out


@dataclass(frozen=True, eq=False)
class GridBlock:
    """A window of the grid: `mask[i, j]` is grid cell (row + i, col + j)."""

    row: int
    col: int
    mask: np.ndarray


def build_raster(polygon: Polygon, cell_m: float) -> Raster:
    """Rasterise `polygon` with square cells of side `cell_m` (m)."""
    xmin, ymin, xmax, ymax = polygon.bounds
    xmin, ymin = xmin - GRID_SHIFT_X * cell_m, ymin - GRID_SHIFT_Y * cell_m
    cols = math.ceil((xmax - xmin) / cell_m)
    rows = math.ceil((ymax - ymin) / cell_m)
    if rows * cols > MAX_CELLS:
        raise VerifierInputError(
            f"cell size {cell_m} m gives {rows * cols} grid cells over the floor's bounding box "
            f"(limit {MAX_CELLS}); use a larger cell"
        )
    xs = xmin + (np.arange(cols) + 0.5) * cell_m
    ys = ymin + (np.arange(rows) + 0.5) * cell_m
    gx, gy = np.meshgrid(xs, ys)
    inside = shapely.contains_xy(polygon, gx, gy)
    n = int(inside.sum())
    index = np.full((rows + 2, cols + 2), n, dtype=np.int32)  # padded with the sentinel
    index[1:-1, 1:-1][inside] = np.arange(n, dtype=np.int32)
    rr, cc = np.nonzero(inside)
    neighbours = np.empty((n, 8), dtype=np.int32)
    for k, (dr, dc) in enumerate(_OFFSETS):
        neighbours[:, k] = index[rr + 1 + dr, cc + 1 + dc]
    # Only links touching a cell near a wall can cross one; test those exactly.
    near = np.append(_near_boundary(polygon, xmin, ymin, cell_m, rows, cols)[rr, cc], False)
    x = gx[rr, cc]
    y = gy[rr, cc]
    for k in range(4, 8):  # each link once, then mirrored
        other = neighbours[:, k].copy()
        cand = np.flatnonzero((other < n) & (near[:-1] | near[other]))
        if cand.size == 0:
            continue
        j = other[cand]
        ends = np.stack((np.column_stack((x[cand], y[cand])), np.column_stack((x[j], y[j]))), axis=1)
        cut = cand[~shapely.covers(polygon, shapely.linestrings(ends))]
        neighbours[cut, k] = n
        neighbours[other[cut], 7 - k] = n
    index = np.ascontiguousarray(index[1:-1, 1:-1])
    flat = rr * cols + cc
    for arr in (index, flat, x, y, neighbours):
        arr.setflags(write=False)
    return Raster(cell_m=cell_m, x0=xmin, y0=ymin, index=index, flat=flat, x=x, y=y, neighbours=neighbours)


def _near_boundary(polygon: Polygon, xmin: float, ymin: float, cell_m: float, rows: int, cols: int) -> np.ndarray:
    """Grid cells (rows x cols) within one cell of the polygon boundary."""
    a, b = wall_segments(polygon)
    steps = np.maximum(1, np.ceil(np.hypot(*(b - a).T) / (0.25 * cell_m)).astype(np.int64))
    seg = np.repeat(np.arange(len(a)), steps + 1)
    start = np.concatenate(([0], np.cumsum(steps + 1)[:-1]))
    s = (np.arange(len(seg)) - start[seg]) / steps[seg]
    p = a[seg] + s[:, None] * (b[seg] - a[seg])
    c = np.floor((p[:, 0] - xmin) / cell_m).astype(np.int64)
    r = np.floor((p[:, 1] - ymin) / cell_m).astype(np.int64)
    mask = np.zeros((rows, cols), dtype=bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            mask[np.clip(r + dr, 0, rows - 1), np.clip(c + dc, 0, cols - 1)] = True
    return mask


def wall_segments(polygon: Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Every boundary edge (outer ring and holes) as start and end points, two (m, 2) arrays."""
    starts, ends = [], []
    for ring in (polygon.exterior, *polygon.interiors):
        pts = np.asarray(ring.coords)[:, :2]
        starts.append(pts[:-1])
        ends.append(pts[1:])
    return np.concatenate(starts), np.concatenate(ends)
