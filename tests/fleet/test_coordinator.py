"""The RunCoordinator alone, fed scripted telemetry: start-up, hold releases only on real
arrival, refusals, lost drones, the operator, the end, and replay from the journal."""

from __future__ import annotations

import pytest
from coordinator_harness import ALT, Script
from fleet_helpers import ORIGIN, waypoints

from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import (
    Arm,
    Go,
    GoTo,
    ItemReached,
    LinkLost,
    MissionCurrent,
    NoteKind,
    Operator,
    OperatorAction,
    Position,
    Rebooted,
    SetCurrent,
    SetMode,
    Status,
    Takeoff,
    Trouble,
    TroubleKind,
    event_from_json,
)
from fleet.manager.journal import Journal, read_journal, replay
from fleet.manager.run_state import DronePhase, RunConfig, RunPhase
from missions.mission import End
from planner.floors.floorplan import floor_from_rings
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint


def test_start_up_goes_guided_arm_takeoff_then_to_waypoint_zero_and_auto():
    s = Script()
    first = s.poll()
    assert sorted((type(c), c.drone) for c in first) == [(SetMode, "d1"), (SetMode, "d2")]
    assert all(c.mode == "GUIDED" for c in first)
    s.answer(first)
    assert [type(c) for c in s.poll()] == [Arm, Arm]
    s.answer(s.of(Arm))
    takeoffs = s.poll()
    assert [(type(c), c.alt_m) for c in takeoffs] == [(Takeoff, ALT)] * 2
    s.answer(takeoffs)
    s.at("d1", 0, 0, alt=1.0)  # still climbing: nothing yet
    assert s.poll() == []
    s.at("d1", 0, 0)
    s.at("d2", 3, 0)
    gotos = s.poll()
    assert sorted((c.drone, c.x_m, c.y_m) for c in gotos) == [
        (
            "d1",
            4,
            4,
        ),
        ("d2", 4, 4),
    ]
    assert s.coord.phase is RunPhase.STARTING
    assert s.poll(2.5) and len(s.of(GoTo)) == 4  # resent until it gets there
    s.at("d1", 4, 4)
    assert s.poll() == []  # d2 is not at its start yet: nobody starts
    s.at("d2", 4.2, 4)  # within the 0.3 m acceptance radius
    starts = s.poll()
    assert s.coord.phase is RunPhase.SEARCHING
    assert [(type(c), c.seq) for c in starts] == [(SetCurrent, 1)] * 2
    s.answer(starts)
    autos = s.poll()
    assert [c.mode for c in autos] == ["AUTO", "AUTO"]
    s.answer(autos)
    assert {v.drone: v.phase for v in s.coord.view()} == {"d1": DronePhase.FLYING, "d2": DronePhase.FLYING}


def test_a_gated_team_waits_at_its_start_for_go():
    """One team of a building: ready at its waypoints 0 it says so once and holds there; only
    `Go` (every team ready, a journaled event) starts its search."""
    s = Script(gated=True)
    s.answer(s.poll())  # GUIDED
    s.answer(s.poll())  # Arm
    s.answer(s.poll())  # Takeoff
    for d in s.plan.drones:
        s.at(d.id, 0.0, 0.0)
    s.poll()
    for d in s.plan.drones:
        s.at(d.id, d.waypoints[0].x, d.waypoints[0].y)
    assert s.poll() == [] and s.poll(5.0) == []
    assert s.coord.team_ready and s.coord.phase is RunPhase.STARTING
    assert s.what().count(NoteKind.TEAM_READY) == 1 and NoteKind.SEARCH_STARTED not in s.what()
    assert Go().to_json() == {"type": "Go"} and event_from_json({"type": "Go"}) == Go()
    s.send(Go())
    assert [(type(c), c.seq) for c in s.poll()] == [(SetCurrent, 1)] * 2
    assert s.coord.phase is RunPhase.SEARCHING and NoteKind.SEARCH_STARTED in s.what()


