"""The live run's thin I/O: MAVLink sessions, telemetry into coordinator events, coordinator
commands into MAVLink operations, the journal, and the real clocks.

    outcome = run_search(outdir, targets, RunOptions(...), operator=..., show=print)

Order: open every link, find each drone's vehicle (heartbeat), pre-flight checks until all
pass or `preflight_timeout_s` (then `PreflightRefused` with the report), upload and verify the
missions (`missions.upload`), then the coordinator drives the run; every event, poll, command
and decision goes to OUTDIR/run.jsonl. Started on an OUTDIR whose journal holds an unfinished
run, it resumes it instead: no checks or upload, the journal is replayed into the coordinator
and the commands that were in flight are sent again (a hold release the vehicle already
carried out is not). When a drone of the team is in trouble, every vehicle holds and the run
re-plans (`replanning.ReplanJob`: a fresh plan of the floor in a worker thread, the team's live
deliberation journaled message by message, OUTDIR/replan-N/ written, its missions uploaded),
spare vehicles (pre-flight checked, idle on the ground) joining when the team is too small.
When the run halts (no re-planning, or none possible), the contamination left is computed from
the journal (`halt_report`) and shown; the run then waits for the operator.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from fleet.errors import FleetInputError, PreflightRefused, RunFailed
from fleet.manager.bridge import Executor, Observer
from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import (
    CommandDone,
    Event,
    Go,
    LinkLost,
    LinkRegained,
    Note,
    NoteKind,
    Operator,
    OperatorAction,
    Replanned,
    SetCurrent,
    Trouble,
)
from fleet.manager.gate import StartGate
from fleet.manager.halt import describe_contamination, halt_report
from fleet.manager.homing import homing
from fleet.manager.journal import FORMAT, Journal, read_journal, replay
from fleet.manager.preflight import PreflightLimits
from fleet.manager.readying import Readiness, await_ready
from fleet.manager.replanning import ReplanContext, ReplanJob
from fleet.manager.run_state import RunConfig, RunPhase
from fleet.manager.vehicles import Borrowed, Fleet
from mavlink_io.client import GroundSession
from mavlink_io.command import CommandSender
from mavlink_io.heartbeat import LinkEventKind
from mavlink_io.mission_item import MavCmd
from mavlink_io.streams import DEFAULT_RATES_HZ, GLOBAL_POSITION_INT, SIMSTATE
from mavlink_io.transports import parse_connection
from missions.mission import End
from missions.mission_map import MissionMap
from missions.outdir import Outdir
from missions.upload import Target, VehicleResult, check_targets, load_missions, upload_missions
from planner.endurance import StandOffs
from planner.floors.flyable import flyable_space
from planner.floors.geodesy import LocalFrame
from planner.plan_file import Plan, read_plan
from planner.verifier import VerificationReport


@dataclass(frozen=True)
class RunOptions:
    end: End = End.LAND  # indoors, RTL flies straight home through walls
    accept_radius_m: float = 0.3
    heartbeat_timeout_s: float = 15.0
    preflight_timeout_s: float = 90.0  # a cold ArduCopter SITL boot needs ~42 s of its time to be ready
    limits: PreflightLimits = PreflightLimits()
    link_timeout_s: float = 3.5
    stuck_after_s: float = 30.0
    low_battery_pct: int = 20
    timeout_s: float | None = None  # abort the run after this long (seconds of wall time)
    land_timeout_s: float = 120.0  # after the end or an abort, wait this long for touchdown
    position_hz: float = 10.0  # GLOBAL_POSITION_INT rate asked of every vehicle (0: the session's default)
    cell_m: float | None = None  # raster cell of the journal checks (None: from the floor)
    replan: bool = True  # re-plan when a drone of the team is in trouble (else halt)
    replan_time_limit_s: float = 60.0  # a robust re-plan of a rack hall took 17-49 s on a busy 2-core host
    fence: bool = True  # put the building's geofence on every ArduPilot vehicle with its mission
    verbose: bool = False  # keep the autopilots' warm-up texts (PreArm: ...) in the log and journal
    set_failsafes: bool = False  # pre-flight sets failsafes that would fly home to land (else refuses)


# An event heard this much before it is journaled (the pre-flight stage's, kept until the journal
# starts) says when it was heard: `heard`, on the journal's clock.
HEARD_LATE_S = 0.5

RTL_WARNING = (
    "warning: --end rtl indoors: at the end every drone returns to launch in a straight line, through "
    "the walls between (at RTL_ALT_M or RTL_RETURN_ALT); --end land lands each where it ends"
)


@dataclass(frozen=True)
class Outcome:
    phase: RunPhase
    search_s: float | None  # start to every drone's last waypoint
    halt: Trouble | None
    verification: VerificationReport | None
    journal: Path
    resumed: bool


# --- the run ---------------------------------------------------------------------------------


def _describe(item: Note | Trouble, since: float | None, now: float) -> str:
    t = f"{now - since:7.1f} s" if since is not None else "  start  "
    if isinstance(item, Trouble):
        return f"{t}  {item.drone}: TROUBLE {item.kind.value}: {item.detail}"
    who = f"{item.drone}: " if item.drone else ""
    return f"{t}  {who}{item.what}" + (f": {item.detail}" if item.detail else "")


def _header(
    plan: Plan, mission_map: MissionMap, fleet: Fleet, options: RunOptions, outdir: Path, spares: Sequence[Target]
) -> dict:
    spare_ids = {s.drone for s in spares}
    return dict(
        format=FORMAT,
        plan=str(Outdir(outdir).plan),
        environment=plan.environment.to_json(),
        sensor_range_m=plan.sensor_range_m,
        origin=mission_map.origin.to_json(),
        altitude_m=mission_map.altitude_m,
        vehicles={
            t.drone: {"connection": t.connection, "sysid": fleet.sysids.get(t.drone)}
            for t in fleet.targets
            if t.drone not in spare_ids
        },
        spares={s.drone: {"connection": s.connection, "sysid": fleet.sysids.get(s.drone)} for s in spares},
        config={
            "end": options.end.value,
            "accept_radius_m": options.accept_radius_m,
            "position_error_m": plan.position_error_m,
            # what else a replay of the journal needs to decide as the run did (fleet view)
            "replan": options.replan,
            "stuck_after_s": options.stuck_after_s,
            "low_battery_pct": options.low_battery_pct,
        },
    )


def run_search(
    outdir: str | Path,
    targets: Sequence[Target],
    options: RunOptions = RunOptions(),
    *,
    operator: Callable[[], list[Operator]] = lambda: [],
    show: Callable[[str], None] = print,
    view: Callable[[RunCoordinator, Fleet, float], None] | None = None,
    clock: Callable[[], float] = time.time,
    session: Callable[..., GroundSession] = GroundSession,
    spares: Sequence[Target] = (),
    preflight: Callable[[Mapping[str, Readiness]], None] | None = None,
    gate: tuple[StartGate, str] | None = None,
) -> Outcome:
    """Flies the search of OUTDIR (plan.json and missions/) with `targets`, `spares` idle on
    the ground until the team needs them; see the module doc. `preflight` is given each
    vehicle's `Readiness` while the pre-flight checks wait (the journal starts after them).
    `gate` (the gate, this team's name): the search starts only when every team of the gate is
    at its waypoints 0, and aborts if another team ends first (`StartGate`)."""
    if gate is None:
        return _run_search(outdir, targets, options, operator, show, view, clock, session, spares, preflight, None)
    try:
        outcome = _run_search(outdir, targets, options, operator, show, view, clock, session, spares, preflight, gate)
    except BaseException as exc:
        gate[0].leave(gate[1], str(exc) or type(exc).__name__)
        raise
    gate[0].leave(gate[1], f"the run ended {outcome.phase.value}")
    return outcome


def _run_search(
    outdir: str | Path,
    targets: Sequence[Target],
    options: RunOptions,
    operator: Callable[[], list[Operator]],
    show: Callable[[str], None],
    view: Callable[[RunCoordinator, Fleet, float], None] | None,
    clock: Callable[[], float],
    session: Callable[..., GroundSession],
    spares: Sequence[Target],
    preflight: Callable[[Mapping[str, Readiness]], None] | None,
    gate: tuple[StartGate, str] | None,
) -> Outcome:
    outdir = Path(outdir)
    plan = read_plan(Outdir(outdir).plan)
    mission_map, _ = load_missions(outdir)
    check_targets(mission_map, targets)
    taken = {t.drone for t in targets}
    for s in spares:
        if s.drone in taken:
            raise FleetInputError(f"spare {s.drone!r}: that name is already a drone or another spare")
        if any(t.connection == s.connection for t in [*targets, *spares] if t is not s):
            raise FleetInputError(
                f"spare {s.drone!r}: {s.connection} is another vehicle's link; a spare needs a link of its own"
            )
        parse_connection(s.connection)
        taken.add(s.drone)
    missing = {d.id for d in plan.drones} ^ {d.drone for d in mission_map.drones}
    if missing:
        raise FleetInputError(
            f"{outdir}: plan.json and the missions name different drones ({', '.join(sorted(missing))})"
        )
    if options.end is End.RTL:
        show(RTL_WARNING)
    journal_path = Outdir(outdir).journal
    records = read_journal(journal_path) if journal_path.exists() and journal_path.stat().st_size else None
    frame = LocalFrame(mission_map.origin)
    waypoints = {d.id: [(w.x, w.y) for w in d.waypoints] for d in plan.drones}
    config = RunConfig(
        altitude_m=mission_map.altitude_m,
        accept_radius_m=options.accept_radius_m,
        end=options.end,
        stuck_after_s=options.stuck_after_s,
        low_battery_pct=options.low_battery_pct,
        first_seq=1 if mission_map.firmware.has_home_item else 0,
        position_error_m=plan.position_error_m,
        separation_m=plan.separation_m or 0.0,
        gated=gate is not None,
    )
    coord = RunCoordinator(
        mission_map,
        waypoints,
        config,
        spares=[s.drone for s in spares],
        replan=options.replan,
        homing=homing(plan) if options.end is End.HOME else None,
        relief_route=StandOffs(plan, flyable_space(plan.environment, plan.clearance_m).reachable).relief
        if spares
        else None,
    )
    if records is not None:
        spares_missing = sorted(set(records[0].get("spares", {})) - {s.drone for s in spares})
        if spares_missing:
            raise FleetInputError(
                f"{journal_path}: the run being resumed has spare(s) {', '.join(spares_missing)}: "
                "give them again with --spare NAME=CONNECTION"
            )
        replay(records, coord)
        if coord.finished:
            raise FleetInputError(
                f"{journal_path}: this run already ended ({coord.phase.value}); "
                "move the journal away to fly the plan again"
            )
    # a resumed run does not wait for the drones it already lost
    lost = frozenset(d for d, x in coord.drones.items() if x.lost) if records is not None else frozenset()
    fleet = Fleet([*targets, *spares], link_timeout_s=options.link_timeout_s, session=session, optional=lost)
    try:
        missing_hb = fleet.discover(options.heartbeat_timeout_s, optional=lost)
        if missing_hb:
            crowded = [
                t.connection
                for t in fleet.targets
                if t.drone in missing_hb and t.sysid is None and len(fleet.autopilots(t.connection)) > 1
            ]
            if crowded:
                raise PreflightRefused(
                    f"{crowded[0]}: several vehicles answer there; name each drone's "
                    "with --connect and --sysid ID=N; nothing was flown"
                )
            raise PreflightRefused(
                f"no heartbeat within {options.heartbeat_timeout_s:g} s from {', '.join(missing_hb)}; nothing was flown"
            )
        for gcs in fleet.sessions.values():
            drones = {
                fleet.sysids[t.drone]: t.drone
                for t in fleet.targets
                if fleet.session(t.drone) is gcs and t.drone in fleet.sysids
            }
            gcs.link.add(Observer(drones, frame, clock))
            if options.position_hz > 0 and gcs.streams is not None:
                gcs.streams.set_rate(GLOBAL_POSITION_INT, options.position_hz)
            _ask_true_positions(fleet, gcs, drones, options.position_hz or DEFAULT_RATES_HZ[GLOBAL_POSITION_INT])
        if records is None:
            # a spare's distance is checked against the floor's centre (it has no start yet)
            centre = plan.environment.polygon.centroid
            starts = {d.id: (d.waypoints[0].x, d.waypoints[0].y) for d in plan.drones}
            starts.update({s.drone: (centre.x, centre.y) for s in spares})
            await_ready(
                fleet,
                starts,
                firmware=mission_map.firmware,
                frame=frame,
                timeout_s=options.preflight_timeout_s,
                limits=options.limits,
                show=show,
                altitude_m=mission_map.altitude_m,
                accept_radius_m=options.accept_radius_m,
                position_error_m=plan.position_error_m,
                set_failsafes=options.set_failsafes,
                watch=preflight,
            )
            uploaded = _upload(outdir, fleet, [t.drone for t in targets], show, fence=options.fence)
            for gcs in fleet.sessions.values():
                for m in gcs.link.machines:
                    if isinstance(m, Observer):
                        m.mission_uploaded()
                        if not options.verbose:
                            m.forget_warmup()
        with Journal(journal_path) as journal:
            if records is None:
                journal.write("run", clock(), **_header(plan, mission_map, fleet, options, outdir, spares))
                journal.write(
                    "info",
                    clock(),
                    what="upload",
                    results=[{"drone": r.drone, "ok": r.ok, "detail": r.detail} for r in uploaded],
                )
            context = ReplanContext(
                plan,
                mission_map,
                outdir,
                lambda folder, drones: _upload(folder, fleet, drones, show, check=False, fence=options.fence),
                options.replan_time_limit_s,
            )
            with ThreadPoolExecutor(max_workers=1, thread_name_prefix="replan") as pool:
                try:
                    return _drive(
                        coord,
                        fleet,
                        journal,
                        frame,
                        options,
                        operator=operator,
                        show=show,
                        view=view,
                        clock=clock,
                        resumed=records is not None,
                        context=context,
                        pool=pool,
                        gate=gate,
                    )
                finally:
                    pool.shutdown(wait=False, cancel_futures=True)
    finally:
        fleet.close()


def _at_gate(coord: RunCoordinator, gate: tuple[StartGate, str], handle, show) -> bool:
    """One look at the start gate: this team arrives once ready; `Go` when every team has; an
    abort when another team ended first. True once the gate no longer matters."""
    start_gate, team = gate
    if coord.team_ready or coord.search_started_s is not None:  # a resumed run may be past it
        start_gate.arrive(team)
    if coord.phase not in (RunPhase.STARTING, RunPhase.PAUSED):
        return coord.search_started_s is not None or coord.finished
    if start_gate.is_open:
        handle(Go())
        return True
    if start_gate.broken is not None:
        show(f"another team will not start ({start_gate.broken}): aborting")
        handle(Operator(OperatorAction.ABORT))
        return True
    return False


def _ask_true_positions(fleet: Fleet, gcs: GroundSession, drones: Mapping[int, str], hz: float) -> None:
    """Asks every ArduPilot vehicle on `gcs` for SIMSTATE, the simulated true position, once:
    SITL streams it (journaled as `TruePosition`), real autopilots refuse and nothing follows."""
    for sysid in drones:
        if gcs.firmware(sysid).name == "ardupilot":
            params = (SIMSTATE, 1e6 / hz)
            gcs.link.add(CommandSender((sysid, 1), MavCmd.SET_MESSAGE_INTERVAL, params, own_sysid=gcs.sysid, retries=0))


def _observed(fleet: Fleet) -> list[tuple[float | None, Event]]:
    """What the vehicles said since the last call, each with when it was heard (None: now)."""
    events: list[tuple[float | None, Event]] = []
    for gcs in fleet.sessions.values():
        for m in gcs.link.machines:
            if isinstance(m, Observer):
                events += m.drain()
        for e in gcs.events():
            drone = next((d for d, s in fleet.sysids.items() if s == e.sysid and fleet.session(d) is gcs), None)
            if drone is not None and e.compid == 1 and e.kind in (LinkEventKind.LOST, LinkEventKind.REGAINED):
                events.append((None, LinkLost(drone) if e.kind is LinkEventKind.LOST else LinkRegained(drone)))
    return events


def _upload(
    outdir: Path,
    fleet: Fleet,
    drones: Sequence[str],
    show: Callable[[str], None],
    *,
    check: bool = True,
    fence: bool = True,
) -> list[VehicleResult]:
    """Uploads OUTDIR's missions to `drones`. `check`: before the run, a failure or a vehicle
    silent afterwards is `RunFailed`; during it (a re-plan) the results are returned and the
    link events of the gap are left to the caller (`_silent_after_upload`)."""
    targets = [Target(t.drone, t.connection, fleet.sysids[t.drone]) for t in fleet.targets if t.drone in drones]

    def report(r: VehicleResult) -> None:
        show(f"{r.drone}: upload {'OK' if r.ok else 'FAILED'}: {r.detail}")

    results = upload_missions(
        outdir, targets, session=lambda conn: Borrowed(fleet.sessions[conn]), report=report, fence=fence
    )
    if not check:
        return results
    failed = [r.drone for r in results if not r.ok]
    if failed:
        raise RunFailed(f"upload failed for {', '.join(failed)}: the fleet does not hold this plan; nothing was flown")
    # Each upload blocks the other links: their heartbeat monitors see a gap (LOST, then
    # REGAINED once the waiting bytes are read). Catch up, forget those, and check liveness.
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        fleet.step(0.05)
    for gcs in fleet.sessions.values():
        gcs.events()
    silent = [t.drone for t in fleet.targets if not fleet.alive(t.drone)]
    if silent:
        raise RunFailed(f"no heartbeat from {', '.join(silent)} after the upload; nothing was flown")
    return results


def _silent_after_upload(fleet: Fleet, coord: RunCoordinator) -> list[Event]:
    """After an upload mid-run: catch up on the links, forget the heartbeat gaps the blocking
    transfer caused, and report as lost every drone still silent."""
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        fleet.step(0.05)
    for gcs in fleet.sessions.values():
        gcs.events()
    return [LinkLost(d) for d, x in coord.drones.items() if not x.lost and not fleet.alive(d)]


def _drive(
    coord: RunCoordinator,
    fleet: Fleet,
    journal: Journal,
    frame: LocalFrame,
    options: RunOptions,
    *,
    operator,
    show,
    view,
    clock,
    resumed: bool,
    context: ReplanContext,
    pool,
    gate: tuple[StartGate, str] | None = None,
) -> Outcome:
    executor = Executor(fleet, frame)
    gate_passed = gate is None
    job: ReplanJob | None = None
    started = time.monotonic()
    ending_since: float | None = None

    def handle(ev: Event, heard: float | None = None) -> None:
        now = clock()
        late = {} if heard is None or now - heard < HEARD_LATE_S else {"heard": heard}
        journal.write("event", now, event=ev.to_json(), **late)
        coord.handle(ev, now)
        for item in coord.notes():
            journal.write("note", now, note=item.to_json())
            on_note(item, now)

    def on_note(item: Note | Trouble, now: float) -> None:
        show(_describe(item, coord.search_started_s, now))
        if isinstance(item, Note) and item.what is NoteKind.HALTED:
            report, at_s = halt_report(read_journal(journal.path), cell_m=options.cell_m)
            lines = describe_contamination(report, at_s)
            journal.write("info", clock(), what="contamination", lines=lines)
            for line in lines + ["waiting for the operator: resume, abort, or release DRONE"]:
                show(line)

    if resumed:
        show(f"resuming the run journaled in {journal.path} ({coord.phase.value})")
        fleet.step(0.0)
        settle_end = time.monotonic() + 1.5
        while time.monotonic() < settle_end:
            fleet.step(0.05)
            for heard, ev in _observed(fleet):
                handle(ev, heard)
        for cmd in coord.pending():
            if coord.drones[cmd.drone].lost:
                continue
            current = coord.drones[cmd.drone].current_seq
            if isinstance(cmd, SetCurrent) and current is not None and current >= cmd.seq:
                handle(CommandDone(cmd.drone, cmd.command_id, True, "carried out before the restart"))
            else:
                journal.write("command", clock(), command=cmd.to_json(), resent=True)
                if (res := executor.start(cmd)) is not None:
                    handle(res)
    while not coord.finished:
        fleet.step(0.02)
        for heard, ev in _observed(fleet):
            handle(ev, heard)
        for ev in executor.done() + list(operator()):
            handle(ev)
        now = clock()
        if (
            options.timeout_s is not None
            and time.monotonic() - started > options.timeout_s
            and coord.phase not in (RunPhase.ABORTED,)
        ):
            show(f"the run took longer than {options.timeout_s:g} s: aborting")
            handle(Operator(OperatorAction.ABORT))
        if coord.phase in (RunPhase.ABORTED, RunPhase.FINISHING):
            ending_since = ending_since or time.monotonic()
            if time.monotonic() - ending_since > options.land_timeout_s:
                show(f"gave up waiting {options.land_timeout_s:g} s for the vehicles to land")
                break
        if not gate_passed and gate is not None:
            gate_passed = _at_gate(coord, gate, handle, show)
        need = coord.replan_need()
        if need is None:
            job = None
        elif job is None or job.need.serial != need.serial:
            job = ReplanJob(need, context, pool)
        if job is not None and (answer := job.step(clock(), journal.write, show)) is not None:
            job = None
            handle(answer)
            if isinstance(answer, Replanned):
                for ev in _silent_after_upload(fleet, coord):
                    handle(ev)
            now = clock()
        cmds = coord.poll(now)
        notes = coord.notes()
        if cmds or notes:
            journal.write("poll", now)
        for cmd in cmds:
            journal.write("command", now, command=cmd.to_json())
            if (res := executor.start(cmd)) is not None:
                handle(res)
        for item in notes:
            journal.write("note", now, note=item.to_json())
            on_note(item, now)
        if view is not None:
            view(coord, fleet, now)
    records = read_journal(journal.path)
    verification = None
    if coord.search_started_s is not None:
        report, _ = halt_report(records, cell_m=options.cell_m)
        verification = report
    t0, t1 = coord.search_started_s, coord.search_cleared_s
    return Outcome(
        coord.phase,
        None if t0 is None or t1 is None else t1 - t0,
        coord.halt,
        verification,
        journal.path,
        resumed,
    )
