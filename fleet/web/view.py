"""A run's web view as data: the journal read as it grows, the state now, and the timeline.

    view = RunView(outdir, frame_s=0.5)      # OUTDIR of a run being flown, or flown
    view.refresh()                           # read what the journal gained (call often)
    view.state()                             # the /api/state document now
    view.state(t_s=12.0)                     # ... as it was 12 s after the run's start
    view.timeline(since=0)                   # the frames, shared parts written once (replays)
    view.readiness = {...}                   # a live run's pre-flight stage (before the journal)
    view.portals = [...]                     # a building level's stair and lift landings, drawn

Before the journal starts, a live run's `readiness` (`fleet.manager.readying.Readiness`) gives
the state its drones, where they stand, and a `waiting` line: what each vehicle waits for.
Frames are taken every `frame_s` seconds of journal time, each once every record up to its
time has been read, so a replay shows at time t what the journal said at time t.
"""

from __future__ import annotations

import bisect
import json
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path

from fleet.errors import FleetInputError
from fleet.manager.journal import FORMAT
from fleet.manager.readying import Readiness
from fleet.web.tracker import IDLE, RunTracker
from missions.outdir import Outdir

# Parts of a frame that change seldom: written once in a timeline, frames name them by key.
SHARED = ("regions", "routes", "posts")


class JournalTail:
    """The records a journal file gained since the last read (a torn last line waits)."""

    def __init__(self, path: Path):
        self.path = path
        self._offset = 0
        self._partial = b""
        self._lines = 0

    def read(self) -> list[dict]:
        try:
            with self.path.open("rb") as f:
                f.seek(self._offset)
                data = f.read()
        except FileNotFoundError:
            return []
        except OSError as exc:
            raise FleetInputError(f"{self.path}: cannot read the journal: {exc.strerror}") from None
        self._offset += len(data)
        *lines, self._partial = (self._partial + data).split(b"\n")
        out = []
        for line in lines:
            self._lines += 1
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
            except ValueError as exc:
                raise FleetInputError(f"{self.path}:{self._lines}: bad journal line: {exc}") from None
            if self._lines == 1 and (rec.get("kind") != "run" or rec.get("format") != FORMAT):
                raise FleetInputError(f"{self.path}: not a {FORMAT} file (its first line must be the run record)")
            out.append(rec)
        return out