def test_hold_released_only_after_the_explorer_really_arrived():
    s = Script()
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    hold = d2.holds[0]
    s.send(MissionCurrent("d2", hold.seq))  # the guard is at its hold
    s.send(MissionCurrent("d1", d1.reach_seq[2]))  # the explorer is *told* to go to waypoint 2
    s.at("d1", 36, 20)  # ... and is on its way, 16 m off
    s.send(ItemReached("d1", d1.reach_seq[1]))  # it reached waypoint 1 (not what d2 waits for)
    for _ in range(20):
        s.poll()
    assert s.of(SetCurrent, "d2") == [c for c in s.of(SetCurrent, "d2") if c.seq == 1]
    s.send(ItemReached("d1", d1.reach_seq[2]))
    release = s.poll()
    assert [(type(c), c.drone, c.seq) for c in release] == [(SetCurrent, "d2", hold.resume_seq)]
    s.answer(release)
    assert "hold released" in s.what()
    assert s.coord.view()[1].holding is None


def test_hold_released_only_with_the_guard_at_its_post_as_well():
    """ArduCopter sends no MISSION_ITEM_REACHED for NAV_LOITER_UNLIM: the guard's arrival is its
    MISSION_CURRENT at the hold and its position within the acceptance radius of the post."""
    s = Script()
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.at("d2", 4, 6)  # pushed 2 m off its post (4, 4)
    s.send(MissionCurrent("d2", d2.holds[0].seq))
    s.send(ItemReached("d1", d1.reach_seq[2]))  # what the guard waits for happened
    for _ in range(10):
        s.poll()
    assert not [c for c in s.of(SetCurrent, "d2") if c.seq == d2.holds[0].resume_seq]
    assert "stuck" not in [n.kind.value for n in s.notes if isinstance(n, Trouble)]
    s.at("d2", 4.1, 4.1)  # back at its post
    s.poll()
    assert [c.seq for c in s.of(SetCurrent, "d2")][-1] == d2.holds[0].resume_seq


@pytest.mark.parametrize("evidence", ["radius", "moved_on"])
def test_position_in_the_acceptance_radius_or_moving_on_counts_as_arrival(evidence):
    s = Script()
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.send(MissionCurrent("d2", d2.holds[0].seq))
    s.send(MissionCurrent("d1", d1.reach_seq[2]))
    s.at("d1", 36, 33.5)  # 2.5 m off: not yet
    assert not s.poll()
    if evidence == "radius":
        s.at("d1", 36, 35.8)  # 0.2 m off: within the 0.3 m radius
    else:
        s.send(MissionCurrent("d1", d1.end_seq))
    assert [c.seq for c in s.poll()] == [d2.holds[0].resume_seq]


def test_moving_on_is_no_evidence_before_the_vehicle_restarted_its_mission():
    s = Script()
    s.to_search(restart_seen=False)
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.send(MissionCurrent("d2", d2.holds[0].seq))
    s.send(MissionCurrent("d1", d1.end_seq))  # a stale current item from an earlier mission
    assert not s.poll()
    assert s.coord.reached("d1").keys() == {0}


def test_refused_release_is_retried():
    s = Script(retry_s=1.0)
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.send(MissionCurrent("d2", d2.holds[0].seq))
    s.send(ItemReached("d1", d1.reach_seq[2]))
    first = s.poll()
    s.answer(first, ok=False, detail="DENIED")
    assert s.poll(0.5) == []
    again = s.poll(0.6)
    assert [(c.drone, c.seq) for c in again] == [("d2", d2.holds[0].resume_seq)]
    assert again[0].command_id != first[0].command_id


def test_start_up_refusals_abort_the_run_after_the_retries():
    s = Script(max_start_retries=2)
    for _ in range(3):
        cmds = s.poll(1.1)
        s.answer([c for c in cmds if c.drone == "d1"], ok=False, detail="FAILED")
    assert s.coord.phase is RunPhase.ABORTED
    assert "aborted" in s.what()


def test_lost_drone_halts_every_guard_and_waits_for_the_operator():
    s = Script()
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.send(MissionCurrent("d2", d2.holds[0].seq))
    s.send(LinkLost("d1"))
    loiters = s.poll()
    assert s.coord.phase is RunPhase.HALTED
    assert s.coord.halt.kind is TroubleKind.LOST and s.coord.halt.drone == "d1"
    assert [(c.drone, c.mode) for c in loiters] == [("d2", "HOLD")]
    s.send(ItemReached("d1", d1.reach_seq[2]))  # late news from d1: still no release while halted
    assert not [c for c in s.poll() if isinstance(c, SetCurrent)]
    s.send(Operator(OperatorAction.RESUME))
    resumed = s.poll()
    assert [(type(c), c.drone) for c in resumed][:1] == [(SetMode, "d2")]
    assert any(isinstance(c, SetCurrent) for c in resumed + s.poll())  # now the waits are met


