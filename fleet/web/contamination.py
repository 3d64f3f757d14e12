"""What may still hide the intruder, followed live as the journal grows.

`fleet verify run.jsonl` and the manager's halt report check the journal's flown tracks
(`fleet.manager.journal.flown_tracks`) with the verifier (`verify_tracks`). `LiveContamination`
is fed the same journal records as they are written and follows the same tracks with the
verifier's own sweep (`planner.verifier.contamination.Sweep`) on the same raster, paying only
for the new samples at each update. The rules are flown_tracks':

- each "search started" note starts a segment flown by the last plan's drones (the last
  `Replanned` before it, else the run's vehicles), everything contaminated; each drone's last
  position before the start is its position at t = 0;
- a drone lost (`LinkLost`) or rebooted ends every track where it was last heard (last
  airborne): the segment is then checked again from its start, as the journal check does, and
  the contamination stays as at that moment (`cut_s`);
- after the search is complete or aborted, each drone's track ends at its first change of
  mode (the flight home is no part of the search).

One difference, because it is followed live: a drone that has reported nothing new is taken
to be where it last reported, up to the journal's newest record (the bridge journals a position
only when it changes), where the journal check, which sees the next report too, draws its track
straight to it. After a cut, and once a segment's tracks have ended, both agree exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from fleet.manager.events import NoteKind
from planner.floors.floorplan import floor_from_rings
from planner.verifier.checker import Space, space_of
from planner.verifier.contamination import Sweep

AIRBORNE_M = 0.2  # what flown_tracks counts as airborne (the coordinator's rule)

TimedPoint = tuple[float, float, float]  # t_s, x_m, y_m


@dataclass(frozen=True)
class Contamination:
    """A snapshot: `mask` over the raster's cells (n + 1 entries, the sweep's own: read only)."""

    mask: np.ndarray
    version: tuple[int, int, int]  # changes whenever the mask may have changed
    area_m2: float
    cleared: bool  # the segment's tracks cleared the floor
    segment: int  # 0 before the search started, then 1, 2, ... (one per "search started")
    followed_s: float | None  # seconds after the segment's start up to which it is followed
    cut_s: float | None  # the tracks end there (a drone lost or rebooted)
    problem: str | None  # the tracks cannot be checked (a point outside the free space)


class _Segment:
    def __init__(self, space: Space, t0: float, starts: dict[str, tuple[float, float]], rng: float | None):
        self.space, self.t0, self.rng = space, t0, rng
        self.index = {d: i for i, d in enumerate(starts)}
        self.points: dict[str, list[TimedPoint]] = {d: [(0.0, x, y)] for d, (x, y) in starts.items()}  # as journaled
        self.last: dict[str, TimedPoint] = {d: pts[0] for d, pts in self.points.items()}  # the sweep's, held too
        self.final: set[str] = set()  # no more points will come: ended, lost, rebooted
        self.cuts: dict[str, float] = {}  # drone lost or rebooted -> where it was last heard (airborne)
        self.cut_s: float | None = None  # the earliest of those: every track ends there
        self.ends: dict[str, float] = {}  # drone -> its first change of mode once the search was over
        self.problems: list[tuple[float, float, str]] = []  # a point verify_tracks rejects: its t, the one before, why
        self.rebuilds = 0
        self.sweep = self._sweep()

    def _sweep(self, until_s: float = math.inf) -> Sweep:
        """A sweep fed every journaled point up to `until_s`."""
        raster = self.space.raster
        sweep = Sweep(raster, self.space.walls, len(self.index), step_m=raster.cell_m, sensor_range_m=self.rng)
        for d, i in self.index.items():
            for t, x, y in self.points[d]:
                if t <= until_s:
                    sweep.add(i, t, (x, y))
        return sweep

    def cut(self, at_s: float) -> None:
        """Every track ends at `at_s`: checked again from the start, as the journal check does."""
        self.cut_s = at_s
        self.problems = [p for p in self.problems if p[0] <= at_s]
        self.sweep = self._sweep(at_s)
        self.rebuilds += 1
        self.advance(None)

    def advance(self, until_s: float | None) -> None:
        """Follows to `until_s` (None: every point), never into a point the check rejects."""
        stops = [p[1] for p in self.problems] + ([] if until_s is None else [until_s])
        target = min(stops) if stops else None
        if target is not None and self.cut_s is None:
            for d, i in self.index.items():  # silent drones stay where they last reported
                t, x, y = self.last[d]
                if d not in self.final and t < target:
                    self.sweep.add(i, target, (x, y))
                    self.last[d] = (target, x, y)
        self.sweep.advance(target)


class LiveContamination:
    """Fed every journal record (`feed`), it follows the tracks (`update`, `finish`)."""

    def __init__(self, head: dict, *, cell_m: float | None = None):
        env = head["environment"]
        self.floor = floor_from_rings(env["outer"], env.get("holes", []), name="journal")
        self.space = space_of(self.floor, cell_m)
        self._range_m = head.get("sensor_range_m")
        self._team = list(head["vehicles"])
        self._everything = np.ones(self.space.raster.n + 1, dtype=bool)
        self._everything[-1] = False
        self._position: dict[str, tuple[float, float]] = {}
        self._last_heard: dict[str, float] = {}
        self._last_airborne: dict[str, float] = {}
        self._mode: dict[str, str] = {}
        self._over_t: float | None = None
        self._newest_t = head["t"]
        self._segments = 0
        self.segment: _Segment | None = None

    # --- records ------------------------------------------------------------------------------

    def feed(self, rec: dict) -> None:
        t = rec["t"]
        self._newest_t = max(self._newest_t, t)
        if rec["kind"] == "note":
            note = rec["note"]
            if note.get("what") == NoteKind.SEARCH_STARTED:
                self._start(t)
            elif note.get("what") in (NoteKind.SEARCH_COMPLETE, NoteKind.ABORTED) and self._over_t is None:
                self._over_t = t
            elif note.get("kind") == "rebooted":
                self._cut(note["drone"], t, self._last_airborne)
        elif rec["kind"] == "event":
            ev = rec["event"]
            kind = ev["type"]
            if kind == "Replanned":
                self._team = [d["id"] for d in ev["mission_map"]["drones"]]
            elif kind == "LinkLost":
                self._cut(ev["drone"], t, self._last_heard)
            elif kind == "Status":
                self._status(ev, t)
            elif kind == "Position":
                self._position_event(ev, t)

    def _start(self, t: float) -> None:
        starts = {d: self._position[d] for d in self._team if d in self._position}
        self._segments += 1
        self.segment = None
        if starts:  # a drone never heard of has no track (as in flown_tracks)
            seg = _Segment(self.space, t, starts, self._range_m)
            seg.problems = [(0.0, 0.0, p) for d, xy in starts.items() if (p := self._outside(d, xy)) is not None]
            self.segment = seg

    def _status(self, ev: dict, t: float) -> None:
        drone = ev["drone"]
        self._last_heard[drone] = t
        seg = self.segment
        if (
            seg is not None
            and self._over_t is not None
            and t > self._over_t
            and drone in self._mode
            and ev["mode"] != self._mode[drone]
            and drone in seg.index
            and drone not in seg.ends
        ):
            seg.ends[drone] = t - seg.t0
            seg.final.add(drone)
        self._mode[drone] = ev["mode"]

    def _position_event(self, ev: dict, t: float) -> None:
        drone, x, y = ev["drone"], ev["x_m"], ev["y_m"]
        self._last_heard[drone] = t
        self._position[drone] = (x, y)
        if ev["alt_m"] > AIRBORNE_M:
            self._last_airborne[drone] = t
        seg = self.segment
        if seg is None or drone not in seg.index or seg.cut_s is not None:
            return
        ts = max(t - seg.t0, 0.0)
        if ts > seg.ends.get(drone, math.inf):
            return
        points = seg.points[drone]
        before = points[-2] if ts <= points[-1][0] and len(points) > 1 else points[-1]
        if ts <= points[-1][0]:
            points[-1] = (points[-1][0], x, y)  # flown_tracks' rule: a report at the same time replaces
        else:
            points.append((ts, x, y))
        followed = seg.sweep.followed_s
        if (followed is not None and ts <= followed) or ts < seg.last[drone][0]:
            return  # already followed with the drone held where it was (see the module doc)
        if (problem := self._outside(drone, (x, y), (before[1], before[2]))) is not None:
            seg.problems.append((ts, seg.last[drone][0], problem))
        seg.sweep.add(seg.index[drone], ts, (x, y))
        seg.last[drone] = (ts, x, y)

    def _cut(self, drone: str, t: float, last: dict[str, float]) -> None:
        seg = self.segment
        if seg is None or drone not in seg.index or t < seg.t0 or drone in seg.cuts:
            return
        at = max(last.get(drone, seg.t0), seg.t0) - seg.t0
        seg.cuts[drone] = at
        seg.final.add(drone)
        if seg.cut_s is None or at < seg.cut_s:
            seg.cut(at)

    def _outside(self, drone: str, xy: tuple[float, float], before: tuple[float, float] | None = None) -> str | None:
        """What `verify_tracks` rejects: a point outside the free space, or a leg leaving it."""
        polygon = self.space.polygon
        if not shapely.contains_xy(polygon, *xy):
            return f"{drone}: track point ({xy[0]:.2f}, {xy[1]:.2f}) is not inside the free space"
        if before is not None and before != xy and not polygon.covers(shapely.LineString([before, xy])):
            return f"{drone}: the track leg to ({xy[0]:.2f}, {xy[1]:.2f}) leaves the free space"
        return None

    # --- following ----------------------------------------------------------------------------

    def update(self, now: float | None = None) -> None:
        """Follows the tracks up to the journal's newest record, or to journal time `now` when
        every record up to then has been fed (a replay)."""
        seg = self.segment
        if seg is not None:
            seg.advance(max(max(self._newest_t, now or -math.inf) - seg.t0, 0.0))

    def finish(self) -> None:
        """Follows every point: no record is to come (the run is over, or a replay's end)."""
        if self.segment is not None:
            self.segment.advance(None)

    def state(self) -> Contamination:
        seg = self.segment
        raster = self.space.raster
        mask = self._everything if seg is None or seg.sweep.contaminated is None else seg.sweep.contaminated
        return Contamination(
            mask=mask,
            version=(self._segments, 0 if seg is None else seg.rebuilds, 0 if seg is None else seg.sweep.samples),
            area_m2=float(np.count_nonzero(mask)) * raster.cell_area_m2,
            cleared=seg is not None and seg.sweep.cleared_at_s is not None and not seg.problems,
            segment=self._segments,
            followed_s=None if seg is None else seg.sweep.followed_s,
            cut_s=None if seg is None else seg.cut_s,
            problem=seg.problems[0][2] if seg is not None and seg.problems else None,
        )
