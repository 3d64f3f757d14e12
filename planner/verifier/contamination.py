"""Worst-case contamination of the raster under timed drone tracks.

The evader is arbitrarily fast: contamination fills every unseen cell connected to a
contaminated one. Steps are conservative: over a step from drone positions Q to Q' the
evader may cross every cell unseen at Q or unseen at Q' (F minus (V(Q) and V(Q'))), then
what is seen at Q' is cleared. Every drone moves at most `step_m` within a step. At the
first sample, every free cell not seen is contaminated. With a position error M > 0 a
drone's view is what it sees from anywhere within M of its sampled position
(`robust_views`, which argues why the step rule still holds). Once nothing is contaminated it
stays so (the evader has nowhere to be), and the sweep stops. A drone on the ground (before its
take-off, from its landing: `Track.takeoff_s`, `landing_s`) sees nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from planner.verifier.raster import GridBlock, Raster
from planner.verifier.robust_views import Sight, robust_block
from planner.verifier.tracks import Track
from planner.verifier.visibility import Guess, Walls

PREFETCH_CHUNK = 48  # sample views per task when they are computed ahead (on worker processes)
_EMPTY = np.zeros(0, dtype=np.int64)
_EMPTY_F = np.zeros(0)
_EMPTY_N = np.zeros((0, 8), dtype=np.int32)


@dataclass(frozen=True, eq=False)
class SweepOutcome:
    """`contaminated` (mask over cells, n + 1 entries) is what stays at the end; `samples`
    counts the samples followed (up to the clearing one)."""

    cleared_at_s: float | None
    end_s: float
    samples: int
    contaminated: np.ndarray


def sweep(
    raster: Raster,
    walls: Walls | Sequence[Walls],
    tracks: tuple[Track, ...],
    *,
    step_m: float,
    sensor_range_m: float | None = None,
    error_m: float = 0.0,
    mapper: Callable = map,
    portals: np.ndarray | None = None,
) -> SweepOutcome:
    """Follow the contamination along `tracks` from their first to their last time, each drone
    anywhere within `error_m` of its track; `mapper` (a pool's map, say) computes the views
    of the samples ahead when it is not `map`; `portals` (see `Sweep`)."""
    follow = Sweep(
        raster,
        walls,
        len(tracks),
        step_m=step_m,
        sensor_range_m=sensor_range_m,
        error_m=error_m,
        mapper=mapper,
        airborne=[(t.takeoff_s, t.landing_s) for t in tracks],
        portals=portals,
    )
    for i, t in enumerate(tracks):
        for ts, xy in zip(t.t_s, t.xy):
            follow.add(i, ts, xy)
    follow.advance()
    assert follow.contaminated is not None
    return SweepOutcome(follow.cleared_at_s, follow.end_s, follow.samples, follow.contaminated)


class Sweep:
    """The sweep followed as the tracks grow: `add` a drone's next point (times increasing),
    `advance(until_s)` follows the contamination through every track time up to then (all of
    them by default). However the tracks are split into calls, the samples and the steps
    are those of one pass over the whole tracks, so the result is the same.

    Samples: every track time, and between two consecutive ones as many evenly spaced times
    as keep every drone within `step_m` of its last sampled position. A drone is at its first
    point before its first time and stays at its last point after its last time, so following
    needs a point of every drone. Points after the last time followed may still be replaced
    (`add` at the same time) or dropped (`cut`). `airborne` gives each drone's take-off and
    landing times (None: none), each a sample; on the ground a drone sees nothing.

    `portals` (a mask over cells, n + 1 entries) marks pass-through cells: never seen, they let
    contamination through within a step but hold none of their own (an evader cannot stay on
    them), so they are clean after every sample (`planner.verifier.portals` joins the landings
    of a building's stairs and lifts through them)."""

    def __init__(
        self,
        raster: Raster,
        walls: Walls | Sequence[Walls],
        drones: int,
        *,
        step_m: float,
        sensor_range_m: float | None = None,
        error_m: float = 0.0,
        mapper: Callable = map,
        airborne: Sequence[tuple[float | None, float | None]] = (),
        portals: np.ndarray | None = None,
    ):
        self._mapper = mapper
        self._airborne = list(airborne) or [(None, None)] * drones
        self._portals = portals
        self._n = raster.n
        self._neighbours = raster.neighbours
        self._step_m = step_m
        per_drone = [walls] * drones if isinstance(walls, Walls) else list(walls)
        if len(per_drone) != drones:
            raise ValueError(f"walls for {len(per_drone)} drones, not {drones}")
        self._views = _Views(raster, per_drone, Sight(sensor_range_m, error_m))
        self._t: list[list[float]] = [[] for _ in range(drones)]
        self._xy: list[list[tuple[float, float]]] = [[] for _ in range(drones)]
        self._followed_s: float | None = None  # the last sample followed
        self._positions: np.ndarray | None = None  # drones x 2 at that sample
        self._seen: np.ndarray | None = None
        self.contaminated: np.ndarray | None = None  # mask over cells (n + 1); None before the first sample
        self.cleared_at_s: float | None = None
        self.samples = 0

    @property
    def end_s(self) -> float:
        """The last track time so far."""
        return max(t[-1] for t in self._t if t)

    @property
    def followed_s(self) -> float | None:
        return self._followed_s

    def add(self, drone: int, t_s: float, xy: tuple[float, float]) -> None:
        """The drone's next point; at its last point's time it replaces that point."""
        times, points = self._t[drone], self._xy[drone]
        if self._followed_s is not None and t_s <= self._followed_s:
            raise ValueError(f"track point at {t_s} s: the sweep already followed the tracks to {self._followed_s} s")
        if times and t_s < times[-1]:
            raise ValueError(f"track point at {t_s} s: before the drone's last point ({times[-1]} s)")
        if times and t_s == times[-1]:
            points[-1] = xy
        else:
            times.append(t_s)
            points.append(xy)

    def cut(self, at_s: float) -> None:
        """Drops every point after `at_s` (none may have been followed)."""
        if self._followed_s is not None and at_s < self._followed_s:
            raise ValueError(f"cut at {at_s} s: the sweep already followed the tracks to {self._followed_s} s")
        for times, points in zip(self._t, self._xy):
            keep = int(np.searchsorted(times, at_s, side="right"))
            del times[keep:], points[keep:]

    def advance(self, until_s: float | None = None) -> None:
        """Follows every track time up to `until_s` (None: every one); once nothing is
        contaminated it stays so (the evader has nowhere to be) and nothing more is followed."""
        if self.cleared_at_s is not None:
            return
        if not all(self._t):
            raise ValueError("every drone needs a track point before the sweep can follow")
        edges = [e for window in self._airborne for e in window if e is not None and e <= self.end_s]
        breaks = np.unique(np.concatenate([np.asarray(t) for t in self._t] + [np.asarray(edges, dtype=float)]))
        lo = self._followed_s
        keep = np.ones(len(breaks), dtype=bool) if lo is None else breaks > lo
        if until_s is not None:
            keep &= breaks <= until_s
        breaks = breaks[keep]
        if breaks.size == 0:
            return
        if lo is not None:
            breaks = np.concatenate(([lo], breaks))
        times = _subdivide(breaks, np.stack([self._at(i, breaks) for i in range(len(self._t))]), self._step_m)
        positions = np.stack([self._at(i, times) for i in range(len(self._t))], axis=1)  # samples x drones x 2
        for i, (up, down) in enumerate(self._airborne):  # on the ground: NaN, seeing nothing
            grounded = np.zeros(len(times), dtype=bool)
            if up is not None:
                grounded |= times < up
            if down is not None:
                grounded |= times >= down
            positions[grounded, i] = np.nan
        if self._mapper is not map:
            self._views.prefetch(positions, self._mapper)
        if lo is None:
            self._start(float(times[0]), positions[0])
        for s in range(1, len(times)):
            if self.cleared_at_s is not None:
                break
            self._step(float(times[s]), positions[s])
        self._followed_s = float(times[-1])
        self._forget()

    def _at(self, drone: int, times: np.ndarray) -> np.ndarray:
        t = np.asarray(self._t[drone])
        xy = np.asarray(self._xy[drone])
        return np.column_stack((np.interp(times, t, xy[:, 0]), np.interp(times, t, xy[:, 1])))

    def _start(self, t_s: float, positions: np.ndarray) -> None:
        """The first sample: every free cell not seen is contaminated."""
        self._seen = self._seen_at(positions)
        self.contaminated = ~self._seen
        self.contaminated[self._n] = False
        if self._portals is not None:
            self.contaminated[self._portals] = False
        self._positions = positions
        self.samples = 1
        if not self.contaminated.any():
            self.cleared_at_s = t_s

    def _step(self, t_s: float, positions: np.ndarray) -> None:
        assert self.contaminated is not None and self._seen is not None and self._positions is not None
        self.samples += 1
        if np.array_equal(positions, self._positions, equal_nan=True):
            return  # nothing moved: the contamination is already closed under spreading
        seen_next = self._seen_at(positions)
        passable = ~(self._seen & seen_next)
        passable[self._n] = False
        # A free cell linked to a contaminated one is contaminated too or was seen at the last
        # sample (the contamination is closed under spreading through what was unseen there), so
        # the contamination enters new cells only through cells seen then and not now, or
        # through the portal cells, which hold none.
        entry = self._seen if self._portals is None else self._seen | self._portals
        contaminated = spread(self.contaminated, passable, self._neighbours, entry=entry)
        contaminated &= ~seen_next
        if self._portals is not None:
            contaminated[self._portals] = False
        self.contaminated, self._seen, self._positions = contaminated, seen_next, positions
        if not contaminated.any():
            self.cleared_at_s = t_s

    def _seen_at(self, positions: np.ndarray) -> np.ndarray:
        seen = self._views.seen(positions)
        if self._portals is not None:
            seen[self._portals] = False
        return seen

    def _forget(self) -> None:
        """Drops the points no later sample needs (each drone keeps its last one followed)."""
        assert self._followed_s is not None
        for times, points in zip(self._t, self._xy):
            first = max(0, int(np.searchsorted(times, self._followed_s, side="right")) - 1)
            del times[:first], points[:first]


def _subdivide(breaks: np.ndarray, pos: np.ndarray, step_m: float) -> np.ndarray:
    """Sample times from `breaks[0]` to `breaks[-1]` (every break included) such that no drone
    moves more than `step_m` between consecutive ones; `pos` is drones x breaks x 2."""
    if len(breaks) == 1:
        return breaks
    moved = np.linalg.norm(np.diff(pos, axis=1), axis=2).max(axis=0)
    pieces = np.maximum(1, np.ceil(moved / step_m)).astype(np.int64)
    owner = np.repeat(np.arange(len(pieces)), pieces)
    first = np.concatenate(([0], np.cumsum(pieces)[:-1]))
    frac = (np.arange(len(owner)) - first[owner]) / pieces[owner]
    times = breaks[owner] + frac * (breaks[owner + 1] - breaks[owner])
    return np.append(times, breaks[-1])


def spread(
    contaminated: np.ndarray, passable: np.ndarray, neighbours: np.ndarray, entry: np.ndarray | None = None
) -> np.ndarray:
    """`contaminated` grown to every passable cell linked to it through passable cells.

    Masks have n + 1 entries (the sentinel last, False in both). `entry`, when given, holds
    every passable uncontaminated cell linked to a contaminated one (the growth starts there).
    The work is proportional to the passable uncontaminated cells (those in `entry`) plus the
    cells newly reached.
    """
    grow = passable & ~contaminated
    cand = np.flatnonzero(grow if entry is None else grow & entry)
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
    """Union of the drones' views, recomputing only the drones that moved (each from the
    guesses its last view gives). Each drone sees past its own walls (a building's drone: its
    level's, which hold it in; a level's cells lie inside them)."""

    def __init__(self, raster: Raster, walls: list[Walls], sight: Sight):
        self._raster, self._walls, self._sight = raster, walls, sight
        drones = len(walls)
        self._last: list[tuple[float, float] | None] = [None] * drones
        self._blocks: list[GridBlock | None] = [None] * drones
        self._guesses: list[list[Guess | None]] = [[] for _ in range(drones)]
        self._known: dict[tuple[int, float, float], GridBlock] = {}

    def prefetch(self, positions: np.ndarray, mapper: Callable) -> None:
        """Compute the view of every distinct position in `positions` (samples x drones x 2) at
        once, drone by drone (drones with the same walls together), in chunks run by `mapper`
        (views computed before are forgotten)."""
        light = replace(self._raster, flat=_EMPTY, x=_EMPTY_F, y=_EMPTY_F, neighbours=_EMPTY_N)
        groups: dict[int, list[int]] = {}
        for i, w in enumerate(self._walls):
            groups.setdefault(id(w), []).append(i)
        keys, jobs = [], []
        for members in groups.values():
            flat = positions[:, members].transpose(1, 0, 2).reshape(-1, 2)
            points = list(dict.fromkeys((float(x), float(y)) for x, y in flat[np.isfinite(flat[:, 0])]))
            walls = self._walls[members[0]]
            for k in range(0, len(points), PREFETCH_CHUNK):
                chunk = points[k : k + PREFETCH_CHUNK]
                keys.append((id(walls), chunk))
                jobs.append((light, walls, chunk, self._sight))
        self._known = {}
        for (wid, chunk), blocks in zip(keys, mapper(_blocks_of, jobs)):
            self._known.update(((wid, x, y), b) for (x, y), b in zip(chunk, blocks))

    def seen(self, positions: np.ndarray) -> np.ndarray:
        for i, (x, y) in enumerate(positions):
            if not np.isfinite(x):  # on the ground
                self._blocks[i], self._last[i] = None, None
                continue
            q = (float(x), float(y))
            if q != self._last[i]:
                walls = self._walls[i]
                known = self._known.get((id(walls), q[0], q[1]))
                if known is None:
                    known, self._guesses[i] = robust_block(self._raster, walls, q, self._sight, self._guesses[i])
                self._blocks[i] = known
                self._last[i] = q
        return self._raster.cells_mask(b for b in self._blocks if b is not None)


def _blocks_of(job) -> list[GridBlock]:
    """The views of a chunk of points, each from the guesses the one before gives."""
    raster, walls, points, sight = job
    blocks: list[GridBlock] = []
    guesses: list[Guess | None] = []
    for q in points:
        block, guesses = robust_block(raster, walls, q, sight, guesses)
        blocks.append(block)
    return blocks
