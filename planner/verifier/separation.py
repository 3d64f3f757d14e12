"""How close the drones come to each other: the least distance between any two tracks.

Tracks are straight between their points (`tracks.Track`), so between two consecutive times
of either track both drones move at constant velocity and their distance is least either at
an end of that interval or where the relative motion passes closest: exact, not sampled. Only
while both are airborne (`Track.takeoff_s` to `down_s`, else `landing_s`): a spare on the ground
is not near anyone.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner.verifier.tracks import Track


@dataclass(frozen=True)
class Separation:
    """The closest approach of two drones: `distance_m` apart at `t_s`."""

    distance_m: float
    t_s: float
    drones: tuple[str, str]


def closest_approach(tracks: Sequence[Track]) -> Separation | None:
    """The least separation over every pair of tracks (None with fewer than two drones)."""
    best: Separation | None = None
    for a, b in itertools.combinations(tracks, 2):
        together = _together(a, b)
        if together is None:
            continue
        d, t = _pair(a, b, *together)
        if best is None or d < best.distance_m:
            best = Separation(d, t, (a.drone, b.drone))
    return best


def _positions(track: Track, times: np.ndarray) -> np.ndarray:
    t = np.asarray(track.t_s)
    xy = np.asarray(track.xy, dtype=float)
    return np.stack((np.interp(times, t, xy[:, 0]), np.interp(times, t, xy[:, 1])), axis=1)


def _together(a: Track, b: Track) -> tuple[float, float] | None:
    """When both are airborne, (from, until), or None when never."""
    lo = max([-math.inf] + [t.takeoff_s for t in (a, b) if t.takeoff_s is not None])
    downs = [t.landing_s if t.down_s is None else t.down_s for t in (a, b)]
    hi = min([math.inf] + [t for t in downs if t is not None])
    return None if hi <= lo else (lo, hi)


def _pair(a: Track, b: Track, lo: float = -math.inf, hi: float = math.inf) -> tuple[float, float]:
    """(least distance, when) of two tracks, between `lo` and `hi`."""
    times = np.union1d(a.t_s, b.t_s)
    inside = times[(times > lo) & (times < hi)]
    times = np.unique(np.concatenate([inside, [t for t in (lo, hi) if math.isfinite(t)]]))
    rel = _positions(a, times) - _positions(b, times)  # b to a, at every time of either track
    if len(times) == 1:
        return float(np.hypot(*rel[0])), float(times[0])
    r0, v = rel[:-1], rel[1:] - rel[:-1]  # over each interval: r0 + f * v, f in [0, 1]
    vv = np.einsum("ij,ij->i", v, v)
    f = np.clip(-np.einsum("ij,ij->i", r0, v) / np.where(vv > 0, vv, 1.0), 0.0, 1.0)
    d = np.hypot(*(r0 + f[:, None] * v).T)
    k = int(np.argmin(d))
    last = float(np.hypot(*rel[-1]))
    if last < d[k]:
        return last, float(times[-1])
    return float(d[k]), float(times[k] + f[k] * (times[k + 1] - times[k]))