def test_operator_pause_resume_and_release_by_hand():
    s = Script()
    s.to_search()
    d2 = s.map.drone("d2")
    s.send(Operator(OperatorAction.PAUSE))
    assert sorted(c.mode for c in s.poll()) == ["HOLD", "HOLD"]
    assert s.coord.phase is RunPhase.PAUSED
    s.send(Operator(OperatorAction.RELEASE, "d2"))
    assert "nothing to release" in s.what()
    s.send(MissionCurrent("d2", d2.holds[0].seq))
    s.send(Operator(OperatorAction.RELEASE, "d2"))
    assert [(type(c), c.seq) for c in s.poll()] == [(SetCurrent, d2.holds[0].resume_seq)]
    s.send(Operator(OperatorAction.RESUME))
    assert sorted(c.mode for c in s.poll()) == ["AUTO", "AUTO"]


def test_search_complete_then_rtl_then_done():
    s = Script(end=End.RTL)
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.send(ItemReached("d1", d1.reach_seq[2]))
    s.send(ItemReached("d2", d2.reach_seq[1]))
    rtl = s.poll()
    assert s.coord.phase is RunPhase.FINISHING and s.coord.search_cleared_s is not None
    assert sorted(c.mode for c in rtl) == ["RTL", "RTL"]
    s.send(Status("d1", "RTL", False, 80))
    assert s.coord.phase is RunPhase.FINISHING
    s.send(Status("d2", "RTL", False, 80))
    assert s.coord.finished and s.coord.phase is RunPhase.DONE


def test_search_complete_then_home_along_the_route_then_land():
    """--end home: each drone flies the points `homing` gives (GUIDED, GoTo one after the
    other, resent until it gets there), lands at the last, and the run is done once all landed."""
    asked = []

    def homing(drone, here, home):
        asked.append((drone, here, home))
        return ((40.0, 0.0), home) if drone == "d1" else (home,)

    s = Script(end=End.HOME)
    s.coord.homing = homing
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.send(ItemReached("d1", d1.reach_seq[2]))
    s.at("d1", 36, 36)
    s.send(ItemReached("d2", d2.reach_seq[1]))
    out = s.poll()
    assert sorted(asked) == [("d1", (36, 36), (0.0, 0.0)), ("d2", (4, 4), (0.0, 0.0))]
    assert s.coord.phase is RunPhase.FINISHING
    assert sorted((type(c).__name__, c.drone) for c in out) == [
        ("GoTo", "d1"),
        ("GoTo", "d2"),
        ("SetMode", "d1"),
        ("SetMode", "d2"),
    ]
    assert {c.mode for c in out if isinstance(c, SetMode)} == {"GUIDED"}
    assert [(c.x_m, c.y_m) for c in out if isinstance(c, GoTo) and c.drone == "d1"] == [(40.0, 0.0)]
    assert [(c.x_m, c.y_m) for c in s.poll(2.5) if isinstance(c, GoTo)] == [(40.0, 0.0), (0.0, 0.0)]  # resent
    s.at("d1", 40, 0.2)
    assert [(c.x_m, c.y_m) for c in s.poll() if isinstance(c, GoTo)] == [(0.0, 0.0)]
    s.at("d2", 0.1, 0.0)
    s.at("d1", 0.0, 0.1)
    assert sorted((c.drone, c.mode) for c in s.poll()) == [("d1", "LAND"), ("d2", "LAND")]
    assert s.what().count(NoteKind.HOME) == 2
    s.send(Status("d1", "LAND", False, 80))
    assert s.coord.phase is RunPhase.FINISHING
    s.send(Status("d2", "LAND", False, 80))
    assert s.coord.finished and s.coord.phase is RunPhase.DONE


