"""`OUTDIR/run.jsonl`: everything a live run did, one JSON object a line, flushed as it happens.

Every line has `t` (seconds, the coordinator's clock: wall time) and `kind`:

    run      first line: format, plan file, environment, sensor_range_m, origin, vehicles, spares, config
    event    `event`: a coordinator input (telemetry in plan-local metres, command results, operator,
             `Replanned` with the new plan's file, mission map, waypoints and transit routes);
             `heard`: when the vehicle said it, if well before `t` (the pre-flight stage's telemetry)
    poll     the coordinator was polled and decided something; the `command` / `note` lines follow
    command  `command`: what was sent to a vehicle
    note     `note`: a decision or trouble (search started, reached, hold released, halted ...)
    deliberation  `message`: one protocol message of a live re-planning (from, to, t_s, type, content)
    info     anything else the driver reports (pre-flight, upload results, re-plans, the contamination report)

Feeding a fresh coordinator the `event` and `poll` lines in order (`replay`) gives back the
state of the run that wrote them: a restarted manager resumes from there. `flown_tracks` turns
the journal into what was flown (`pursuit-tracks/1` tracks, seconds from the search's start):
by default the positions the vehicles reported (`Position`: each autopilot's own estimate,
which it keeps on the waypoints), or with `TrackKind.TRUE` where simulated vehicles really
were (`TruePosition`, from ArduPilot SITL's SIMSTATE), so that a plan robust to a position
error is judged where the drones really flew.

After a re-plan the search starts again ("search started", plan N): the new plan clears the
whole floor from scratch, so what is checked is its segment alone, from its start with every
point contaminated, flown by its team. That is never better than the truth: whatever was
cleared before can only help, and any contamination from before simply stays possible.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from enum import Enum
from pathlib import Path

from fleet.errors import FleetInputError
from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import DISARMED, NoteKind, event_from_json
from fleet.manager.relief import parse_started
from planner.floors import json_text
from planner.floors.floorplan import floor_from_rings
from planner.plan_file import Plan, read_plan
from planner.verifier.swaps import SwapCheck, flown_swap
from planner.verifier.tracks import Track, TrackSet
from planner.verifier.tracks import read_checkable as read_plan_or_tracks

FORMAT = "labyrinth-run-journal/1"


class TrackKind(str, Enum):
    """Which positions of a journal make the flown tracks."""

    REPORTED = "reported"  # the vehicles' own estimates (GLOBAL_POSITION_INT: `Position`)
    TRUE = "true"  # the simulator's truth (SITL's SIMSTATE: `TruePosition`)


_TRACK_EVENTS = {TrackKind.REPORTED: "Position", TrackKind.TRUE: "TruePosition"}


class Journal:
    """Appends records to a journal file, flushing each one."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            _drop_torn_tail(self.path)
            self._file = self.path.open("a", encoding="utf-8")
        except OSError as exc:
            raise FleetInputError(f"{self.path}: cannot write the journal: {exc.strerror}") from None

    def write(self, kind: str, t: float, **fields) -> None:
        self._file.write(json.dumps({"t": t, "kind": kind, **fields}) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _drop_torn_tail(path: Path) -> None:
    """A manager killed mid-write leaves a last line without its newline: drop it (as
    `read_journal` does), so that a resumed run's lines start on lines of their own."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def read_journal(path: str | Path) -> list[dict]:
    """The records of a journal; a torn last line (the writer died mid-line) is dropped."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise FleetInputError(f"{path}: cannot read the journal: {exc.strerror}") from None
    records = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rec = json_text.loads(line)
            if not isinstance(rec, dict) or "t" not in rec or "kind" not in rec:
                raise ValueError("not a journal record")
        except ValueError as exc:
            if n == len(lines):
                break
            raise FleetInputError(f"{path}:{n}: bad journal line: {exc}") from None
        records.append(rec)
    if not records or records[0]["kind"] != "run" or records[0].get("format") != FORMAT:
        raise FleetInputError(f"{path}: not a {FORMAT} file (its first line must be the run record)")
    return records


def replay(records: Iterable[dict], coordinator: RunCoordinator) -> None:
    """Feeds the journaled events and polls to `coordinator` (its outputs are dropped: they
    were executed by the run that wrote them)."""
    for rec in records:
        if rec["kind"] == "event":
            coordinator.handle(event_from_json(rec["event"]), rec["t"])
        elif rec["kind"] == "poll":
            coordinator.poll(rec["t"])
    coordinator.notes()


@dataclass(frozen=True)
class Flown:
    """What a journal says was flown."""

    tracks: TrackSet
    search_started_t: float | None  # journal time of the search's t = 0 (of the last plan flown)
    search_complete_s: float | None  # seconds after the start when every drone was done
    lost: dict[str, float]  # drone -> seconds after the start its track ends (lost, rebooted)
    plan_index: int = 1  # the plan of the segment checked (1: plan.json; N: replan-N)


def _note_times(records: Sequence[dict], what: NoteKind) -> list[dict]:
    return [r for r in records if r["kind"] == "note" and r["note"].get("what") == what]


_DISARMED = {k.value for k in DISARMED}


def _cut_times(records: Sequence[dict], t0: float, drones: set[str]) -> dict[str, float]:
    """Drone -> seconds after the start from which its positions no longer count: a lost one's
    last report before the loss, a disarmed one's (rebooted, landed, crashed) last airborne
    position before that was noticed (it is on the ground, or falling)."""
    cut: dict[str, float] = {}
    last_heard: dict[str, float] = {}
    last_airborne: dict[str, float] = {}
    for r in records:
        if r["kind"] == "note" and r["note"].get("kind") in _DISARMED and r["t"] >= t0 and r["note"]["drone"] in drones:
            drone = r["note"]["drone"]
            cut.setdefault(drone, max(last_airborne.get(drone, t0), t0) - t0)
        if r["kind"] != "event":
            continue
        ev = r["event"]
        drone = ev.get("drone")
        if ev["type"] == "LinkLost" and r["t"] >= t0 and drone in drones:
            cut.setdefault(drone, max(last_heard.get(drone, t0), t0) - t0)
        elif ev["type"] in ("Position", "Status"):
            last_heard[drone] = r["t"]
            if ev["type"] == "Position" and ev["alt_m"] > 0.2:
                last_airborne[drone] = r["t"]
    return cut


def _search_ends(records: Sequence[dict], t0: float, complete_t: float) -> dict[str, float]:
    """Drone -> seconds after the start when it left the search: its first change of mode
    reported after the search was complete or aborted (to RTL or LAND; it holds at its last
    waypoint until then, so the positions reported until then are the search's)."""
    mode_at: dict[str, str] = {}
    ends: dict[str, float] = {}
    for r in records:
        if r["kind"] != "event" or r["event"]["type"] != "Status":
            continue
        ev = r["event"]
        drone = ev["drone"]
        if r["t"] > complete_t and drone in mode_at and ev["mode"] != mode_at[drone]:
            ends.setdefault(drone, r["t"] - t0)
        mode_at[drone] = ev["mode"]
    return ends


def _segment(records: Sequence[dict], t0: float, head: dict) -> tuple[int, list[str]]:
    """The plan flown from `t0` and its drones: the last re-plan before then, else the first."""
    replans = [
        r["event"] for r in records if r["kind"] == "event" and r["event"]["type"] == "Replanned" and r["t"] <= t0
    ]
    if not replans:
        return 1, list(head["vehicles"])
    return replans[-1]["index"], [d["id"] for d in replans[-1]["mission_map"]["drones"]]


def flown_tracks(
    records: Sequence[dict], *, until_s: float | None = None, track: TrackKind = TrackKind.REPORTED
) -> Flown:
    """Each drone's positions from the search's start (its last position before the start at
    t = 0) to its end (at its last waypoint when every drone was: the flight home is no part
    of it), `until_s` seconds after the start at most; after re-plans, those of the last plan
    flown from its own start (see the module doc). A drone lost (until it was last heard) or
    rebooted (until its last airborne position) stops watching, which tracks cannot say (a
    track's drone stays at its last point), so every track ends there: what is checked is the
    state at that moment, never better than the truth. A relief sees from its start ("relief
    started"), a relieved drone until it left its post ("relieved"): on the ground, or on its
    way to land, neither watches; it is airborne (`Track.down_s`, for the closest approach)
    until it "landed". Raises FleetInputError when the search
    never started, or when it holds no positions of the `track` kind (true ones: of any drone of
    the segment)."""
    head = records[0]
    started = _note_times(records, NoteKind.SEARCH_STARTED)
    if not started:
        raise FleetInputError("the journal's search never started: nothing was flown")
    t0 = started[-1]["t"]
    plan_index, drones = _segment(records, t0, head)
    drones += [  # spares relieving a guard live watch from their stand-off
        r["note"]["drone"]
        for r in _note_times(records, NoteKind.RELIEF_STARTED)
        if r["t"] >= t0 and r["note"]["drone"] not in drones and parse_started(r["note"]["detail"]) is not None
    ]
    complete = _note_times(records, NoteKind.SEARCH_COMPLETE)
    over = complete or _note_times(records, NoteKind.ABORTED)
    ends = _search_ends(records, t0, over[0]["t"]) if over else {}
    lost = _cut_times(records, t0, set(drones))
    if lost:
        until_s = min(min(lost.values()), until_s if until_s is not None else math.inf)
    points: dict[str, list[tuple[float, float, float]]] = {d: [] for d in drones}
    wanted = _TRACK_EVENTS[track]
    for r in records:
        if r["kind"] != "event" or r["event"]["type"] != wanted:
            continue
        ev = r["event"]
        drone = ev["drone"]
        t = max(r["t"] - t0, 0.0)
        if drone not in points or (until_s is not None and t > until_s) or t > ends.get(drone, math.inf):
            continue
        pts = points[drone]
        if pts and t <= pts[-1][0]:
            pts[-1] = (pts[-1][0], ev["x_m"], ev["y_m"])
        else:
            pts.append((t, ev["x_m"], ev["y_m"]))
    up = {r["note"]["drone"]: r["t"] - t0 for r in _note_times(records, NoteKind.RELIEF_STARTED) if r["t"] >= t0}
    down = {r["note"]["drone"]: r["t"] - t0 for r in _note_times(records, NoteKind.RELIEVED) if r["t"] >= t0}
    landed = {
        r["note"]["drone"]: r["t"] - t0
        for r in _note_times(records, NoteKind.LANDED)
        if r["t"] >= t0 and r["note"]["drone"] in down
    }
    tracks = tuple(
        Track(d, tuple(p[0] for p in pts), tuple((p[1], p[2]) for p in pts), up.get(d), down.get(d), landed.get(d))
        for d, pts in points.items()
        if pts
    )
    if not tracks and track is TrackKind.TRUE:
        raise FleetInputError("the journal holds no true positions (SIMSTATE: only ArduPilot SITL sends them)")
    untold = [d for d, pts in points.items() if not pts]
    if untold and track is TrackKind.TRUE:  # checked without them, the team would be judged a drone short
        raise FleetInputError(
            f"the journal holds no true positions of {', '.join(untold)} (SIMSTATE: only ArduPilot SITL sends "
            "them): where the team really flew cannot be checked"
        )
    if not tracks:
        raise FleetInputError("the journal holds no positions")
    env = head["environment"]
    floor = floor_from_rings(env["outer"], env.get("holes", []), name="journal")
    return Flown(
        TrackSet(floor, tracks, head.get("sensor_range_m")),
        t0,
        complete[0]["t"] - t0 if complete else None,
        lost,
        plan_index,
    )


def teams_on_one_clock(
    journals: Mapping[str, str | Path], track: TrackKind = TrackKind.REPORTED
) -> dict[str, tuple[Track, ...]]:
    """The tracks of teams flown at the same time (a building's levels, one journal each) on
    one clock: t = 0 at the earliest search start, every team shifted by when its own search
    really started (the journals' wall-clock times), so teams flown one after the other are
    judged as they flew. A team watches only from its start (`takeoff_s`) until its search was
    complete (`landing_s`: it lands then); one whose search never completed until its tracks end."""
    flown = {team: flown_tracks(read_journal(path), track=track) for team, path in journals.items()}
    starts = {team: f.search_started_t for team, f in flown.items() if f.search_started_t is not None}
    t0 = min(starts.values(), default=0.0)
    out = {}
    for team, f in flown.items():
        shift = starts.get(team, t0) - t0
        moved = []
        for tr in f.tracks.tracks:
            end = f.search_complete_s if f.search_complete_s is not None else tr.t_s[-1]
            if tr.landing_s is not None:  # a relieved drone left earlier
                end = min(end, tr.landing_s)
            takeoff = shift + (tr.takeoff_s or 0.0)
            moved.append(
                Track(
                    tr.drone,
                    tuple(t + shift for t in tr.t_s),
                    tr.xy,
                    takeoff if takeoff > 0 else tr.takeoff_s,
                    shift + max(end, tr.takeoff_s or 0.0),
                )
            )
        out[team] = tuple(moved)
    return out


def read_flown(path: str | Path, track: TrackKind = TrackKind.REPORTED) -> TrackSet:
    """The tracks flown according to the journal at `path` (what `fleet verify` checks), with
    the swaps flown and the separation asked when the first plan (OUTDIR/plan.json beside the
    journal) has them."""
    records = read_journal(path)
    flown = flown_tracks(records, track=track)
    live = live_swaps(records)
    plan_path = Path(path).parent / "plan.json"
    if flown.plan_index != 1 or not plan_path.exists():
        return replace(flown.tracks, swaps=live) if live else flown.tracks
    plan = read_plan(plan_path)
    return replace(flown.tracks, swaps=flown_swaps(records, plan) + live, separation_m=plan.separation_m)


def flown_swaps(records: Sequence[dict], plan: Plan) -> tuple[SwapCheck, ...]:
    """Each relief of `plan` whose relieved drone left its post ("relieved"): did its relief
    reach its stand-off ("reached" that waypoint) first?"""

    def when(what: NoteKind, drone: str, detail: str = "") -> float | None:
        return next(
            (
                r["t"]
                for r in _note_times(records, what)
                if r["note"]["drone"] == drone and r["note"]["detail"].startswith(detail)
            ),
            None,
        )

    out = []
    for relief in plan.reliefs:
        left = when(NoteKind.RELIEVED, relief.relieved)
        if left is None:
            continue
        at = plan.drone(relief.relieved).waypoints[relief.waypoint]
        arrived = when(NoteKind.REACHED, relief.relief, f"waypoint {relief.approach_waypoint} ")
        out.append(flown_swap(relief.relief, relief.relieved, (at.x, at.y), arrived, left))
    return tuple(out)


def live_swaps(records: Sequence[dict]) -> tuple[SwapCheck, ...]:
    """Each live relief (`fleet.manager.relief`: a guard low on battery) whose guard was told
    to leave its post ("relieved"): did its relief reach its stand-off ("relief started")
    before the guard left, its first position reported from then on farther than the position
    error (at least 0.1 m) from the post?"""
    config = records[0].get("config", {})
    away_m = max(config.get("position_error_m", 0.0), 0.1)
    out = []
    for r in _note_times(records, NoteKind.RELIEF_STARTED):
        named = parse_started(r["note"]["detail"])
        if named is None:
            continue
        guard, post = named
        told = next((x["t"] for x in _note_times(records, NoteKind.RELIEVED) if x["note"]["drone"] == guard), None)
        if told is None:
            continue
        left = next(
            (
                x["t"]
                for x in records
                if x["kind"] == "event"
                and x["event"]["type"] == "Position"
                and x["event"]["drone"] == guard
                and x["t"] >= told
                and math.dist((x["event"]["x_m"], x["event"]["y_m"]), post) > away_m
            ),
            told,
        )
        out.append(flown_swap(r["note"]["drone"], guard, post, r["t"], left))
    return tuple(out)


def read_checkable(path: str | Path, track: TrackKind = TrackKind.REPORTED) -> Plan | TrackSet:
    """What `fleet verify` checks: a live run's journal (`*.jsonl`) as the tracks it flew (its
    `track`), or a pursuit-plan/1 or pursuit-tracks/1 file as the verifier reads it (reported
    tracks only)."""
    if Path(path).suffix == ".jsonl":
        return read_flown(path, track)
    if track is not TrackKind.REPORTED:
        raise FleetInputError(f"{path}: --track {track.value} is for a live run's journal (run.jsonl)")
    return read_plan_or_tracks(path)
