"""Live guard relief on a low battery: make-before-break, no re-plan.

A drone of the search holding its post (its last waypoint, or a guard hold it is at, within
the position error) that reports its battery below `RunConfig.low_battery_pct` (SYS_STATUS), or
whose autopilot says its battery failsafe, is relieved by a spare on the ground, if one can be
there in time:
- the spare (the nearest to the post) takes off and flies the route `route(post, spare)` gives
  (`planner.endurance.StandOffs`: a stand-off the separation from the post seeing the most of
  what the post robustly sees, and a landing point out of its way) to the stand-off;
- once it is there (within the position error and settled, as readiness is judged) it watches
  ("relief started"), and only then the guard leaves ("relieved") in GUIDED for the landing
  point, and lands there;
- from the guard's departure the spare counts in the team in its place; once the guard has
  landed (disarmed at its landing point, the separation from the post) the spare takes the
  post (airborne, the two keep the separation but for the position error), and holds it as
  the guard would have: to the end, or, at a hold, until what the hold waits for happened,
  then it flies the rest of the guard's route in GUIDED, point by point, holding where the
  guard's mission holds, each waypoint reached counted as the guard's (teammates waiting for
  the guard's progress wait for it).
In time: the spare's take-off allowance, its transit at plan speed, the settling, the guard's
exit and its descent all fit the battery left, the time the reported charge, at its drain since
it was first heard armed (on the vehicle's clock), takes to fall to `battery_floor_pct`. A
drain not seen yet (the charge has not dropped) counts as in time. Otherwise, with no spare,
or a drone that is not holding (flying its route, or before the search): the low battery is
trouble, as before, and the team re-plans.

Decisions use journaled events only (positions, statuses, texts): a replayed coordinator given
the same `route` relieves alike. The journal's notes carry the swap: "relief started" (its
detail says whose post, `started_detail`) and the guard's "relieved"; `fleet verify run.jsonl`
checks it (`fleet.manager.journal.live_swaps`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Protocol

from fleet.manager.events import AutopilotText, Command, NoteKind, SetMode, TroubleKind
from fleet.manager.holds import Reached, waits_met
from fleet.manager.run_state import DronePhase, DroneRecord, RunConfig, RunPhase
from mavlink_io.firmware import Intent
from missions.mission_map import MissionMap
from planner.endurance import StandOff
from planner.errors import PlannerError
from planner.points import Point

TAKEOFF_S = 10.0  # GUIDED, arming, the take-off command and the climb start (ArduCopter SITL: 2-5 s)
CLIMB_M_S = 1.0  # slower than ArduCopter's WPNAV_SPEED_UP (2.5 m/s)
LAND_M_S = 0.5  # ArduCopter's LAND_SPEED (50 cm/s)
# ArduCopter 4.8 "Battery failsafe"; PX4 v1.12 "Low battery level! Return advised", "Critical battery level!"
_FAILSAFE = re.compile(r"battery.*failsafe|failsafe.*battery|low battery|critical battery", re.IGNORECASE)
_NUM = r"(-?\d+(?:\.\d+)?)"
_STARTED = re.compile(rf"^at its stand-off \({_NUM}, {_NUM}\) for (\S+)'s post \({_NUM}, {_NUM}\)$")


class RunCoordinator(Protocol):
    """What a relief reads and does of `fleet.manager.coordinator.RunCoordinator`."""

    phase: RunPhase
    drones: dict[str, DroneRecord]
    config: RunConfig
    mission_map: MissionMap

    def _note(self, what: NoteKind, drone: str | None = None, detail: str = "") -> None: ...

    def _send(self, cmd: Command) -> None: ...

    def _goto(self, d: DroneRecord, xy: Point, now: float) -> None: ...

    def _goto_start(self, d: DroneRecord, now: float) -> None: ...

    def _at(self, d: DroneRecord, k: int) -> bool: ...

    def _reached(self) -> Reached: ...

    def _check_cleared(self, now: float) -> None: ...


class Step(Enum):
    TO_STAND_OFF = "to its stand-off"
    STANDING_BY = "standing by"  # at its stand-off; the guard is leaving
    LANDING = "landing"  # the guard lands at its landing point
    TO_POST = "to the post"
    HOLDING = "holding"  # at the guard's waypoint `at`, until its hold's waits are met (or to the end)
    ON_ROUTE = "on the guard's route"  # flying to the guard's waypoint `at`


@dataclass
class Relief:
    spare: str
    guard: str
    stand_off: StandOff
    at: int  # the guard's waypoint: its post, then those of its route the relief flies
    step: Step = Step.TO_STAND_OFF


def started_detail(guard: str, stand_off: Point, post: Point) -> str:
    return (
        f"at its stand-off ({stand_off[0]:.2f}, {stand_off[1]:.2f}) for {guard}'s post ({post[0]:.2f}, {post[1]:.2f})"
    )


def parse_started(detail: str) -> tuple[str, Point] | None:
    """The guard and its post a live relief's "relief started" names (None: a planned relief's)."""
    m = _STARTED.match(detail)
    return None if m is None else (m.group(3), (float(m.group(4)), float(m.group(5))))


def is_battery_failsafe(ev: AutopilotText) -> bool:
    return bool(_FAILSAFE.search(ev.text))


class LiveReliefs:
    """The coordinator's live reliefs (`route`: None, no live reliefs: a low battery re-plans)."""

    def __init__(self, route: Callable[[Point, Point], StandOff] | None):
        self.route = route
        self.reliefs: dict[str, Relief] = {}  # by spare
        self._first: dict[str, tuple[float, int]] = {}  # drone -> (vehicle time, charge) first heard armed

    def _of_guard(self, guard: str) -> Relief | None:
        return next((r for r in self.reliefs.values() if r.guard == guard), None)

    def moving(self, drone: str) -> bool:
        """A spare on its way (its GoTo resent until it is there)."""
        r = self.reliefs.get(drone)
        return r is not None and r.step in (Step.TO_STAND_OFF, Step.TO_POST, Step.ON_ROUTE)

    def sample(self, d: DroneRecord, pct: int, now: float) -> None:
        self._first.setdefault(d.id, (_clock(d, now), pct))

    def left_s(self, d: DroneRecord, pct: int, floor_pct: int, now: float) -> float:
        """Seconds until the charge falls to `floor_pct` at its drain so far (inf: none seen)."""
        t0, pct0 = self._first.get(d.id, (_clock(d, now), pct))
        dt = _clock(d, now) - t0
        if pct0 <= pct or dt <= 0:
            return math.inf
        return max(0.0, (pct - floor_pct) * dt / (pct0 - pct))

    def relieve(self, c: RunCoordinator, d: DroneRecord, why: str, now: float) -> str | None:
        """`d`'s battery is at its reserve (`why`): None if a relief is on its way (started now
        or before, or `d` already relieved), else why not (then it is trouble)."""
        mine = self._of_guard(d.id)
        if mine is not None and mine.step is Step.TO_STAND_OFF and _post(c, d) != mine.at:
            return f"it left its post before {mine.spare} arrived"
        if mine is not None:
            return None
        if self.route is None or d.id in self.reliefs:
            return ""
        k = _post(c, d)
        if k is None:
            return ""  # not holding a post of the search: the team re-plans
        post = d.waypoints[k]
        spares = [  # on the ground, healthy (a link lost a while and heard again will do)
            x
            for x in c.drones.values()
            if x.spare and not x.lost and x.troubles <= {TroubleKind.LOST} and x.position is not None and not x.airborne
        ]
        if not spares:
            return "no spare to relieve it"
        spare = min(spares, key=lambda x: math.dist(post, _xy(x)))
        try:
            way = self.route(post, _xy(spare))
        except PlannerError as exc:
            return f"no relief: {exc}"
        cfg, speed = c.config, c.mission_map.speed_m_s
        needed_s = (
            TAKEOFF_S
            + cfg.altitude_m / CLIMB_M_S
            + way.transit_m / speed
            + cfg.settle_s
            + math.dist(way.post, way.landing) / speed
            + cfg.altitude_m / LAND_M_S
        )
        pct = d.status.battery_pct if d.status is not None and d.status.battery_pct is not None else None
        left_s = math.inf if pct is None else self.left_s(d, pct, cfg.battery_floor_pct, now)
        if needed_s > left_s:
            return f"{spare.id} needs {needed_s:.0f} s to relieve it, its battery has {left_s:.0f} s left"
        self.reliefs[spare.id] = Relief(spare.id, d.id, way, k)
        spare.spare = False
        spare.waypoints = (way.stand_off, way.post)
        spare.route = list(way.corners)
        spare.phase = DronePhase.GUIDED
        left = "" if math.isinf(left_s) else f", about {left_s:.0f} s left"
        c._note(
            NoteKind.RELIEF_TAKING_OFF,
            spare.id,
            f"relieves {d.id} at its post ({post[0]:.2f}, {post[1]:.2f}), battery {why}{left}: "
            f"to a stand-off {way.transit_m:.1f} m away, about {needed_s:.0f} s",
        )
        c._send(SetMode(spare.id, Intent.GUIDED))
        return None

    def arrived(self, c: RunCoordinator, d: DroneRecord, now: float) -> bool:
        """`d`, staging, is at its waypoint 0: a relief's stand-off or post (True: handled here)."""
        r = self.reliefs.get(d.id)
        if r is None:
            return False
        guard = c.drones[r.guard]
        if r.step is Step.TO_STAND_OFF:
            r.step = Step.STANDING_BY
            d.phase = DronePhase.READY
            c._note(NoteKind.RELIEF_STARTED, d.id, started_detail(r.guard, r.stand_off.stand_off, r.stand_off.post))
            if guard.lost or _post(c, guard) != r.at:
                return True  # the guard is gone or the search over: nothing to hand over
            x, y = r.stand_off.landing
            c._note(NoteKind.RELIEVED, guard.id, f"{d.id} stands by: it leaves its post to land at ({x:.2f}, {y:.2f})")
            guard.active = False
            d.active = True  # in the team in its place
            guard.route = [r.stand_off.landing]
            guard.phase = DronePhase.HOMING
            c._send(SetMode(guard.id, Intent.GUIDED))
            c._goto(guard, r.stand_off.landing, now)
        elif r.step in (Step.TO_POST, Step.ON_ROUTE):
            x, y = guard.waypoints[r.at]
            c._note(NoteKind.REACHED, d.id, f"{r.guard}'s waypoint {r.at} ({x:.2f}, {y:.2f}): it holds it")
            guard.reached.setdefault(r.at, now)
            r.step = Step.HOLDING
            d.phase = DronePhase.READY
            self._go_on(c, r, now)
        return True

    def poll(self, c: RunCoordinator, now: float) -> None:
        """Reliefs holding a hold of the guard's route go on once its waits are met."""
        for r in self.reliefs.values():
            if r.step is Step.HOLDING and c.phase is RunPhase.SEARCHING:
                self._go_on(c, r, now)

    def _go_on(self, c: RunCoordinator, r: Relief, now: float) -> None:
        """At the guard's waypoint `r.at`: on to the next once its hold (if any) is released;
        at the last, finished."""
        guard, d = c.drones[r.guard], c.drones[r.spare]
        hold = guard.map.hold_at(r.at)
        if hold is not None and not waits_met(hold, c._reached()):
            return
        if r.at == len(guard.waypoints) - 1:
            if d.phase is not DronePhase.FINISHED:
                d.phase = DronePhase.FINISHED
                c._check_cleared(now)
            return
        r.at += 1
        r.step = Step.ON_ROUTE
        d.waypoints = (guard.waypoints[r.at],)
        d.phase = DronePhase.STAGING
        c._goto_start(d, now)

    def guard_landing(self, c: RunCoordinator, d: DroneRecord, now: float) -> bool:
        """`d`, flying a route, got to its end: a relieved guard at its landing point lands
        there (True: handled here)."""
        r = self._of_guard(d.id)
        if r is None or r.step is not Step.STANDING_BY or c.phase is not RunPhase.SEARCHING:
            return False
        r.step = Step.LANDING
        c._send(SetMode(d.id, Intent.LAND))
        d.phase = DronePhase.ENDING
        return True

    def on_status(self, c: RunCoordinator, d: DroneRecord, now: float) -> None:
        """A relieved guard landed: its relief takes the post."""
        r = self._of_guard(d.id)
        if (
            r is None
            or r.step is not Step.LANDING
            or d.phase is not DronePhase.LANDED
            or c.phase is not RunPhase.SEARCHING
        ):
            return
        spare = c.drones[r.spare]
        r.step = Step.TO_POST
        spare.waypoints = (d.waypoints[r.at],)
        spare.phase = DronePhase.STAGING
        c._goto_start(spare, now)


def _post(c: RunCoordinator, d: DroneRecord) -> int | None:
    """The waypoint `d` holds in the search: its last (finished there), or the guard hold it is
    at, within the position error; None if it is not holding one."""
    if c.phase is not RunPhase.SEARCHING or not d.active or not d.airborne:
        return None
    if d.phase is DronePhase.FINISHED:
        return len(d.waypoints) - 1
    hold = d.hold
    if d.phase is DronePhase.FLYING and hold is not None and c._at(d, hold.waypoint):
        return hold.waypoint
    return None


def _clock(d: DroneRecord, now: float) -> float:
    return d.position.time_s if d.position is not None and d.position.time_s is not None else now


def _xy(d: DroneRecord) -> Point:
    assert d.position is not None
    return (d.position.x_m, d.position.y_m)