class RunView:
    def __init__(self, outdir: str | Path, *, frame_s: float = 0.5, cell_m: float | None = None):
        self.outdir = Path(outdir)
        self.tracker = RunTracker(self.outdir, cell_m=cell_m)
        self.tail = JournalTail(Outdir(self.outdir).journal)
        self.frame_s = frame_s
        self.frames: list[dict] = []
        self.link_ages: Callable[[], Mapping[str, float] | None] = lambda: None
        self.clock: Callable[[], float] = time.time
        self.finished = False  # the run is over: the journal will not grow
        self.readiness: Mapping[str, Readiness] | None = None  # a live run's pre-flight stage
        # a building level's landings: {"id", "category", "landing": polygon, "held_by": [drone]}
        self.portals: list[dict] = []
        self._waiting_since: float | None = None

    def refresh(self) -> bool:
        """Reads what the journal gained; True if it gained anything."""
        records = self.tail.read()
        for rec in records:
            self._frames_until(rec["t"])
            self.tracker.feed(rec)
        if records:
            self.tracker.update()
        coord = self.tracker.coord
        if coord is not None and coord.finished and not self.finished:
            self.close()
        return bool(records)

    def close(self) -> None:
        """No record is to come: follow everything and take the last frame."""
        self.finished = True
        self.tracker.finish()
        if self.tracker.t_last is not None:
            self._frames_until(self.tracker.t_last + self.frame_s)

    def _frames_until(self, t: float) -> None:
        """The frames due before journal time `t` (every record before it has been read)."""
        start = self.tracker.t_start
        if start is None:
            return
        while True:
            at = start + len(self.frames) * self.frame_s
            if at >= t:
                return
            self.tracker.update(at)
            self.frames.append(self.tracker.state(at))

    def state(self, t_s: float | None = None) -> dict:
        """Now (a live run: wall time, the run's link ages; else the journal's end), or the
        frame at `t_s` seconds after the run's start."""
        if t_s is not None:
            if not self.frames:
                return self.tracker.state()
            if not math.isfinite(t_s):
                raise ValueError("t must be a finite number of seconds")
            times = [f["t_s"] for f in self.frames]
            return self.frames[max(0, bisect.bisect_right(times, t_s) - 1)]
        if self.tracker.t_last is None and self.readiness is not None:
            return self._preflight(self.tracker.state(), self.readiness)
        if self.finished or self.tracker.t_last is None:
            return self.tracker.state()
        return self.tracker.state(max(self.clock(), self.tracker.t_last), self.link_ages())

    def _preflight(self, doc: dict, readiness: Mapping[str, Readiness]) -> dict:
        """The pre-flight stage: the drones where they stand, what each waits for, the plan's routes."""
        now = self.clock()
        if self._waiting_since is None:
            self._waiting_since = now
        waypoints = {d.id: len(d.waypoints) for d in self.tracker.plan.drones}
        doc["drones"] = [_standing(r, waypoints.get(r.drone, 0)) for r in readiness.values()]
        doc["routes"] = [
            {"drone": d.id, "waypoints": [[w.x, w.y] for w in d.waypoints], "reached": [], "transit": []}
            for d in self.tracker.plan.drones
        ]
        doc["waiting"] = waiting_line(readiness, now - self._waiting_since)
        return doc

    def timeline(self, since: int = 0) -> dict:
        """Frames from number `since` on; the parts they share are written once (`shared`:
        key -> value; a frame holds the key) and the floor once."""
        keys: dict[str, dict[str, str]] = {k: {} for k in SHARED}  # JSON text -> key
        shared: dict[str, dict[str, object]] = {k: {} for k in SHARED}
        frames = []
        for frame in self.frames[since:]:
            out = {k: v for k, v in frame.items() if k != "floor"}
            out["contaminated"] = dict(frame["contaminated"])
            for part in SHARED:
                holder = out["contaminated"] if part == "regions" else out
                text = json.dumps(holder[part], separators=(",", ":"))
                key = keys[part].setdefault(text, str(len(keys[part])))
                shared[part][key] = holder[part]
                holder[part] = key
            frames.append(out)
        return {
            "since": since,
            "frames": frames,
            "shared": shared,
            "events": self.tracker.events,
            "floor": self.tracker.floor.to_json(),
            "portals": self.portals,
            "finished": self.finished,
            "frame_s": self.frame_s,
        }


def _standing(r: Readiness, waypoints: int) -> dict:
    xy = r.position_xy
    return {
        "id": r.drone,
        "x_m": None if xy is None else round(xy[0], 2),
        "y_m": None if xy is None else round(xy[1], 2),
        "alt_m": None if r.alt_m is None else round(r.alt_m, 2),
        "role": IDLE,
        "mode": None,
        "armed": None,
        "battery_pct": None,
        "link_age_s": None,
        "lost": False,
        "phase": "preflight",
        "reached": 0,
        "waypoints": waypoints,
        "holding": None,
        "troubles": [],
        "waits_for": _waits_for(r),
    }


def _waits_for(r: Readiness) -> list[str]:
    """What a vehicle waits for, shortly: its autopilot's checks, else our reasons (no detail)."""
    return list(r.autopilot) or [p.split(" (", 1)[0] for p in r.problems]


def waiting_line(readiness: Mapping[str, Readiness], waited_s: float) -> str:
    """ "pre-flight checks 12 s, 0/2 ready: waiting for d1, d2: EKF / position estimate"."""
    if not readiness:
        return f"pre-flight checks {waited_s:.0f} s: looking for the vehicles (heartbeats)"
    groups: dict[str, list[str]] = {}
    for r in readiness.values():
        if r.problems:
            groups.setdefault(" / ".join(_waits_for(r)), []).append(r.drone)
    ready = len(readiness) - sum(len(d) for d in groups.values())
    head = f"pre-flight checks {waited_s:.0f} s, {ready}/{len(readiness)} ready"
    if not groups:
        return f"{head}: uploading the missions"
    return f"{head}: " + "; ".join(f"waiting for {', '.join(d)}: {what}" for what, d in groups.items())