def test_with_no_route_home_it_lands_where_it_is():
    from planner.errors import NoPlanError

    def homing(drone, here, home):
        raise NoPlanError("no flyable route")

    s = Script(end=End.HOME)
    s.coord.homing = homing
    s.to_search()
    d1, d2 = s.map.drone("d1"), s.map.drone("d2")
    s.send(ItemReached("d1", d1.reach_seq[2]))
    s.send(ItemReached("d2", d2.reach_seq[1]))
    assert sorted(c.mode for c in s.poll()) == ["LAND", "LAND"]
    assert s.what().count(NoteKind.HOME) == 2


def test_disarm_in_flight_and_low_battery_are_troubles():
    s = Script(low_battery_pct=20)
    s.to_search()
    s.send(Status("d2", "AUTO", True, 19))
    assert s.coord.phase is RunPhase.HALTED and s.coord.halt.kind is TroubleKind.LOW_BATTERY
    s.send(Operator(OperatorAction.RESUME))
    s.send(Status("d1", "AUTO", True, 90))
    s.send(Status("d1", "STABILIZE", False, 90))
    assert s.coord.phase is RunPhase.SEARCHING  # a landing, a crash or a reboot: not told yet
    s.send(Rebooted("d1"))  # booting again
    assert s.coord.halt.kind is TroubleKind.REBOOTED


@pytest.mark.parametrize(
    "alt, kind, detail",
    [
        (0.05, TroubleKind.LANDED, "disarmed on the ground in LOITER: it landed"),
        (2.4, TroubleKind.CRASHED, "disarmed 2.4 m above home in LOITER: it crashed"),
    ],
)
def test_disarm_in_flight_is_a_landing_or_a_crash_not_a_reboot(alt, kind, detail):
    s = Script()
    s.to_search()
    s.send(Status("d1", "AUTO", True, 90))
    s.at("d1", 10.0, 4.0, alt)
    s.send(Status("d1", "LOITER", False, 90))
    s.poll(1.0)
    assert s.coord.phase is RunPhase.SEARCHING
    s.poll(2.5)  # no reboot seen within the grace
    assert s.coord.phase is RunPhase.HALTED
    assert (s.coord.halt.kind, s.coord.halt.detail) == (kind, detail)
    s.send(Rebooted("d1"))  # a reboot noticed later is noted, not a second halt
    assert [n.kind for n in s.notes if isinstance(n, Trouble)] == [kind, TroubleKind.REBOOTED]


def test_a_late_status_from_before_arming_is_no_reboot():
    s = Script()
    s.to_search()
    s.send(Status("d1", "GUIDED", False, 90))  # the last heartbeat before arming, delivered late
    assert s.coord.phase is RunPhase.SEARCHING


def test_replaying_the_journal_gives_back_the_state(tmp_path):
    s = Script()
    path = tmp_path / "run.jsonl"
    with Journal(path) as journal:
        journal.write("run", s.now, format="labyrinth-run-journal/1")
        original_handle, original_poll = s.coord.handle, s.coord.poll

        def handle(event, now):
            journal.write("event", now, event=event.to_json())
            original_handle(event, now)

        def poll(now):
            out = original_poll(now)
            if out:
                journal.write("poll", now)
            return out

        s.coord.handle, s.coord.poll = handle, poll
        s.to_search()
        d1, d2 = s.map.drone("d1"), s.map.drone("d2")
        s.send(MissionCurrent("d2", d2.holds[0].seq))
        s.send(ItemReached("d1", d1.reach_seq[2]))
        release = s.poll()  # sent, not yet answered when the manager "dies"
    fresh = RunCoordinator(s.map, waypoints(s.plan), RunConfig(altitude_m=ALT))
    replay(read_journal(path), fresh)
    assert fresh.phase is RunPhase.SEARCHING
    assert fresh.reached("d1") == s.coord.reached("d1")
    assert [(type(c), c.drone, c.seq, c.command_id) for c in fresh.pending()] == [
        (type(c), c.drone, c.seq, c.command_id) for c in release
    ]
    assert [v.phase for v in fresh.view()] == [v.phase for v in s.coord.view()]


