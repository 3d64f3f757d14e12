"""A run as its journal tells it, record by record: what the web view shows.

    tracker = RunTracker(outdir)             # OUTDIR's plan.json and missions/mission_map.json
    tracker.feed(record)                     # each journal record, in order (live: as written)
    tracker.update()                         # follow the contamination to the newest reports
    doc = tracker.state(now)                 # the /api/state document at journal time `now`

The coordinator is replayed from the journal (the rule `fleet.manager.journal.replay` resumes
runs by: event and poll lines in order), which gives the run's phase and each drone's progress
and holds as the run that wrote them had them; the contamination is the journal check's
(`LiveContamination`); the event list is the journal's notes and reports, each at its journal
time (a vehicle's words from before the journal: when they were heard, before the start), the
autopilots' warm-up texts folded as the terminal folds them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import shapely
from shapely.geometry import Point, Polygon

from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import (
    AutopilotText,
    ItemReached,
    LinkRegained,
    MissionCurrent,
    NoteKind,
    Position,
    Rebooted,
    Replanned,
    Status,
    TruePosition,
    event_from_json,
)
from fleet.manager.homing import homing
from fleet.manager.run_state import DronePhase, DroneRecord, RunConfig, RunPhase
from fleet.manager.warmup import check_names, is_warmup
from fleet.web.contamination import Contamination, LiveContamination
from fleet.web.regions import mask_polygons, polygon_json
from missions.mission import End
from missions.mission_map import read_mission_map
from missions.outdir import PLAN_FILE, Outdir
from planner.plan_file import WaitFor, read_plan
from planner.verifier.visibility import visibility_ring

# The drone roles shown (the deliberation protocol's, and spare).
EXPLORER, GUARD, IDLE, STUCK, SPARE = "explorer", "guard", "idle", "stuck", "spare"
_FLYING = (DronePhase.STARTING, DronePhase.FLYING)
_SEARCH = (RunPhase.SEARCHING, RunPhase.PAUSED, RunPhase.HALTED, RunPhase.REPLANNING)
# What a vehicle sends: each of these tells its link was alive then (heartbeats are not journaled).
_HEARD = (Position, TruePosition, Status, ItemReached, MissionCurrent, AutopilotText, Rebooted, LinkRegained)
WARMING_UP = "warming up (not an error)"


def _r(v: float | None, digits: int = 2) -> float | None:
    return None if v is None else round(float(v), digits) + 0.0


class RunTracker:
    def __init__(self, outdir: str | Path, *, cell_m: float | None = None):
        self.outdir = Path(outdir)
        self.plan = read_plan(Outdir(self.outdir).plan)
        self.mission_map = read_mission_map(Outdir(self.outdir).mission_map)
        self.floor = self.plan.environment
        self._floor_json = self.floor.to_json()
        self._cell_m = cell_m
        self.coord: RunCoordinator | None = None
        self.contamination: LiveContamination | None = None
        self.events: list[dict] = []
        self.t_start: float | None = None  # the journal's first record
        self.t_last: float | None = None
        self.heard: dict[str, float] = {}  # drone -> the last record of something it sent
        self._warmup: dict[str, list[str]] = {}  # drone -> its warm-up texts, each once
        self._firmware = self.mission_map.firmware.quirks
        self._said: tuple[float, float] = (-math.inf, -math.inf)  # the last event's (t, heard)
        self.plan_file = PLAN_FILE
        self._regions: tuple[tuple[int, int, int], list[dict]] | None = None  # (mask version, polygons)
        self._views: dict[tuple[float, float], dict] = {}

    # --- records ------------------------------------------------------------------------------

    def feed(self, rec: dict) -> None:
        t, kind = rec["t"], rec["kind"]
        if kind == "run":
            self._start(rec)
            return
        if self.coord is None:
            return  # not a journal this tracker understands (read_journal checks the first line)
        self.t_last = t
        assert self.contamination is not None
        self.contamination.feed(rec)
        if kind == "event":
            self._said = (t, rec.get("heard", t))
            ev = event_from_json(rec["event"])
            drone = getattr(ev, "drone", None)
            if isinstance(ev, _HEARD) and drone is not None:
                self.heard[drone] = t
            if isinstance(ev, Rebooted):
                self._warmup.pop(ev.drone, None)
            if isinstance(ev, Replanned):
                self.plan_file = ev.plan_file
            self.coord.handle(ev, t)
            self.coord.notes()  # the journal holds them (note records)
        elif kind == "poll":
            self.coord.poll(t)
            self.coord.notes()
        elif kind == "note":
            if t == self._said[0]:  # a note of the event just before: stamped when that was heard
                t = self._said[1]
            note = rec["note"]
            trouble = note.get("type") == "Trouble"
            what = f"TROUBLE {note['kind']}" if trouble else note.get("what", "")
            if what == NoteKind.AUTOPILOT and note.get("drone") and is_warmup(note.get("detail", ""), self._firmware):
                self._warmup_text(t, note["drone"], note["detail"])
                return
            self._event(t, "trouble" if trouble else "note", what, note.get("drone"), note.get("detail", ""))
        elif kind == "info":
            self._event(t, "info", rec.get("what", ""), None, _info_detail(rec))

    def _start(self, head: dict) -> None:
        config = head.get("config", {})
        tuning = {k: config[k] for k in ("stuck_after_s", "low_battery_pct") if k in config}
        run_config = RunConfig(
            altitude_m=head["altitude_m"],
            accept_radius_m=config.get("accept_radius_m", 0.3),
            position_error_m=config.get("position_error_m", 0.0),
            separation_m=self.plan.separation_m or 0.0,
            end=End(config.get("end", "rtl")),
            first_seq=1 if self.mission_map.firmware.has_home_item else 0,
            **tuning,
        )
        waypoints = {d.id: [(w.x, w.y) for w in d.waypoints] for d in self.plan.drones}
        spares = list(head.get("spares", {}))
        self.coord = RunCoordinator(
            self.mission_map,
            waypoints,
            run_config,
            spares=spares,
            replan=config.get("replan", True),
            homing=homing(self.plan) if run_config.end is End.HOME else None,
        )
        self.contamination = LiveContamination(head, cell_m=self._cell_m)
        self.t_start = self.t_last = head["t"]

    def _warmup_text(self, t: float, drone: str, text: str) -> None:
        """A warm-up text folded as the terminal folds them (`fleet.manager.warmup`): one line
        each time the checks the vehicle waits for grow, repeats dropped."""
        texts = self._warmup.setdefault(drone, [])
        names = check_names(texts)
        texts.append(text)
        if check_names(texts) != names:
            self._event(t, "info", WARMING_UP, drone, f"waits for: {', '.join(check_names(texts))}")

    def _event(self, t: float, kind: str, what: str, drone: str | None, detail: str) -> None:
        assert self.t_start is not None
        n, t_s = len(self.events), _r(t - self.t_start)
        self.events.append({"n": n, "t_s": t_s, "kind": kind, "what": what, "drone": drone, "detail": detail})

    def update(self, now: float | None = None) -> None:
        """Follows the contamination to the newest record (or to journal time `now`, every
        record up to then fed), to the end once the run is over."""
        if self.contamination is not None:
            if self.coord is not None and self.coord.finished:
                self.contamination.finish()
            else:
                self.contamination.update(now)

    def finish(self) -> None:
        """No record is to come: follow the contamination to the end."""
        if self.contamination is not None:
            self.contamination.finish()

    # --- the state document ---------------------------------------------------------------------

    def state(self, now: float | None = None, link_ages: Mapping[str, float] | None = None) -> dict:
        """The `/api/state` document at journal time `now` (default: the last record's);
        `link_ages` the live heartbeat ages, else each drone's age since the journal last heard it."""
        now = self.t_last if now is None else now
        coord = self.coord
        doc: dict = {
            "t_s": None if self.t_start is None or now is None else _r(now - self.t_start),
            "phase": "preflight" if coord is None else coord.phase.value,
            "search_s": None,
            "plan": self.plan_file,
            "floor": self._floor_json,
            "drones": [],
            "routes": [],
            "posts": [],
            "contaminated": self._contaminated(),
            "cleared": False,
            "events": len(self.events),
        }
        doc["cleared"] = doc["contaminated"].pop("cleared")
        if coord is None or now is None:
            return doc
        if coord.segment_started_s is not None:
            doc["search_s"] = _r(now - coord.segment_started_s)
        for d in coord.drones.values():
            doc["drones"].append(self._drone(d, now, link_ages))
            if d.active and d.waypoints:
                doc["routes"].append(
                    {
                        "drone": d.id,
                        "waypoints": [[_r(x), _r(y)] for x, y in d.waypoints],
                        "reached": sorted(d.reached),
                        "transit": [[_r(x), _r(y)] for x, y in d.route],
                    }
                )
                doc["posts"] += self._posts(d, coord)
        return doc

    def _drone(self, d: DroneRecord, now: float, link_ages: Mapping[str, float] | None) -> dict:
        p, s = d.position, d.status
        if link_ages is not None and d.id in link_ages:
            age: float | None = link_ages[d.id]
        else:
            age = now - self.heard[d.id] if d.id in self.heard else None
        hold = d.hold
        return {
            "id": d.id,
            "x_m": None if p is None else p.x_m,
            "y_m": None if p is None else p.y_m,
            "alt_m": None if p is None else p.alt_m,
            "role": self._role(d),
            "mode": None if s is None else s.mode,
            "armed": None if s is None else s.armed,
            "battery_pct": None if s is None else s.battery_pct,
            "link_age_s": _r(age, 1) if age is not None else None,
            "lost": d.lost,
            "phase": d.phase.value,
            "reached": len(d.reached),
            "waypoints": len(d.waypoints),
            "holding": None if hold is None else [f"{w.drone}#{w.waypoint}" for w in hold.wait_for],
            "troubles": sorted(k.value for k in d.troubles),
        }

    def _role(self, d: DroneRecord) -> str:
        assert self.coord is not None
        if d.spare or not d.active:
            return SPARE
        if d.lost or d.troubles:
            return STUCK
        if d.hold is not None or (self._static_guard(d) and d.airborne and self.coord.phase in _SEARCH):
            return GUARD
        if d.phase in _FLYING:
            return EXPLORER
        return IDLE

    def _static_guard(self, d: DroneRecord) -> bool:
        """A drone of a team whose plan is one post, held for the whole search."""
        assert self.coord is not None
        return len(d.waypoints) == 1 and sum(x.active for x in self.coord.drones.values()) > 1

    def _posts(self, d: DroneRecord, coord: RunCoordinator) -> list[dict]:
        """The guard posts of `d`'s plan: each hold, or its only waypoint; `held` while it holds it."""
        posts = []
        holding = d.hold
        searching = coord.phase in _SEARCH and not d.lost
        marks: list[tuple[int, tuple[WaitFor, ...], bool]]
        if self._static_guard(d):
            marks = [(0, (), searching and d.airborne)]
        else:
            marks = [
                (h.waypoint, h.wait_for, searching and holding is not None and holding.waypoint == h.waypoint)
                for h in d.map.holds
            ]
        for k, waits, held in marks:
            x, y = d.waypoints[k]
            posts.append(
                {
                    "drone": d.id,
                    "waypoint": k,
                    "x_m": _r(x),
                    "y_m": _r(y),
                    "wait_for": [f"{w.drone}#{w.waypoint}" for w in waits],
                    "held": held,
                    "view": self._view(x, y),
                }
            )
        return posts

    def _view(self, x: float, y: float) -> dict:
        """What a guard at (x, y) sees (the verifier's exact visibility polygon), cached."""
        key = (x, y)
        if key not in self._views:
            assert self.contamination is not None
            space = self.contamination.space
            if not shapely.contains_xy(space.polygon, x, y):
                self._views[key] = {"outer": [], "holes": []}
            else:
                view = Polygon(visibility_ring(space.walls, (x, y))[0]).buffer(0)
                if self.plan.sensor_range_m is not None:
                    view = view.intersection(Point(x, y).buffer(self.plan.sensor_range_m))
                parts = getattr(view, "geoms", [view])
                largest = max(parts, key=lambda g: g.area)
                self._views[key] = polygon_json(largest)
        return self._views[key]

    def _contaminated(self) -> dict:
        if self.contamination is None:
            return {"area_m2": _r(self.floor.polygon.area), "regions": [self._floor_json], "cleared": False}
        c: Contamination = self.contamination.state()
        if self._regions is None or self._regions[0] != c.version:
            raster = self.contamination.space.raster
            self._regions = (c.version, [polygon_json(p) for p in mask_polygons(raster, c.mask)])
        return {
            "area_m2": _r(c.area_m2),
            "regions": self._regions[1],
            "cell_m": self.contamination.space.raster.cell_m,
            "segment": c.segment,
            "followed_s": _r(c.followed_s),
            "cut_s": _r(c.cut_s),
            "problem": c.problem,
            "cleared": c.cleared,
        }


def _info_detail(rec: dict) -> str:
    """One line for an `info` record of the journal."""
    if rec.get("what") == "contamination":
        return " ".join(line.strip() for line in rec.get("lines", []))
    if "results" in rec:
        return ", ".join(f"{r['drone']} {'OK' if r['ok'] else 'FAILED'}" for r in rec["results"])
    return str(rec.get("detail") or rec.get("plan") or "")
