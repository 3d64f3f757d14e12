"""Re-planning without I/O: the coordinator's REPLANNING / RESTAGING phases fed scripted
events, its replay from the journal, the team's takeover deliberation, transit routes and the
assignment of a fresh plan's slots to vehicles."""

from __future__ import annotations

import math

import coordinator_harness
import shapely
from coordinator_harness import ALT
from fleet_helpers import ORIGIN, mission_map, ring_plan, waypoints

from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import (
    Arm,
    CommandDone,
    GoTo,
    ItemReached,
    LinkLost,
    MissionCurrent,
    ReplanFailed,
    Replanned,
    SetCurrent,
    SetMode,
    Status,
    Takeoff,
    Trouble,
    TroubleKind,
)
from fleet.manager.journal import Journal, read_journal, replay
from fleet.manager.run_state import DronePhase, RunConfig, RunPhase
from fleet.manager.takeover import Takeover
from missions.build import build_missions
from planner.floors.transit import transit_route
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint
from planner.replan import assign, plan_floor, transit_costs

TROUBLE = Trouble("d1", TroubleKind.LOST, 5.0)


class Script(coordinator_harness.Script):
    """The ring's team re-planning with the spare s1."""

    def __init__(self, spares=("s1",)):
        super().__init__(spares=spares, replan=True)

    def to_search(self):
        self.at("s1", 6.0, 0.0, 0.0)  # the spare, on the ground
        return super().to_search(over_home=False)


def second_plan() -> Plan:
    """d2 from one corner to the top leg's middle, the spare s1 from the opposite corner (once
    d2 is there) to the bottom leg's middle."""
    floor = ring_plan().environment
    d2 = DronePlan("d2", (Waypoint(36, 36), Waypoint(20, 36)))
    s1 = DronePlan("s1", (Waypoint(4, 4, (WaitFor("d2", 1),)), Waypoint(20, 4)))
    return Plan(floor, (d2, s1), origin=ORIGIN, speed_m_s=5.0, altitude_m=ALT)


def replanned(serial=1) -> Replanned:
    plan = second_plan()
    return Replanned(
        serial,
        2,
        "replan-2/plan.json",
        build_missions(plan, ORIGIN)[1],
        waypoints(plan),
        {"d2": ((36.0, 4.0),), "s1": ()},
    )


def test_a_lost_drone_holds_everyone_and_asks_for_a_plan_of_the_team_left_and_the_spares():
    s = Script()
    s.to_search()
    assert s.coord.phase is RunPhase.SEARCHING
    assert not [c for c in s.sent if c.drone == "s1"]  # the spare stays on the ground, untouched
    s.at("d2", 4.0, 4.0)
    s.send(LinkLost("d1"))
    assert s.coord.phase is RunPhase.REPLANNING and "replanning" in s.what()
    out = s.poll()
    assert [(type(c), c.drone, c.mode) for c in out] == [(SetMode, "d2", "HOLD")]
    need = s.coord.replan_need()
    assert need.serial == 1 and need.index == 2 and need.troubles[-1].drone == "d1"
    assert dict(need.team) == {"d2": (4.0, 4.0)} and dict(need.spares) == {"s1": (6.0, 0.0)}
    # no hold is released while re-planning, however long it takes
    s.send(MissionCurrent("d2", 5))
    assert not [c for c in s.poll(5.0) if isinstance(c, SetCurrent)]


