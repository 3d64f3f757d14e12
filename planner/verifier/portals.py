"""Portal cells: the landings of a connector (stairs, a lift) joined through cells that are
never seen and hold no contamination of their own (`contamination.Sweep`'s `portals`).

A connector's landing cells, on every level it joins, are linked to a tree of portal cells
(at most `FAN` children each), so whatever is unseen of one landing is linked to whatever is
unseen of every other within a step, however large the landings: the evader passes between
levels out of every drone's sight and in no time. Groups that share a cell are joined first.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from planner.verifier.raster import Raster

FAN = 8  # children of a portal cell; its parent takes the table's last column


def with_portals(raster: Raster, groups: Sequence[np.ndarray]) -> tuple[Raster, np.ndarray]:
    """`raster` with one more neighbour column and, for each group of cells (index arrays), a
    tree of portal cells joining them; and the mask (n + 1 entries) of the portal cells."""
    groups = _merged([np.unique(g) for g in groups if len(g)], raster.n)
    n = raster.n
    rows: list[list[int]] = []  # the portal cells' links, local indices resolved below
    owner = np.full(n, -1, dtype=np.int64)  # each grid cell's parent portal cell
    first: list[int] = []  # a grid cell of each portal cell's group (its flat and coordinates)
    for cells in groups:
        level: list[int] = [int(c) for c in cells]
        is_cell = True
        while True:
            parents = []
            for k in range(0, len(level), FAN):
                hub = n + len(rows)
                kids = level[k : k + FAN]
                rows.append(kids + [-1] * (FAN - len(kids)) + [-1])
                first.append(int(cells[0]))
                for c in kids:
                    if is_cell:
                        owner[c] = hub
                    else:
                        rows[c - n][FAN] = hub
                parents.append(hub)
            if len(parents) == 1:
                break
            level, is_cell = parents, False
    hubs = len(rows)
    total = n + hubs
    old = np.asarray(raster.neighbours)
    grid_links = np.where(old == n, total, old)
    parent = np.where(owner >= 0, owner, total)
    neighbours = np.empty((total, FAN + 1), dtype=np.int32)
    neighbours[:n, : old.shape[1]] = grid_links
    neighbours[:n, old.shape[1] :] = total
    neighbours[:n, FAN] = parent
    if hubs:
        hub_rows = np.asarray(rows, dtype=np.int64)
        neighbours[n:] = np.where(hub_rows < 0, total, hub_rows)
    index = np.where(raster.index == n, total, raster.index)
    anchor = np.asarray(first, dtype=np.int64)
    out = replace(
        raster,
        index=index,
        flat=np.concatenate([raster.flat, raster.flat[anchor]]),
        x=np.concatenate([raster.x, raster.x[anchor]]),
        y=np.concatenate([raster.y, raster.y[anchor]]),
        neighbours=neighbours,
    )
    mask = np.zeros(total + 1, dtype=bool)
    mask[n:total] = True
    return out, mask


def _merged(groups: list[np.ndarray], n: int) -> list[np.ndarray]:
    """Groups that share a cell, joined (a cell has one parent portal cell)."""
    label = np.full(n, -1, dtype=np.int64)
    merged: dict[int, np.ndarray] = {}
    for g in groups:
        hit = {int(v) for v in label[g] if v >= 0}
        cells = np.unique(np.concatenate([g, *(merged.pop(h) for h in hit)]))
        key = int(cells[0])
        merged[key] = cells
        label[cells] = key
    return list(merged.values())
