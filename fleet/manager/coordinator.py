"""`RunCoordinator`: the live search as a sans-IO state machine.

`handle(event, now)` takes telemetry, command results and operator actions (`events`);
`poll(now)` returns the vehicle commands to execute; `next_deadline()` says when to poll
again; `notes()` drains what it decided (for the journal and the display). `now` is any
clock in seconds that keeps running across restarts (the driver uses wall time), so a
coordinator fed the journal's events again reaches the same state (`fleet.manager.journal`).

Run phases:
    STARTING   --every drone READY at its waypoint 0-->  SEARCHING  (t = 0 of the search)
               (gated, `RunConfig.gated`: a note TEAM_READY, then SEARCHING only on `Go`)
    SEARCHING  --every drone reached its last waypoint-->  FINISHING --all landed--> DONE
    SEARCHING  <--pause / resume-->  PAUSED
    SEARCHING  --trouble, re-planning on-->  REPLANNING  (every vehicle holds)
    REPLANNING --Replanned-->  RESTAGING --every team drone READY at its new waypoint 0-->
               SEARCHING (a new segment: t = 0 of the new plan)
    REPLANNING --ReplanFailed-->  HALTED;  SEARCHING --trouble, re-planning off--> HALTED
    HALTED     --resume-->  SEARCHING;   any phase --abort-->  ABORTED
Each drone: IDLE -> GUIDED -> ARMING -> CLIMBING -> STAGING (GoTo its transit corners, then
waypoint 0) -> READY -> STARTING (SetCurrent first item, AUTO) -> FLYING -> FINISHED ->
ENDING -> LANDED. With `End.HOME`, FINISHED -> HOMING (GUIDED, GoTo each point of the flyable
route `homing(drone, here, home)` gives, home being where it took off: its first position
heard) -> ENDING (LAND there); with no route home, on an abort, or in trouble, it lands where
it is. A spare stays IDLE on the ground until a `Replanned` gives it a mission.

Re-planning happens outside: in REPLANNING, `replan_need()` says what the driver must plan
for (the team still able to fly, the spares, where they are); the driver answers with a
`Replanned` (the new missions are on the vehicles) or a `ReplanFailed` event. The drones of
the new plan are the team ("active"); the others (lost, in trouble, not needed) are left out.

A plan waypoint k of drone D counts as reached only on evidence from the vehicle: its
MISSION_ITEM_REACHED for `reach_seq[k]`, a position within `accept_radius_m` while it flies
to that item, or its MISSION_CURRENT moving past that item by itself (we only ever move the
current item from a hold to the item right after it, so a later current item means the
vehicle got past k). Being told to go there is never evidence, and neither is waited for what
ArduCopter never sends (MISSION_ITEM_REACHED for NAV_TAKEOFF, or for NAV_LOITER_UNLIM, which
never completes). A guard hold is released (SetCurrent to `resume_seq`) when the guard's
MISSION_CURRENT is the hold item, it is at its post, and every `wait_for` event has been
reached (the rule and the holds' bookkeeping: `fleet.manager.holds`). A guard at its hold is
never "stuck".

"At" a point, for a plan robust to a position error M > 0 (`RunConfig.position_error_m`): within
M of it and settled (its reported speed below `settle_speed_m_s` for `settle_s` of the vehicle's
own clock). That is what readiness at waypoint 0 and holding a guard post (its waypoint
reached, its hold released) need: a drone still moving, or farther than M, is not where the
plan's views hold. A point plan (M = 0) promises nothing off its points and keeps the
acceptance radius, unsettled.

A drone disarmed while it should fly is in trouble: REBOOTED if it is seen booting again
(`Rebooted`) within `disarm_grace_s`, else LANDED (on the ground: ArduCopter's LOITER
without RC comes down by itself) or CRASHED (disarmed in the air).

Reliefs (plans fitted to an endurance, `planner.endurance`): a drone whose map has a
`launch` stays on the ground when the search starts and takes off once the search has run its
`after_s` on the vehicles' own clock (the team's first drone's, which a speed-up runs faster)
and the drone it relieves is within its transit time of the hand-over point along its route
(at plan speed: a drone running late does not keep its relief waiting on its battery); it
stages at its waypoint 0 (the spares' pad), then starts its mission ("relief started").
A relieved drone (`lands`) holds its post, its last hold, until its relief has arrived at its
stand-off (the hold waits for that, released as any guard hold is: make-before-break), then
leaves it ("relieved") for its landing point, out of the relief's way, and lands there
(the relief's stand-off waits for that before it takes the post); landed, it counts as finished.
A drone holding its post whose battery runs low is relieved live by a spare, make-before-break,
with no re-plan, when one can be there in time (`fleet.manager.relief`, given `relief_route`).

The autopilot's own words (`AutopilotText`: WARNING or worse) are noted as they come; one
saying it will not fly its mission (PX4's "Mission rejected: ...") is trouble at once
(`mission rejected`), before the search started an abort, rather than a later "stuck". So is
a breach of the vehicle's geofence (`FenceBreached`: it left the building, and its autopilot
brakes or lands).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

from fleet.manager.events import (
    DISARMED,
    Arm,
    AutopilotText,
    Command,
    CommandDone,
    Event,
    FenceBreached,
    Go,
    GoTo,
    ItemReached,
    LinkLost,
    LinkRegained,
    MissionCurrent,
    Note,
    NoteKind,
    Operator,
    OperatorAction,
    Position,
    Rebooted,
    ReplanFailed,
    Replanned,
    SetCurrent,
    SetMode,
    Status,
    Takeoff,
    Trouble,
    TroubleKind,
    TruePosition,
)
from fleet.manager.holds import GuardHolds, Reached, waits_for, waits_met
from fleet.manager.relief import LiveReliefs, is_battery_failsafe
from fleet.manager.run_state import DronePhase, DroneRecord, DroneView, ReplanNeed, RunConfig, RunPhase
from mavlink_io.firmware import Intent
from missions.mission import End
from missions.mission_map import DroneMap, Launch, MissionMap
from planner.endurance import StandOff
from planner.errors import PlannerError
from planner.points import Point


class RunCoordinator:
    def __init__(
        self,
        mission_map: MissionMap,
        waypoints: Mapping[str, Sequence[tuple[float, float]]],
        config: RunConfig,
        *,
        spares: Sequence[str] = (),
        replan: bool = False,
        homing: Callable[[str, Point, Point], Sequence[Point]] | None = None,
        relief_route: Callable[[Point, Point], StandOff] | None = None,
    ):
        self.config = config
        self.mission_map = mission_map
        self.replan = replan
        self.homing = homing  # End.HOME: the points of a flyable route from here to home (home last)
        self.reliefs = LiveReliefs(relief_route)  # live reliefs of guards low on battery
        self.phase = RunPhase.STARTING
        self.drones = {e.drone: DroneRecord(e, waypoints[e.drone]) for e in mission_map.drones}
        for s in spares:
            self.drones[s] = DroneRecord(DroneMap(s, 0, (), (), 0, "", ""), (), spare=True)
        self.plan_index = 1
        self.replan_serial = 0
        self.replan_troubles: list[Trouble] = []
        self.segment_started_s: float | None = None
        self.search_started_s: float | None = None
        self.search_cleared_s: float | None = None
        self.halt: Trouble | None = None
        self._phase_before_pause = RunPhase.SEARCHING
        self._out: list[Command] = []
        self._notes: list[Note | Trouble] = []
        self._pending: dict[int, Command] = {}
        self._next_id = 1
        self._started = False
        self._clock0: tuple[str, float] | None = None  # a drone and its own clock at the search's start
        self._go = not config.gated  # may the first plan start once the team is ready
        self.team_ready = False  # every drone of a gated team at its waypoint 0 (TEAM_READY noted)

    # --- outputs ----------------------------------------------------------------------------

    def _send(self, cmd: Command) -> None:
        cmd = replace(cmd, command_id=self._next_id)
        self._next_id += 1
        if not isinstance(cmd, GoTo):
            self._pending[cmd.command_id] = cmd
        self._out.append(cmd)

    def _note(self, what: NoteKind, drone: str | None = None, detail: str = "") -> None:
        self._notes.append(Note(what, drone, detail))

    def notes(self) -> list[Note | Trouble]:
        out, self._notes = self._notes, []
        return out

    def pending(self) -> list[Command]:
        """Commands sent but not yet answered (a restarted driver sends them again)."""
        return list(self._pending.values())

    def view(self) -> list[DroneView]:
        return [
            DroneView(
                d.id, d.phase, d.lost, d.position, d.status, d.current_seq, len(d.reached), len(d.waypoints), d.hold
            )
            for d in self.drones.values()
        ]

    def reached(self, drone: str) -> dict[int, float]:
        """Plan waypoints of `drone` reached so far -> when the evidence arrived."""
        return dict(self.drones[drone].reached)

    @property
    def finished(self) -> bool:
        """Done, or aborted with every live vehicle down."""
        return self.phase is RunPhase.DONE or (
            self.phase is RunPhase.ABORTED and all(d.phase is not DronePhase.ENDING for d in self._live())
        )

    # --- input ------------------------------------------------------------------------------

    def handle(self, event: Event, now: float) -> None:
        run_handler = _RUN_HANDLERS.get(type(event))
        if run_handler is not None:
            return run_handler(self, event, now)
        d = self.drones.get(getattr(event, "drone", None) or "")
        if d is None:
            return
        _HANDLERS[type(event)](self, d, event, now)

    def _on_position(self, d: DroneRecord, ev: Position, now: float) -> None:
        prev = d.position
        d.position = ev
        if d.home is None:
            d.home = (ev.x_m, ev.y_m)
        self._settling(d, prev, ev)
        xy = (ev.x_m, ev.y_m)
        if d.anchor is None or math.dist(d.anchor, xy) > 0.5:
            d.anchor, d.moved_at = xy, now
        if d.phase is DronePhase.CLIMBING and ev.alt_m >= 0.9 * self.config.altitude_m:
            d.phase = DronePhase.STAGING
            d.failures = 0
            self._goto_start(d, now)
        elif (
            d.phase in (DronePhase.STAGING, DronePhase.HOMING)
            and d.route
            and math.dist(xy, d.route[0]) <= max(self.config.accept_radius_m, 0.5)
        ):
            d.route.pop(0)
            if d.phase is DronePhase.STAGING:
                self._goto_start(d, now)
            elif d.route:
                self._goto(d, d.route[0], now)
            elif not self.reliefs.guard_landing(self, d, now):  # home
                d.goto_due = None
                self._note(NoteKind.HOME, d.id, f"at ({xy[0]:.1f}, {xy[1]:.1f}): landing")
                self._send(SetMode(d.id, Intent.LAND))
                d.phase = DronePhase.ENDING
        # not `elif`: a drone that climbed over its waypoint 0 is ready on this very report (positions
        # come only when they change, so none may follow)
        if (
            d.phase is DronePhase.STAGING
            and not d.route
            and self._at(d, 0)
            and abs(ev.alt_m - self.config.altitude_m) < 0.5
        ):
            d.goto_due = None
            if not self.reliefs.arrived(self, d, now):
                d.phase = DronePhase.READY
                self._note(NoteKind.READY, d.id, "at waypoint 0")
        elif d.phase is DronePhase.FLYING and d.current_seq is not None:
            k = d.map.waypoint_of_seq(d.current_seq)
            if k is None and d.hold is not None:  # holding at a guard post: its waypoint
                k = d.hold.waypoint
            if k is not None and self._is_post(d, k) and self._at(d, k):
                self._reach(d, k, now, f"settled within {self.config.position_error_m:g} m of its post", settled=False)
            elif k is not None and not self._is_post(d, k) and self._near(d, k):
                self._reach(d, k, now, "within the acceptance radius", settled=False)

    def _on_true_position(self, d: DroneRecord, ev: TruePosition, now: float) -> None:
        """The simulator's truth is journaled, never decided on: the vehicle does not know it."""

    def _on_status(self, d: DroneRecord, ev: Status, now: float) -> None:
        d.status = ev
        d.seen_armed |= ev.armed
        # Disarmed after it was seen armed, while it should fly: it landed, crashed or rebooted,
        # which `disarm_grace_s` tells apart (`_judge_disarm`). A status from before arming can
        # still arrive late (1 Hz heartbeats), and is no evidence of anything.
        if ev.armed:
            d.disarmed_at = None
        elif self._should_fly(d) and d.seen_armed and d.disarmed_at is None and not d.troubles & DISARMED:
            d.disarmed_at = now
        if ev.battery_pct is not None and ev.armed:
            self.reliefs.sample(d, ev.battery_pct, now)
            if ev.battery_pct < self.config.low_battery_pct:
                self._low_battery(d, f"{ev.battery_pct}%", now)
        if d.phase is DronePhase.FINISHED and d.map.lands and d.seen_armed and not ev.armed:
            d.phase = DronePhase.LANDED
            self._note(NoteKind.LANDED, d.id, "relieved")
        if d.phase is DronePhase.ENDING and not ev.armed:
            d.phase = DronePhase.LANDED
            self._note(NoteKind.LANDED, d.id)
            self.reliefs.on_status(self, d, now)
            if self.phase is RunPhase.FINISHING and not any(
                x.phase in (DronePhase.ENDING, DronePhase.HOMING) for x in self._live()
            ):
                self.phase = RunPhase.DONE
                self._note(NoteKind.DONE)

    def _low_battery(self, d: DroneRecord, why: str, now: float) -> None:
        """At its reserve: relieved live if it can be, else trouble (a re-plan)."""
        not_relieved = self.reliefs.relieve(self, d, why, now)
        if not_relieved is not None:
            self._trouble(d, TroubleKind.LOW_BATTERY, now, f"{why}: {not_relieved}" if not_relieved else why)

    def _should_fly(self, d: DroneRecord) -> bool:
        restaging = self.phase is RunPhase.RESTAGING and d.phase in (DronePhase.STAGING, DronePhase.READY)
        return (d.phase in (DronePhase.STARTING, DronePhase.FLYING) or restaging) and self.phase in (
            RunPhase.SEARCHING,
            RunPhase.PAUSED,
            RunPhase.HALTED,
            RunPhase.REPLANNING,
            RunPhase.RESTAGING,
        )

    def _on_rebooted(self, d: DroneRecord, ev: Rebooted, now: float) -> None:
        if d.disarmed_at is not None or (d.seen_armed and self._should_fly(d)):
            d.disarmed_at = None
            self._trouble(d, TroubleKind.REBOOTED, now, "it restarted (booting again)")

    def _judge_disarm(self, d: DroneRecord, now: float) -> None:
        """A disarm in flight with no reboot seen within the grace: on the ground it landed (an
        ArduCopter in LOITER without RC comes down by itself), in the air it crashed."""
        d.disarmed_at = None
        alt = d.position.alt_m if d.position is not None else 0.0
        mode = d.status.mode if d.status is not None else "?"
        if alt <= self.config.ground_alt_m:
            self._trouble(d, TroubleKind.LANDED, now, f"disarmed on the ground in {mode}: it landed")
        else:
            self._trouble(d, TroubleKind.CRASHED, now, f"disarmed {alt:.1f} m above home in {mode}: it crashed")

    def _on_item_reached(self, d: DroneRecord, ev: ItemReached, now: float) -> None:
        if d.phase not in (DronePhase.STARTING, DronePhase.FLYING, DronePhase.FINISHED):
            return
        k = d.map.waypoint_of_seq(ev.seq)
        if k is not None and not self._is_post(d, k):  # a post counts once the drone holds it (`_at`)
            self._reach(d, k, now, f"MISSION_ITEM_REACHED {ev.seq}")

    def _on_mission_current(self, d: DroneRecord, ev: MissionCurrent, now: float) -> None:
        d.current_seq = ev.seq
        if d.phase not in (DronePhase.STARTING, DronePhase.FLYING):
            return
        if ev.seq <= d.map.reach_seq[0]:
            d.following = True
        elif d.following and d.phase is DronePhase.FLYING:
            for k, seq in enumerate(d.map.reach_seq):
                hold = d.map.hold_at(k) if self._is_post(d, k) else None
                if (hold.seq if hold is not None else seq) < ev.seq:  # a post: moved on past its hold
                    self._reach(d, k, now, f"MISSION_CURRENT moved on to {ev.seq}")

    def _on_text(self, d: DroneRecord, ev: AutopilotText, now: float) -> None:
        self._note(NoteKind.AUTOPILOT, d.id, ev.text)
        if ev.mission_rejected and not d.spare:
            self._trouble(d, TroubleKind.MISSION_REJECTED, now, ev.text)
        elif is_battery_failsafe(ev) and not d.spare and d.seen_armed:
            self._low_battery(d, f"'{ev.text}'", now)

    def _on_fence_breached(self, d: DroneRecord, ev: FenceBreached, now: float) -> None:
        self._trouble(d, TroubleKind.FENCE_BREACHED, now, "its autopilot says it left the building's geofence")

    def _on_link_lost(self, d: DroneRecord, ev: LinkLost, now: float) -> None:
        d.lost = True
        self._trouble(d, TroubleKind.LOST, now, "no heartbeat")

    def _on_link_regained(self, d: DroneRecord, ev: LinkRegained, now: float) -> None:
        d.lost = False
        self._note(NoteKind.LINK_REGAINED, d.id)

    def _on_command_done(self, d: DroneRecord, ev: CommandDone, now: float) -> None:
        cmd = self._pending.pop(ev.command_id, None)
        if cmd is None:
            return
        if self.phase is RunPhase.REPLANNING:  # every vehicle holds: no start-up step goes on
            d.holds.abandon()
            if not ev.ok and isinstance(cmd, SetMode) and cmd.mode is Intent.HOLD:
                d.retry = (now + self.config.retry_s, cmd)  # holding is not optional
            return
        if not ev.ok:
            self._on_refused(d, cmd, ev, now)
            return
        d.failures = 0
        if isinstance(cmd, SetCurrent) and d.holds.releasing is not None:
            k, relieved = d.holds.accepted()
            self._note(NoteKind.HOLD_RELEASED, d.id, f"waypoint {k} (item {cmd.seq})")
            if relieved:  # its post
                self._note(NoteKind.RELIEVED, d.id, "its relief stands by: it leaves its post to land")
        elif d.phase is DronePhase.HOMING and isinstance(cmd, SetMode) and cmd.mode is Intent.GUIDED and d.route:
            self._goto(d, d.route[0], now)  # in GUIDED now: a GoTo sent with the mode change may come first
        elif d.phase is DronePhase.GUIDED and isinstance(cmd, SetMode):
            d.phase = DronePhase.ARMING
            self._send(Arm(d.id))
        elif d.phase is DronePhase.ARMING and isinstance(cmd, Arm):
            d.phase = DronePhase.CLIMBING
            self._send(Takeoff(d.id, self.config.altitude_m))
        elif d.phase is DronePhase.STARTING and isinstance(cmd, SetCurrent):
            self._send(SetMode(d.id, Intent.AUTO))
        elif d.phase is DronePhase.STARTING and isinstance(cmd, SetMode) and cmd.mode is Intent.AUTO:
            d.phase = DronePhase.FLYING
            d.moved_at = now
            if len(d.waypoints) - 1 in d.reached:
                d.phase = DronePhase.FINISHED
                self._check_cleared(now)

    def _on_refused(self, d: DroneRecord, cmd: Command, ev: CommandDone, now: float) -> None:
        self._note(NoteKind.COMMAND_FAILED, d.id, f"{type(cmd).__name__}: {ev.detail}")
        if isinstance(cmd, SetCurrent) and d.holds.releasing is not None:
            d.holds.refused(now, self.config.retry_s)
            return
        d.failures += 1
        if self.phase in (RunPhase.STARTING, RunPhase.RESTAGING) and d.failures > self.config.max_start_retries:
            self._abort(now, f"{d.id}: {type(cmd).__name__} failed {d.failures} times ({ev.detail})")
            return
        if isinstance(cmd, Takeoff) and d.phase is DronePhase.CLIMBING and not d.airborne:
            d.phase = DronePhase.ARMING  # it may have disarmed itself on the ground meanwhile
            cmd = Arm(d.id)
        d.retry = (now + self.config.retry_s, cmd)

    def _on_replanned(self, ev: Replanned, now: float) -> None:
        if self.phase is not RunPhase.REPLANNING or ev.serial != self.replan_serial:
            self._note(
                NoteKind.REPLAN_IGNORED, None, f"plan {ev.index} answers replan {ev.serial}, not the current one"
            )
            return
        self.mission_map = ev.mission_map
        self.plan_index = ev.index
        team = {e.drone: e for e in ev.mission_map.drones}
        for d in self.drones.values():
            if d.id not in team:
                if d.active and TroubleKind.LOW_BATTERY in d.troubles and not d.lost and d.airborne:
                    self._end_flight(d, now, home=False)  # it lands now, where it is
                d.active = False
                continue
            d.map, d.waypoints, d.route = team[d.id], tuple(ev.waypoints[d.id]), list(ev.routes[d.id])
            d.reached, d.holds, d.following = {}, GuardHolds(d.map), False
            d.current_seq, d.waiting, d.waived = None, None, None
            d.failures, d.retry, d.moved_at, d.anchor = 0, None, None, None
            d.active = True
            self._send(SetMode(d.id, Intent.GUIDED))
            d.spare = False
            if not d.airborne:  # a spare joining (or one that had not taken off yet): from the ground
                d.phase = DronePhase.GUIDED
            else:
                d.phase = DronePhase.STAGING
                d.goto_due = now
        self.phase = RunPhase.RESTAGING
        self._note(NoteKind.REPLANNED, None, f"plan {ev.index} ({ev.plan_file}): " + ", ".join(sorted(team)))

    def _on_replan_failed(self, ev: ReplanFailed, now: float) -> None:
        if self.phase is not RunPhase.REPLANNING or ev.serial != self.replan_serial:
            return
        self._halt(self.replan_troubles[-1], ev.reason)

    def _on_go(self, ev: Go, now: float) -> None:
        self._go = True

    def _on_operator(self, ev: Operator, now: float) -> None:
        self._note(NoteKind.operator(ev.action), ev.drone)
        if ev.action is OperatorAction.ABORT:
            self._abort(now, "operator abort")
        elif ev.action is OperatorAction.PAUSE and self.phase in (RunPhase.STARTING, RunPhase.SEARCHING):
            self._phase_before_pause = self.phase
            self.phase = RunPhase.PAUSED
            self._hold_all()
        elif ev.action is OperatorAction.RESUME and self.phase in (RunPhase.PAUSED, RunPhase.HALTED):
            self.phase = self._phase_before_pause if self.phase is RunPhase.PAUSED else RunPhase.SEARCHING
            self.halt = None
            for d in self._team():
                d.waiting = None  # it flies on with the rest: kept apart again from the next poll
                if d.phase in (DronePhase.FLYING, DronePhase.FINISHED, DronePhase.STARTING):
                    self._send(SetMode(d.id, Intent.AUTO))
                elif d.phase is DronePhase.STAGING:
                    self._send(SetMode(d.id, Intent.GUIDED))
                    d.goto_due = now
            self._check_cleared(now)
        elif ev.action is OperatorAction.RELEASE:
            held = self.drones.get(ev.drone or "")
            if held is None or held.hold is None:
                self._note(NoteKind.NOTHING_TO_RELEASE, ev.drone, "not at a hold")
            elif held.holds.releasing is None:
                self._send(held.holds.release(held.id, held.hold))

    # --- decisions --------------------------------------------------------------------------

    def _near(self, d: DroneRecord, k: int) -> bool:
        p = d.position
        return p is not None and math.dist((p.x_m, p.y_m), d.waypoints[k]) <= self.config.accept_radius_m

    def _settling(self, d: DroneRecord, prev: Position | None, ev: Position) -> None:
        """Keeps when (on the vehicle's clock) and where the drone last became slow and still:
        moving faster than `settle_speed_m_s`, or farther than it moves in `settle_s` at that
        speed, or its clock going back (a reboot), starts it again."""
        cfg = self.config
        xy = (ev.x_m, ev.y_m)
        if ev.speed_m_s is None or ev.time_s is None or ev.speed_m_s >= cfg.settle_speed_m_s:
            d.slow_since = None
        elif (
            d.slow_since is None
            or (prev is not None and prev.time_s is not None and ev.time_s < prev.time_s)
            or math.dist(d.slow_since[1], xy) > cfg.settle_speed_m_s * cfg.settle_s
        ):
            d.slow_since = (ev.time_s, xy)

    def _at(self, d: DroneRecord, k: int) -> bool:
        """At plan waypoint k as the plan needs it (see the module doc): within the position
        error M and settled; for a point plan, within the acceptance radius."""
        m = self.config.position_error_m
        if m <= 0:
            return self._near(d, k)
        p = d.position
        if p is None or math.dist((p.x_m, p.y_m), d.waypoints[k]) > m:
            return False
        if p.speed_m_s is None or p.time_s is None:  # a journal from before speeds were recorded
            return True
        return d.slow_since is not None and p.time_s - d.slow_since[0] >= self.config.settle_s

    def _is_post(self, d: DroneRecord, k: int) -> bool:
        """Waypoint k is a guard post of a robust plan (reached only once held: `_at`)."""
        return self.config.position_error_m > 0 and d.holds.post(k)

    def _live(self) -> list[DroneRecord]:
        return [d for d in self.drones.values() if not d.lost]

    def _team(self) -> list[DroneRecord]:
        """The live drones of the plan being flown."""
        return [d for d in self._live() if d.active]

    def _goto_start(self, d: DroneRecord, now: float) -> None:
        self._goto(d, d.route[0] if d.route else d.waypoints[0], now)

    def _goto(self, d: DroneRecord, xy: Point, now: float) -> None:
        """Fly there in GUIDED (resent at `goto_resend_s` until it is)."""
        self._send(GoTo(d.id, xy[0], xy[1], self.config.altitude_m))
        d.goto_due = now + self.config.goto_resend_s

    def _reach(self, d: DroneRecord, k: int, now: float, how: str, *, settled: bool = True) -> None:
        """Waypoint k reached. The last one finishes the drone only on the vehicle's word
        (`settled`: MISSION_ITEM_REACHED, after its hold, or its mission moving on): a position
        inside the acceptance radius may still be short of a point that peeks round a corner,
        and the flown tracks checked end when the search does."""
        if k not in d.reached:
            d.reached[k] = now
            self._note(NoteKind.REACHED, d.id, f"waypoint {k} ({how})")
        if k == len(d.waypoints) - 1 and d.phase is DronePhase.FLYING and settled:
            d.phase = DronePhase.FINISHED
            self._check_cleared(now)

    def _reached(self) -> Reached:
        return {x.id: x.reached for x in self.drones.values()}

    def _trouble(self, d: DroneRecord, kind: TroubleKind, now: float, detail: str) -> None:
        if kind in d.troubles:
            return
        known = kind in DISARMED and bool(d.troubles & DISARMED)  # a reboot after the disarm it caused
        d.troubles.add(kind)
        trouble = Trouble(d.id, kind, now, detail)
        self._notes.append(trouble)
        if not d.active or known:  # a spare, a drone left out, or one already dealt with: nothing more
            return
        if self.phase is RunPhase.STARTING:
            self._abort(now, f"{d.id} {kind.value} before the search started")
        elif self.phase in (RunPhase.SEARCHING, RunPhase.PAUSED, RunPhase.RESTAGING, RunPhase.REPLANNING):
            if self.replan:
                self.phase = RunPhase.REPLANNING
                self.replan_serial += 1
                self.replan_troubles.append(trouble)
                self._note(NoteKind.REPLANNING, d.id, f"{kind.value}: every vehicle holds while the team deliberates")
                self._hold_all()
                for x in self._live():  # what was still to be resent belongs to the plan given up
                    x.retry = None
                    if x.phase is DronePhase.CLIMBING:  # a spare taking off for the plan given up
                        self._send(SetMode(x.id, Intent.HOLD))
            else:
                self._halt(trouble, kind.value)

    def _halt(self, trouble: Trouble, why: str) -> None:
        self.phase = RunPhase.HALTED
        self.halt = trouble
        self._note(NoteKind.HALTED, trouble.drone, f"{why}: every vehicle holds; waiting for the operator")
        self._hold_all()

    def replan_need(self) -> ReplanNeed | None:
        """In REPLANNING: what to plan for (None otherwise)."""
        if self.phase is not RunPhase.REPLANNING:
            return None

        def xy(d: DroneRecord) -> tuple[float, float]:
            assert d.position is not None  # only asked of drones with a position
            return (d.position.x_m, d.position.y_m)

        able = [d for d in self._live() if not d.troubles and d.position is not None]
        return ReplanNeed(
            self.replan_serial,
            self.plan_index + 1,
            tuple(self.replan_troubles),
            {d.id: xy(d) for d in able if d.airborne},
            {d.id: xy(d) for d in able if not d.airborne and d.phase is not DronePhase.LANDED},
        )

    def _hold_all(self) -> None:
        for d in self._live():
            d.goto_due = None
            if d.phase in (DronePhase.STARTING, DronePhase.FLYING, DronePhase.FINISHED, DronePhase.STAGING):
                self._send(SetMode(d.id, Intent.HOLD))

    def _end_flight(self, d: DroneRecord, now: float, *, home: bool = True) -> None:
        if self.config.end is End.HOME and home:
            route = self._route_home(d)
            if route:
                d.route = route
                d.phase = DronePhase.HOMING
                self._send(SetMode(d.id, Intent.GUIDED))
                self._goto(d, d.route[0], now)
                return
        self._send(SetMode(d.id, Intent.RTL if self.config.end is End.RTL and home else Intent.LAND))
        d.phase = DronePhase.ENDING

    def _route_home(self, d: DroneRecord) -> list[Point]:
        """The points to fly home (home last); none (land here) without a way to tell."""
        if self.homing is None or d.home is None or d.position is None:
            return []
        here = (d.position.x_m, d.position.y_m)
        try:
            route = list(self.homing(d.id, here, d.home))
        except PlannerError as exc:
            self._note(NoteKind.HOME, d.id, f"no flyable route home ({exc}): landing where it is")
            return []
        return route

    def _abort(self, now: float, why: str) -> None:
        if self.phase in (RunPhase.ABORTED, RunPhase.DONE):
            return
        self.phase = RunPhase.ABORTED
        self._note(NoteKind.ABORTED, None, why)
        mode = Intent.RTL if self.config.end is End.RTL else Intent.LAND  # an abort never flies a route home
        for d in self._live():
            d.retry = d.goto_due = None
            if d.phase not in (DronePhase.IDLE, DronePhase.GUIDED, DronePhase.ARMING, DronePhase.LANDED):
                self._send(SetMode(d.id, mode))
                d.phase = DronePhase.ENDING

    def _check_cleared(self, now: float) -> None:
        team = [d for d in self.drones.values() if d.active]
        if self.phase is not RunPhase.SEARCHING or any(
            d.phase is not DronePhase.FINISHED and not (d.map.lands and d.phase is DronePhase.LANDED) for d in team
        ):
            return
        self.search_cleared_s = now
        since = now - (self.search_started_s if self.search_started_s is not None else now)
        self._note(NoteKind.SEARCH_COMPLETE, None, f"{since:.1f} s after the start")
        self.phase = RunPhase.FINISHING
        if self.config.end is End.HOLD:
            self.phase = RunPhase.DONE
            return
        for d in self._live():  # the team and whoever else is still up (left out, not needed)
            if d.phase not in (DronePhase.IDLE, DronePhase.LANDED, DronePhase.ENDING) and not d.troubles & DISARMED:
                self._end_flight(d, now)
        if not any(d.phase in (DronePhase.ENDING, DronePhase.HOMING) for d in self._live()):
            self.phase = RunPhase.DONE

    # --- time -------------------------------------------------------------------------------

    def poll(self, now: float) -> list[Command]:
        if not self._started:
            self._started = True
            for d in self.drones.values():
                if not d.spare and d.map.launch is None:
                    d.phase = DronePhase.GUIDED
                    self._send(SetMode(d.id, Intent.GUIDED))
        for d in self._live():
            if d.disarmed_at is not None and now >= d.disarmed_at + self.config.disarm_grace_s:
                self._judge_disarm(d, now)
            if d.retry is not None and now >= d.retry[0]:
                _, cmd = d.retry
                d.retry = None
                if not (isinstance(cmd, Takeoff) and d.airborne):  # a resent take-off is refused once flying
                    self._send(cmd)
            if (
                d.goto_due is not None
                and now >= d.goto_due
                and d.phase is DronePhase.STAGING
                and (
                    self.phase in (RunPhase.STARTING, RunPhase.RESTAGING) or self._late(d) or self.reliefs.moving(d.id)
                )
            ):
                self._goto_start(d, now)
            elif d.goto_due is not None and now >= d.goto_due and d.phase is DronePhase.HOMING and d.route:
                self._goto(d, d.route[0], now)
        if self.phase in (RunPhase.STARTING, RunPhase.RESTAGING) and all(
            d.phase is DronePhase.READY or (self._late(d) and d.phase is DronePhase.IDLE)
            for d in self.drones.values()
            if d.active
        ):
            if self._go or self.phase is RunPhase.RESTAGING:
                self._start_search(now)
            elif not self.team_ready:
                self.team_ready = True
                self._note(NoteKind.TEAM_READY, None, "at waypoint 0, waiting for the other teams")
        if self.phase is RunPhase.SEARCHING:
            self._launch_reliefs(now)
            self.reliefs.poll(self, now)
            reached = self._reached()
            for d in self._team():
                d.holds.tick(now)
                hold = d.hold
                if hold is not None and d.holds.due(hold, self._at(d, hold.waypoint), reached):
                    self._send(d.holds.release(d.id, hold))
                if (
                    d.phase is DronePhase.FLYING
                    and hold is None
                    and d.waiting is None
                    and d.moved_at is not None
                    and now - d.moved_at >= self.config.stuck_after_s
                ):
                    self._trouble(d, TroubleKind.STUCK, now, f"not 0.5 m further in {now - d.moved_at:.0f} s")
            self._keep_apart(now)
        out, self._out = self._out, []
        return out

    # --- separation -------------------------------------------------------------------------

    def _keep_apart(self, now: float) -> None:
        """Live separation (`RunConfig.separation_m`): a flying drone (not at a guard hold) with a
        teammate ahead (within 60 degrees of the way to the item it flies to) closer than the
        separation, counted from `separation_lookahead_s` ahead at plan speed (the report's age and
        the command's way), holds until the teammate is the margin farther, no longer ahead, or
        `separation_wait_s` has passed (then it goes on, saying so: a stalled search is worse);
        resumed (AUTO, as after a pause), it flies on to the item it was flying to. It waits only
        for a teammate that will move away (not one holding a guard post until this drone gets
        somewhere, or hovering at its end); of two drones closing on each other the later id waits
        (`_team` order reversed: the reliefs yield to the drones they relieve), the other going on
        even if it waited first: none waits for a drone that waits for it (a longer ring of waits
        ends with `separation_wait_s`). Sound for the search: the plan holds
        for every timing that keeps its `wait_for` holds (the verifier samples such timings), and a
        drone holding still only runs late. Decided on journaled positions and the vehicles' clock
        (`_search_s`), in polls that send what they decide: a replay of the journal agrees."""
        if self.config.separation_m <= 0:
            return
        # the distance it takes to stop for a teammate: the separation, and what the drone flies
        # at plan speed while its report and the hold command are under way
        sep = self.config.separation_m + self.mission_map.speed_m_s * self.config.separation_lookahead_s
        t_s = self._search_s(now)
        for d in self._team():
            if d.waiting is None:
                if d.waived is not None and not self._blocked(
                    d, self.drones[d.waived], sep + self.config.separation_margin_m, 0.0
                ):
                    d.waived = None
                continue
            other = self.drones[d.waiting[0]]
            waited_s = t_s - d.waiting[1]
            blocked = (
                d.phase is DronePhase.FLYING
                and self._moves_away(other, d)
                and self._blocked(d, other, sep + self.config.separation_margin_m, 0.0)
            )
            if blocked and waited_s < self.config.separation_wait_s:
                continue
            if blocked:
                d.waived = other.id
                why = f"waited {waited_s:.1f} s for {other.id} ({self._gap_m(d, other):.2f} m): going on"
            elif not self._moves_away(other, d):
                why = f"{other.id} no longer moves off ({self._gap_m(d, other):.2f} m)"
            else:
                why = f"{other.id} {self._gap_m(d, other):.2f} m away, or no longer ahead"
            d.waiting = None
            d.moved_at = now
            if d.phase is DronePhase.FLYING:
                self._note(NoteKind.SEPARATION_RESUMED, d.id, why)
                self._send(SetMode(d.id, Intent.AUTO))
        for d in reversed(self._team()):
            if d.phase is not DronePhase.FLYING or d.hold is not None or d.waiting is not None or not d.airborne:
                continue
            ahead = [
                x
                for x in self._live()
                if x is not d
                and x.id != d.waived
                and self._moves_away(x, d)
                and self._blocked(d, x, sep, 0.5)
                and (x.waiting is None or x.waiting[0] != d.id or d.id > x.id)  # of two, the later id waits
            ]
            if ahead:
                other = min(ahead, key=lambda x: self._gap_m(d, x))
                d.waiting = (other.id, t_s)
                self._note(NoteKind.SEPARATION_WAIT, d.id, f"{other.id} {self._gap_m(d, other):.2f} m ahead")
                self._send(SetMode(d.id, Intent.HOLD))
                if other.waiting is not None and other.waiting[0] == d.id:  # it goes first
                    other.waiting, other.moved_at = None, now
                    self._note(NoteKind.SEPARATION_RESUMED, other.id, f"{d.id} waits for it instead")
                    self._send(SetMode(other.id, Intent.AUTO))

    def _gap_m(self, d: DroneRecord, other: DroneRecord) -> float:
        assert d.position is not None and other.position is not None
        return math.dist((d.position.x_m, d.position.y_m), (other.position.x_m, other.position.y_m))

    def _blocked(self, d: DroneRecord, other: DroneRecord, within_m: float, cos_ahead: float) -> bool:
        """`other` airborne, closer than `within_m` to `d`, and ahead of it: within the angle whose
        cosine is `cos_ahead` of where `d` flies (the item it flies to)."""
        target = self._target(d)
        if target is None or d.position is None or other.position is None or not other.airborne:
            return False
        p = (d.position.x_m, d.position.y_m)
        hx, hy = target[0] - p[0], target[1] - p[1]
        rx, ry = other.position.x_m - p[0], other.position.y_m - p[1]
        gap, togo = math.hypot(rx, ry), math.hypot(hx, hy)
        # at its item (within the acceptance radius) it is going nowhere yet
        return togo > self.config.accept_radius_m and gap < within_m and rx * hx + ry * hy > cos_ahead * gap * togo

    def _target(self, d: DroneRecord) -> Point | None:
        """Where `d`'s mission flies it now: the plan waypoint of its current item (or of the last
        waypoint item before it: a hold, the landing), or the first after it not yet reached (the
        vehicle's MISSION_CURRENT comes late)."""
        if d.current_seq is None or not d.waypoints:
            return None
        k = max((k for k, seq in enumerate(d.map.reach_seq) if seq <= d.current_seq), default=None)
        if k is None:
            return None
        while k in d.reached and k + 1 < len(d.waypoints):  # reached: on its way to the next one
            k += 1
        return d.waypoints[k]

    def _moves_away(self, x: DroneRecord, d: DroneRecord) -> bool:
        """`x` will get out of `d`'s way: airborne and under way (or waiting for a teammate that
        will), not climbing (it goes up where it stands: a drone waiting for it only parks in its
        way: a relief test's spare then flew into the one holding), not hovering at its end, and
        not at a guard hold that waits for `d` (the guard leaves only once `d` is there)."""
        if x.lost or not x.airborne:
            return False
        if x.phase in (DronePhase.FLYING, DronePhase.STARTING):
            hold = x.hold
            return hold is None or waits_met(hold, self._reached()) or not waits_for(hold, d.id)
        return x.phase in (DronePhase.STAGING, DronePhase.HOMING, DronePhase.ENDING)

    def _start_search(self, now: float) -> None:
        self.phase = RunPhase.SEARCHING
        if self.search_started_s is None:
            self.search_started_s = now
        self.segment_started_s = now
        self._note(NoteKind.SEARCH_STARTED, None, "" if self.plan_index == 1 else f"plan {self.plan_index}")
        clocks = [
            (d.id, d.position.time_s)
            for d in self.drones.values()
            if d.active and d.position is not None and d.position.time_s is not None
        ]
        if self._clock0 is None and clocks:
            self._clock0 = clocks[0]
        for d in self.drones.values():
            if not d.active or (self._late(d) and d.phase is not DronePhase.READY):
                continue
            d.phase = DronePhase.STARTING
            d.reached[0] = now  # every drone is at its waypoint 0 at t = 0 (the plan's semantics)
            self._send(SetCurrent(d.id, self.config.first_seq))

    def _late(self, d: DroneRecord) -> bool:
        """A relief that takes off after the search's start."""
        return d.active and d.map.launch is not None and not d.reached

    def _search_s(self, now: float) -> float:
        """How long the search has run, on the vehicles' clock (wall time without one)."""
        if self._clock0 is not None:
            ref = self.drones[self._clock0[0]].position
            if ref is not None and ref.time_s is not None:
                return ref.time_s - self._clock0[1]
        return now - (self.search_started_s if self.search_started_s is not None else now)

    def _to_go_s(self, launch: Launch) -> float:
        """How long the relieved drone still flies, at plan speed, to its hand-over point (0
        once there, or with no position to tell)."""
        old = self.drones[launch.relieves]
        if launch.waypoint in old.reached or old.position is None:
            return 0.0
        ahead = [k for k in range(launch.waypoint + 1) if k not in old.reached]
        points = [(old.position.x_m, old.position.y_m), *(old.waypoints[k] for k in ahead)]
        return sum(math.dist(a, b) for a, b in zip(points, points[1:])) / self.mission_map.speed_m_s

    def _launch_reliefs(self, now: float) -> None:
        """Reliefs due take off; those ready at their pad start their missions."""
        for d in self._team():
            if not self._late(d):
                continue
            launch = d.map.launch
            assert launch is not None
            if (
                d.phase is DronePhase.IDLE
                and self._search_s(now) >= launch.after_s
                and self._to_go_s(launch) <= launch.transit_s
            ):
                self._note(NoteKind.RELIEF_TAKING_OFF, d.id, f"{self._search_s(now):.1f} s into the search")
                d.phase = DronePhase.GUIDED
                self._send(SetMode(d.id, Intent.GUIDED))
            elif d.phase is DronePhase.READY:
                self._note(NoteKind.RELIEF_STARTED, d.id, "at waypoint 0")
                d.phase = DronePhase.STARTING
                d.reached[0] = now
                self._send(SetCurrent(d.id, self.config.first_seq))

    def next_deadline(self) -> float | None:
        if self._out or not self._started:
            return float("-inf")
        times = []
        for d in self._live():
            if d.retry is not None:
                times.append(d.retry[0])
            if d.disarmed_at is not None:
                times.append(d.disarmed_at + self.config.disarm_grace_s)
            if (retry := d.holds.deadline()) is not None:
                times.append(retry)
            if d.goto_due is not None:
                times.append(d.goto_due)
            if (
                self.phase is RunPhase.SEARCHING
                and d.active
                and d.phase is DronePhase.FLYING
                and d.moved_at is not None
                and d.hold is None
                and d.waiting is None
                and TroubleKind.STUCK not in d.troubles
            ):
                times.append(d.moved_at + self.config.stuck_after_s)
        return min(times, default=None)


_HANDLERS: dict[type, Callable[[RunCoordinator, DroneRecord, Any, float], None]] = {
    Position: RunCoordinator._on_position,
    TruePosition: RunCoordinator._on_true_position,
    Status: RunCoordinator._on_status,
    ItemReached: RunCoordinator._on_item_reached,
    MissionCurrent: RunCoordinator._on_mission_current,
    AutopilotText: RunCoordinator._on_text,
    FenceBreached: RunCoordinator._on_fence_breached,
    Rebooted: RunCoordinator._on_rebooted,
    LinkLost: RunCoordinator._on_link_lost,
    LinkRegained: RunCoordinator._on_link_regained,
    CommandDone: RunCoordinator._on_command_done,
}
_RUN_HANDLERS: dict[type, Callable[[RunCoordinator, Any, float], None]] = {
    Operator: RunCoordinator._on_operator,
    Replanned: RunCoordinator._on_replanned,
    ReplanFailed: RunCoordinator._on_replan_failed,
    Go: RunCoordinator._on_go,
}