def test_replanned_team_transits_stages_then_starts_the_new_plan_together():
    s = Script()
    s.to_search()
    s.send(LinkLost("d1"))
    s.poll()
    s.send(replanned(serial=7))  # an answer to another replan: ignored
    assert s.coord.phase is RunPhase.REPLANNING and "replan ignored" in s.what()
    s.send(replanned())
    assert s.coord.phase is RunPhase.RESTAGING and s.coord.plan_index == 2
    out = s.poll()
    assert {(type(c), c.drone) for c in out} == {(SetMode, "d2"), (SetMode, "s1"), (GoTo, "d2")}
    goto = next(c for c in out if isinstance(c, GoTo))
    assert (goto.x_m, goto.y_m) == (36.0, 4.0)  # the transit corner first, not waypoint 0
    s.answer(out)
    s.at("d2", 36.0, 4.0)
    out = s.poll()
    assert [(c.x_m, c.y_m) for c in out if isinstance(c, GoTo)] == [(36.0, 36.0)]
    s.answer(out)
    s.at("d2", 36.0, 36.0)
    assert s.coord.drones["d2"].phase is DronePhase.READY
    # the spare takes off from the ground (GUIDED, arm, take-off), then to its waypoint 0;
    # nobody starts before it is there
    s.answer(s.poll())
    assert [type(c) for c in s.sent if c.drone == "s1"] == [SetMode, Arm, Takeoff]
    s.at("s1", 6.0, 0.0, ALT)
    assert [(c.x_m, c.y_m) for c in s.poll() if isinstance(c, GoTo)] == [(4.0, 4.0)]
    assert s.coord.phase is RunPhase.RESTAGING
    s.at("s1", 4.0, 4.0)
    start = s.poll()
    assert s.coord.phase is RunPhase.SEARCHING and s.what().count("search started") == 2
    assert {(type(c), c.drone) for c in start} == {(SetCurrent, "d2"), (SetCurrent, "s1")}
    s.answer(start)
    s.answer(s.poll())  # AUTO
    # the new plan's hold: s1 waits for d2's waypoint 1, in the new mission's numbering
    new_map = replanned().mission_map
    hold = new_map.drone("s1").holds[0]
    s.send(MissionCurrent("s1", hold.seq))
    assert not [c for c in s.poll() if isinstance(c, SetCurrent)]
    s.send(ItemReached("d2", new_map.drone("d2").reach_seq[1]))
    assert [c.seq for c in s.poll() if isinstance(c, SetCurrent) and c.drone == "s1"] == [hold.resume_seq]


def test_replan_failed_halts_and_replay_from_the_journal_gives_the_same_state(tmp_path):
    s = Script()
    s.to_search()
    s.send(LinkLost("d1"))
    s.poll()
    s.send(ReplanFailed(1, "no spare"))
    assert s.coord.phase is RunPhase.HALTED and s.coord.halt.drone == "d1"
    # a second run of the same script, journaled, then replayed into a fresh coordinator
    t = Script()
    t.to_search()
    t.send(LinkLost("d1"))
    t.poll()
    t.send(replanned())
    t.answer(t.poll())
    path = tmp_path / "run.jsonl"
    with Journal(path) as j:
        j.write("run", 0.0, format="labyrinth-run-journal/1")
        for now, ev in t.events:
            if ev is None:
                j.write("poll", now)
            else:
                j.write("event", now, event=ev.to_json())
    fresh = RunCoordinator(
        mission_map(t.plan), waypoints(t.plan), RunConfig(altitude_m=ALT), spares=("s1",), replan=True
    )
    replay(read_journal(path), fresh)
    assert fresh.phase is RunPhase.RESTAGING and fresh.plan_index == 2
    assert fresh.drones["d2"].route == [(36.0, 4.0)] and fresh.drones["s1"].active
    assert not fresh.drones["d1"].active


def test_takeover_asks_the_team_first_then_adds_spares_one_at_a_time():
    costs = {"d2": 3.0, "d3": 5.0, "s1": 9.0, "s2": 4.0}
    enough = Takeover(
        team=("d2", "d3"), spares=("s1",), needed=2, costs=costs, trouble=TROUBLE, contaminated=frozenset({"cp0"})
    )
    log = enough.poll(10.0)
    assert enough.result.helper == "d3" and enough.result.joined == () and enough.result.team == ("d2", "d3")
    assert [(type(e.message).__name__, e.sender, e.receiver) for e in log] == [
        ("RoleQuery", "d2", "d3"),
        ("RoleReply", "d3", "d2"),
        ("AssistanceRequest", "d2", "d3"),
        ("Offer", "d3", "d2"),
        ("Accept", "d2", "d3"),
    ]
    assert log[2].message.state.contaminated == frozenset({"cp0"}) and all(e.time_s == 10.0 for e in log)
    two_more = Takeover(
        team=("d2",), spares=("s1", "s2"), needed=3, costs=costs, trouble=TROUBLE, contaminated=frozenset()
    )
    log = two_more.poll(10.0)
    assert two_more.result.joined == ("s1", "s2") and two_more.result.helper == "s2"  # the cheaper offer
    assert [e.sender for e in log if type(e.message).__name__ == "Refusal"] == ["s1"]  # 2 were not enough
    assert [(type(e.message).__name__, e.receiver) for e in log[-2:]] == [("Reject", "s1"), ("Accept", "s2")]
    none = Takeover(team=("d2",), spares=(), needed=2, costs=costs, trouble=TROUBLE, contaminated=frozenset())
    none.poll(10.0)
    assert none.result.failure and none.result.team == ()
    no_plan = Takeover(
        team=("d2", "d3"), spares=(), needed=None, costs=costs, trouble=TROUBLE, contaminated=frozenset()
    )
    log = no_plan.poll(10.0)
    assert no_plan.result.failure and {type(e.message).__name__ for e in log} >= {"Refusal"}


