"""Timed drone trajectories, and the `pursuit-tracks/1` file that records flown ones.

```
{"format": "pursuit-tracks/1", "units": "m", "environment": {"outer": [...], "holes": [...]},
 "sensor_range_m": null,                                   # optional
 "drones": [{"id": "d1", "track": [[t_s, x, y], ...]}]}   # and "takeoff_s", "landing_s" if any
```
A drone flies straight between consecutive track points, is at its first point before the
first time and stays at its last point after the last time. A track may say when the drone
took off and landed (`takeoff_s`, `landing_s`): it sees nothing on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from planner.errors import PlanFileError
from planner.floors import json_text
from planner.floors.floorplan import Floor, floor_from_rings
from planner.plan_file import Plan, plan_from_json
from planner.verifier.errors import TracksFileError

if TYPE_CHECKING:
    from planner.verifier.swaps import SwapCheck

FORMAT = "pursuit-tracks/1"


@dataclass(frozen=True)
class Track:
    """One drone's timed positions: strictly increasing `t_s`, points `xy` (m); it sees from
    `takeoff_s` until (not at) `landing_s` (None: all along), and is airborne until `down_s`
    (None: `landing_s`; a relieved drone flown stops watching when it leaves its post, and is
    down once it landed; not in the file)."""

    drone: str
    t_s: tuple[float, ...]
    xy: tuple[tuple[float, float], ...]
    takeoff_s: float | None = None
    landing_s: float | None = None
    down_s: float | None = None

    def __post_init__(self) -> None:
        if len(self.t_s) != len(self.xy) or not self.t_s:
            raise ValueError(f"track {self.drone}: needs as many times as points, at least one")
        if any(b <= a for a, b in zip(self.t_s, self.t_s[1:])):
            raise ValueError(f"track {self.drone}: times must increase strictly")


@dataclass(frozen=True)
class TrackSet:
    """What a tracks file holds: the floor flown and the drones' tracks."""

    environment: Floor
    tracks: tuple[Track, ...]
    sensor_range_m: float | None = None
    swaps: tuple[SwapCheck, ...] = ()  # reliefs flown (a run's journal), not in the file
    separation_m: float | None = None  # the plan's, for a run's journal; not in the file


def tracks_from_json(data: dict, source: str = "tracks") -> TrackSet:
    """Parse a decoded pursuit-tracks/1 document; TracksFileError names the bad field."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise TracksFileError(f"{source}: not a {FORMAT} file")
    try:
        env = data["environment"]
        floor = floor_from_rings(env["outer"], env.get("holes", []), name=source)
        rng = data.get("sensor_range_m")
        tracks, ids = [], set()
        for i, d in enumerate(data["drones"]):
            drone = str(d["id"])
            if drone in ids:
                raise TracksFileError(f"{source}: drone id {drone!r} appears twice")
            ids.add(drone)
            rows = [tuple(float(v) for v in row) for row in d["track"]]
            for k, row in enumerate(rows):
                if len(row) != 3 or not all(math.isfinite(v) for v in row):
                    raise TracksFileError(f"{source}: drones[{i}].track[{k}]: expected finite [t_s, x, y]")
            try:
                window = tuple(None if d.get(k) is None else float(d[k]) for k in ("takeoff_s", "landing_s"))
                tracks.append(Track(drone, tuple(r[0] for r in rows), tuple((r[1], r[2]) for r in rows), *window))
            except ValueError as exc:
                raise TracksFileError(f"{source}: drones[{i}]: {exc}") from None
        if not tracks:
            raise TracksFileError(f"{source}: no drones")
        return TrackSet(floor, tuple(tracks), None if rng is None else float(rng))
    except TracksFileError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise TracksFileError(f"{source}: malformed {FORMAT} file: {type(exc).__name__} {exc}") from None


def tracks_to_json(tracks: TrackSet) -> dict:
    return {
        "format": FORMAT,
        "units": "m",
        "environment": tracks.environment.to_json(),
        "sensor_range_m": tracks.sensor_range_m,
        "drones": [
            {
                "id": t.drone,
                "track": [[ts, x, y] for ts, (x, y) in zip(t.t_s, t.xy)],
                **{k: v for k, v in (("takeoff_s", t.takeoff_s), ("landing_s", t.landing_s)) if v is not None},
            }
            for t in tracks.tracks
        ],
    }


def read_checkable(path: str | Path) -> Plan | TrackSet:
    """Read a pursuit-plan/1 or pursuit-tracks/1 file, told apart by its "format" key. (A live
    run's journal is the fleet's to read: `fleet.manager.journal.read_checkable` turns it into tracks.)"""
    path = Path(path)
    try:
        data = json_text.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise PlanFileError(f"{path}: cannot read plan: {exc}") from None
    if isinstance(data, dict) and data.get("format") == FORMAT:
        return tracks_from_json(data, str(path))
    return plan_from_json(data, str(path))
