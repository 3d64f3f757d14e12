"""Worst-case contamination of the raster under timed drone tracks.

The evader is arbitrarily fast: contamination fills every unseen cell connected to a
contaminated one. Steps are conservative: over a step from drone positions Q to Q' the
evader may cross every cell unseen at Q or unseen at Q' (F minus (V(Q) and V(Q'))), then
what is seen at Q' is cleared. Every drone moves at most `step_m` within a step. At the
first sample, every free cell not seen is contaminated. Once nothing is contaminated it
stays so (the evader has nowhere to be), and the sweep stops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.verifier.raster import GridBlock, Raster
from planner.verifier.tracks import Track
from planner.verifier.visibility import Walls, visible_block


@dataclass(frozen=True, eq=False)
class SweepOutcome:
    """`contaminated` (mask over cells, n + 1 entries) is what stays at the end; `samples`
    counts the samples followed (up to the clearing one)."""

    cleared_at_s: float | None
    end_s: float
    samples: int
    contaminated: np.ndarray


def sample_times(tracks: tuple[Track, ...], step_m: float) -> np.ndarray:
    """Times from the first to the last track time such that no drone moves more than
    `step_m` between consecutive ones; every track time is included."""
    breaks = np.unique(np.concatenate([np.asarray(t.t_s) for t in tracks]))
    if len(breaks) == 1:
        return breaks
    pos = np.stack([_positions(t, breaks) for t in tracks])  # drones x breaks x 2
    moved = np.linalg.norm(np.diff(pos, axis=1), axis=2).max(axis=0)
    pieces = np.maximum(1, np.ceil(moved / step_m)).astype(np.int64)
    owner = np.repeat(np.arange(len(pieces)), pieces)
    first = np.concatenate(([0], np.cumsum(pieces)[:-1]))
    frac = (np.arange(len(owner)) - first[owner]) / pieces[owner]
    times = breaks[owner] + frac * (breaks[owner + 1] - breaks[owner])
    return np.append(times, breaks[-1])


def sweep(
    raster: Raster, walls: Walls, tracks: tuple[Track, ...], *, step_m: float, sensor_range_m: float | None = None
) -> SweepOutcome:
    """Follow the contamination along `tracks` from their first to their last time."""
    times = sample_times(tracks, step_m)
    positions = np.stack([_positions(t, times) for t in tracks], axis=1)  # samples x drones x 2
    views = _Views(raster, walls, len(tracks), sensor_range_m)
    n = raster.n
    seen = views.seen(positions[0])
    contaminated = ~seen
    contaminated[n] = False
    start, end = float(times[0]), float(times[-1])
    if not contaminated.any():
        return SweepOutcome(start, end, 1, contaminated)
    for s in range(1, len(times)):
        if np.array_equal(positions[s], positions[s - 1]):
            continue  # nothing moved: the contamination is already closed under spreading
        seen_next = views.seen(positions[s])
        passable = ~(seen & seen_next)
        passable[n] = False
        contaminated = spread(contaminated, passable, raster.neighbours)
        contaminated &= ~seen_next
        seen = seen_next
        if not contaminated.any():
            return SweepOutcome(float(times[s]), end, s + 1, contaminated)
    return SweepOutcome(None, end, len(times), contaminated)


def spread(contaminated: np.ndarray, passable: np.ndarray, neighbours: np.ndarray) -> np.ndarray:
    """`contaminated` grown to every passable cell linked to it through passable cells.

    Masks have n + 1 entries (the sentinel last, False in both). The work is proportional
    to the passable uncontaminated cells plus the cells newly reached.
    """
    grow = passable & ~contaminated
    cand = np.flatnonzero(grow)
    if cand.size == 0:
        return contaminated
    front = cand[contaminated[neighbours[cand]].any(axis=1)]
    if front.size == 0:
        return contaminated
    out = contaminated.copy()
    while front.size:
        out[front] = True
        nxt = neighbours[front].ravel()
        front = np.unique(nxt[grow[nxt] & ~out[nxt]])
    return out


def components(mask: np.ndarray, neighbours: np.ndarray) -> list[np.ndarray]:
    """The linked components of the cells in `mask` (n + 1 entries), as index arrays."""
    done = ~mask
    out = []
    for seed in np.flatnonzero(mask):
        if done[seed]:
            continue
        members = [np.array([seed])]
        done[seed] = True
        front = members[0]
        while front.size:
            nxt = neighbours[front].ravel()
            front = np.unique(nxt[~done[nxt]])
            done[front] = True
            members.append(front)
        out.append(np.concatenate(members))
    return out


class _Views:
    """Union of the drones' views, recomputing only the drones that moved."""

    def __init__(self, raster: Raster, walls: Walls, drones: int, range_m: float | None):
        self._raster, self._walls, self._range_m = raster, walls, range_m
        self._last: list[tuple[float, float] | None] = [None] * drones
        self._blocks: list[GridBlock | None] = [None] * drones

    def seen(self, positions: np.ndarray) -> np.ndarray:
        for i, (x, y) in enumerate(positions):
            q = (float(x), float(y))
            if q != self._last[i]:
                self._blocks[i] = visible_block(self._raster, self._walls, q, self._range_m)
                self._last[i] = q
        return self._raster.cells_mask(b for b in self._blocks if b is not None)


def _positions(track: Track, times: np.ndarray) -> np.ndarray:
    t = np.asarray(track.t_s)
    xy = np.asarray(track.xy)
    return np.column_stack((np.interp(times, t, xy[:, 0]), np.interp(times, t, xy[:, 1])))