def test_transit_routes_stay_flyable_and_slots_go_to_the_nearest_vehicles():
    replan = plan_floor(ring_plan().environment, max_drones=3, altitude_m=ALT, speed_m_s=5.0)
    assert not isinstance(replan, str) and replan.drones_needed == 2
    for start, goal in [((36.0, 36.0), (4.0, 4.0)), ((6.0, 0.0), (36.0, 20.0)), ((4.0, 4.0), (5.0, 5.0))]:
        route = transit_route(replan.flyable, start, goal)
        legs = list(zip([start, *route], [*route, goal]))
        for k, (a, b) in enumerate(legs):
            flyable = replan.flyable.covers(shapely.LineString([a, b]))
            snap = k in (0, len(legs) - 1) and math.dist(a, b) < 0.5  # onto the flyable region at an end
            assert flyable or snap, (start, goal, route, k)
    around = transit_route(replan.flyable, (36.0, 36.0), (4.0, 4.0))
    length = sum(math.dist(a, b) for a, b in zip([(36, 36), *around], [*around, (4, 4)]))
    assert length > math.dist((36, 36), (4, 4)) + 10.0  # round the block, not through it
    slots = {d.id: (d.waypoints[0].x, d.waypoints[0].y) for d in replan.plan.drones}
    positions = {"a": slots["d2"], "b": slots["d1"], "c": (20.0, 4.0)}
    plan, routes = assign(replan, ["a", "b", "c"], transit_costs(replan, positions))
    assert {d.id: (d.waypoints[0].x, d.waypoints[0].y) for d in plan.drones} == {"a": slots["d2"], "b": slots["d1"]}
    assert set(routes) == {"a", "b"}
    waits = {w.drone for d in plan.drones for wp in d.waypoints for w in wp.wait_for}
    assert waits <= {"a", "b"}


def test_low_battery_drone_left_out_of_the_new_plan_lands_and_the_end_waits_for_it():
    s = Script()
    s.to_search()
    s.send(Status("d1", "AUTO", True, 15))
    assert s.coord.phase is RunPhase.REPLANNING and s.coord.replan_troubles[-1].kind is TroubleKind.LOW_BATTERY
    assert "d1" not in s.coord.replan_need().team  # in trouble: not asked to fly on
    s.answer(s.poll())
    s.send(replanned())
    assert [c.mode for c in s.poll() if isinstance(c, SetMode) and c.drone == "d1"] == ["LAND"]  # the default end
    assert s.coord.drones["d1"].phase is DronePhase.ENDING and not s.coord.drones["d1"].active


def test_a_refused_hold_is_asked_again_while_re_planning_and_nothing_else_goes_on():
    s = Script()
    s.to_search()
    s.send(LinkLost("d1"))
    loiter = s.poll()
    s.answer([])
    for c in loiter:
        s.send(CommandDone(c.drone, c.command_id, False, "DENIED"))
    assert s.poll(0.5) == []
    again = s.poll(1.0)
    assert [(type(c), c.drone, c.mode) for c in again] == [(SetMode, "d2", "HOLD")]


def test_a_spare_still_on_the_ground_when_the_team_re_plans_again_counts_as_a_spare():
    s = Script()
    s.to_search()
    s.send(LinkLost("d1"))
    s.poll()
    s.send(replanned())
    s.answer(s.poll())  # s1 was told GUIDED; it is still on the ground (arming) when d2 is lost
    s.send(LinkLost("d2"))
    need = s.coord.replan_need()
    assert need.serial == 2 and need.index == 3 and dict(need.team) == {} and set(need.spares) == {"s1"}