def test_a_drone_not_moving_while_it_should_fly_is_stuck_but_a_holding_guard_is_not():
    s = Script(stuck_after_s=5.0)
    s.to_search()
    d2 = s.map.drone("d2")
    s.send(MissionCurrent("d2", d2.holds[0].seq))  # d2 holds: waiting is its job
    s.send(MissionCurrent("d1", s.map.drone("d1").reach_seq[1]))
    for _ in range(40):
        s.at("d1", 10.0, 4.2)  # d1 hovers on its way, less than 0.5 m apart
        s.poll(0.1)
    assert s.coord.phase is RunPhase.SEARCHING
    deadline = s.coord.next_deadline()
    assert deadline is not None and deadline > s.now
    for _ in range(20):
        s.at("d1", 10.2, 4.0)
        s.poll(0.1)
    troubles = [n for n in s.notes if isinstance(n, Trouble)]
    assert [(t.drone, t.kind) for t in troubles] == [("d1", TroubleKind.STUCK)]
    assert s.coord.phase is RunPhase.HALTED


def test_torn_last_journal_line_is_dropped(tmp_path):
    path = tmp_path / "run.jsonl"
    with Journal(path) as j:
        j.write("run", 1.0, format="labyrinth-run-journal/1")
        j.write("event", 2.0, event=Position("d1", 1.0, 2.0, 3.0).to_json())
    with path.open("a") as f:
        f.write('{"t": 3.0, "kind": "ev')
    records = read_journal(path)
    assert [r["kind"] for r in records] == ["run", "event"]


def _corridor_plan(*drones: tuple[str, tuple, ...]) -> Plan:
    """A 40 m x 8 m corridor; each drone (id, waypoints) with (x, y) or (x, y, waits_for)."""
    floor = floor_from_rings([(0, 0), (40, 0), (40, 8), (0, 8)])
    plans = tuple(
        DronePlan(d, tuple(Waypoint(p[0], p[1], tuple(WaitFor(*w) for w in p[2:])) for p in points))
        for d, *points in drones
    )
    return Plan(floor, plans, origin=ORIGIN, speed_m_s=5.0, altitude_m=ALT)


def _in_corridor(*drones: tuple[str, tuple, ...], **config):
    """The corridor plan searching (`Script` with `config`), each drone's mission current at
    its waypoint 1, or at the hold after it; (the script, each drone's mission map)."""
    s = Script(_corridor_plan(*drones), **config)
    s.to_search()
    m = {d.drone: d for d in s.map.drones}
    for d in m.values():
        hold = d.hold_at(1)
        s.send(MissionCurrent(d.drone, d.reach_seq[1] if hold is None else hold.seq))
    return s, m


def _modes(cmds, drone=None):
    return [(c.drone, c.mode) for c in cmds if isinstance(c, SetMode) and (drone is None or c.drone == drone)]


def test_a_drone_closing_on_a_teammate_within_the_separation_waits_until_apart_and_a_guard_never_does():
    """d2 follows d1 down the corridor and catches up (0.8 m, separation 1.1 m): it holds, and
    flies on once d1 is 1.3 m ahead (the 0.2 m margin). d1, closing on the guard d3 at its post
    (waiting for d1's waypoint 1), does not wait for it (d3 will not move off before d1 gets
    there), and d3, holding its post, is never told to hold."""
    s, m = _in_corridor(
        ("d1", (10, 4), (36, 4)),
        ("d2", (4, 4), (30, 4)),
        ("d3", (20, 4), (20, 6, ("d1", 1)), (25, 6)),
        separation_m=1.1,
        separation_lookahead_s=0.0,
    )
    s.at("d3", 20, 6)
    s.at("d1", 12, 4)
    s.at("d2", 11.2, 4)
    held = s.poll()
    assert _modes(held) == [("d2", "HOLD")]
    assert [n.detail for n in s.notes if n.what == NoteKind.SEPARATION_WAIT] == ["d1 0.80 m ahead"]
    s.answer(held)
    s.at("d1", 12.2, 4)  # 1.0 m: closer than the separation and its margin
    assert s.poll() == [] and s.coord.drones["d2"].waiting is not None
    s.at("d1", 12.6, 4)  # 1.4 m
    resumed = s.poll()
    assert _modes(resumed) == [("d2", "AUTO")]
    assert NoteKind.SEPARATION_RESUMED in s.what()
    s.answer(resumed)
    s.at("d2", 12, 4)
    s.at("d1", 19.5, 5.8)  # 0.54 m from the guard at its post, flying on past it
    for _ in range(5):
        assert _modes(s.poll()) == []
    assert ("d3", "HOLD") not in _modes(s.sent)  # the guard was never held
    assert s.what().count(NoteKind.SEPARATION_WAIT) == 1


