"""Raster cells as polygons in local metres: what the web view draws and `/api/state` gives.

The cells of a mask are exact squares of the verifier's grid: runs of cells along each row,
runs with the same columns in consecutive rows merged into one rectangle, the rectangles
unioned (shapely) into polygons with holes, collinear vertices dropped.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from planner.verifier.raster import Raster

Ring = list[list[float]]


def mask_polygons(raster: Raster, mask: np.ndarray) -> list[Polygon]:
    """The cells of `mask` (over the raster's cells, n + 1 entries) as polygons."""
    grid = np.zeros(raster.index.shape, dtype=bool)
    grid.ravel()[raster.flat[mask[:-1]]] = True
    if not grid.any():
        return []
    rows, cols = raster.index.shape
    padded = np.zeros((rows, cols + 2), dtype=np.int8)
    padded[:, 1:-1] = grid
    step = np.diff(padded, axis=1)
    row, c0 = np.nonzero(step == 1)  # a run of cells [c0, c1) in each row, in row order
    _, c1 = np.nonzero(step == -1)
    order = np.lexsort((row, c1, c0))  # by columns, then row: a rectangle's runs are consecutive
    row, c0, c1 = row[order], c0[order], c1[order]
    starts = np.ones(len(row), dtype=bool)
    starts[1:] = (c0[1:] != c0[:-1]) | (c1[1:] != c1[:-1]) | (row[1:] != row[:-1] + 1)
    first = np.flatnonzero(starts)
    last = np.append(first[1:], len(row)) - 1
    h, x0, y0 = raster.cell_m, raster.x0, raster.y0
    boxes = shapely.box(x0 + c0[first] * h, y0 + row[first] * h, x0 + c1[first] * h, y0 + (row[last] + 1) * h)
    union = shapely.simplify(shapely.union_all(boxes), 0.0)
    return list(union.geoms) if isinstance(union, MultiPolygon) else [union] if isinstance(union, Polygon) else []


def polygon_json(polygon: Polygon, digits: int = 2) -> dict[str, Ring | list[Ring]]:
    """`{"outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}`, rings not closed, in metres."""

    def ring(coords) -> Ring:
        pts = np.round(np.asarray(coords)[:-1, :2], digits)
        return pts.tolist()

    return {"outer": ring(polygon.exterior.coords), "holes": [ring(r.coords) for r in polygon.interiors]}