def test_two_drones_closing_head_on_never_both_wait():
    """Head-on in the corridor, 0.8 m apart: only d2 (the later id) holds; it flies on once d1
    has passed it (no longer ahead), although still within the separation."""
    s, m = _in_corridor(("d1", (4, 4), (36, 4)), ("d2", (36, 4), (4, 4)), separation_m=1.1, separation_lookahead_s=0.0)
    s.at("d1", 19.5, 4)
    s.at("d2", 20.3, 4)
    held = s.poll()
    assert _modes(held) == [("d2", "HOLD")]
    s.answer(held)
    for x in (19.8, 20.1):  # d1 flies on past the waiting d2
        s.at("d1", x, 4.5)
        assert _modes(s.poll()) == []
    s.at("d1", 20.6, 4.5)  # past it: d2's way ahead is clear
    assert _modes(s.poll()) == [("d2", "AUTO")]
    assert ("d1", "HOLD") not in _modes(s.sent)


def test_a_wait_that_lasts_too_long_is_let_go():
    """d1 stops 0.8 m ahead of d2 and stays: after `separation_wait_s` d2 goes on, saying so,
    and does not wait for d1 again until they are apart."""
    s, m = _in_corridor(
        ("d1", (10, 4), (36, 4)),
        ("d2", (4, 4), (30, 4)),
        separation_m=1.1,
        separation_wait_s=5.0,
        separation_lookahead_s=0.0,
    )
    s.at("d1", 12, 4)
    s.at("d2", 11.2, 4)
    s.answer(s.poll())
    assert _modes(s.poll(4.0)) == []
    assert _modes(s.poll(1.5)) == [("d2", "AUTO")]
    assert [n.detail for n in s.notes if n.what == NoteKind.SEPARATION_RESUMED][0].startswith("waited 5.")
    s.at("d2", 11.4, 4)
    assert _modes(s.poll()) == []  # waived
    s.at("d2", 11.4, 4)
    s.at("d1", 13, 4)  # 1.6 m: apart, so a later approach counts again
    s.poll()
    s.at("d2", 12.3, 4)
    assert _modes(s.poll()) == [("d2", "HOLD")]


def test_no_separation_no_waits():
    s, _ = _in_corridor(("d1", (10, 4), (36, 4)), ("d2", (4, 4), (30, 4)))
    s.at("d1", 12, 4)
    s.at("d2", 11.8, 4)
    assert _modes(s.poll()) == []


def test_of_two_drones_waiting_for_each_other_the_later_id_waits():
    """d1 waits for d2 ahead of it (d2 flying north, away from d1); d2 then turns west, onto
    the waiting d1: d2 waits and d1 goes first, so that neither flies into a drone holding still."""
    s, m = _in_corridor(
        ("d1", (4, 4), (36, 4)), ("d2", (20, 2), (20, 6), (4, 4)), separation_m=1.1, separation_lookahead_s=0.0
    )
    s.at("d1", 19.2, 4)
    s.at("d2", 20, 4.2)
    s.answer(held := s.poll())
    assert _modes(held) == [("d1", "HOLD")]
    s.send(MissionCurrent("d2", m["d2"].reach_seq[2]))  # on to (4, 4): towards d1
    s.at("d2", 19.9, 4.6)
    swapped = s.poll()
    assert sorted(_modes(swapped)) == [("d1", "AUTO"), ("d2", "HOLD")]
    assert "d2 waits for it instead" in [n.detail for n in s.notes if n.what == NoteKind.SEPARATION_RESUMED]


def test_a_drone_waits_behind_a_teammate_holding_for_someone_else():
    """d3 stands off at its hold until d2 gets somewhere (as a relief waits for the drone it
    relieves to leave): d1, flying onto it, waits (it would not for a hold waiting for d1)."""
    s, m = _in_corridor(
        ("d1", (10, 4), (36, 4)),
        ("d2", (4, 4), (2, 4)),
        ("d3", (20, 2), (20, 4, ("d2", 1)), (25, 6)),
        separation_m=1.1,
        separation_lookahead_s=0.0,
    )
    s.at("d3", 20, 4)
    s.at("d1", 19.2, 4)
    assert _modes(s.poll()) == [("d1", "HOLD")]
