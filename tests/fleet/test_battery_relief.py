"""A guard whose battery runs low is relieved live by a spare, make-before-break, with no
re-plan (`fleet.manager.relief`); with no spare, or a spare that cannot be there in time, the
team re-plans as before. The coordinator alone here (scripted telemetry, a fake clock); over
loopback TCP against mock ArduCopters in `test_battery_relief_live.py`."""

from __future__ import annotations

import math

import pytest
from fleet_helpers import ORIGIN, mission_map, ring_plan, waypoints

from fleet.manager.coordinator import RunCoordinator
from fleet.manager.events import (
    AutopilotText,
    CommandDone,
    GoTo,
    ItemReached,
    MissionCurrent,
    NoteKind,
    Position,
    SetMode,
    Status,
    Trouble,
    TroubleKind,
)
from fleet.manager.relief import parse_started
from fleet.manager.run_state import DronePhase, RunConfig, RunPhase
from planner.endurance import StandOffs
from planner.floors.floorplan import floor_from_rings
from planner.floors.flyable import flyable_space
from planner.plan_file import DronePlan, Plan, Waypoint

ALT = 3.0
PAD = (20.0, 4.0)  # the spare, on the ground


def _guard_plan() -> Plan:
    """The 40 m ring corridor: d1 sweeps the bottom and right legs while d2 guards the left
    leg from (4, 20), its one waypoint, to the end."""
    floor = floor_from_rings([(0, 0), (40, 0), (40, 40), (0, 40)], [[(8, 8), (32, 8), (32, 32), (8, 32)]])
    d1 = DronePlan("d1", (Waypoint(4, 4), Waypoint(36, 4), Waypoint(36, 36)))
    d2 = DronePlan("d2", (Waypoint(4, 20),))
    return Plan(floor, (d1, d2), origin=ORIGIN, speed_m_s=5.0, altitude_m=ALT)


class Run:
    """The coordinator of `_guard_plan` (spare s1 at PAD unless `spare` is False), its fake
    clock, the vehicles' clock, and what it sent and noted."""

    def __init__(self, plan: Plan | None = None, *, spare: bool = True):
        self.plan = plan or _guard_plan()
        stand_offs = StandOffs(self.plan, flyable_space(self.plan.environment, 0.3).reachable, 1.1)
        self.coord = RunCoordinator(
            mission_map(self.plan),
            waypoints(self.plan),
            RunConfig(altitude_m=ALT, low_battery_pct=20),
            spares=["s1"] if spare else [],
            replan=True,
            relief_route=stand_offs.relief,
        )
        self.now, self.vehicle_s = 1000.0, 0.0
        self.sent: list = []
        self.notes: list = []
        if spare:
            self.at("s1", *PAD, 0.0)

    def poll(self, dt: float = 0.1) -> list:
        self.now += dt
        out = self.coord.poll(self.now)
        self.sent += out
        self.notes += self.coord.notes()
        return out

    def send(self, event) -> None:
        self.coord.handle(event, self.now)
        self.notes += self.coord.notes()

    def answer(self, cmds) -> None:
        for c in cmds:
            if not isinstance(c, GoTo):
                self.send(CommandDone(c.drone, c.command_id, True, ""))

    def at(self, drone: str, x: float, y: float, alt: float = ALT) -> None:
        self.send(Position(drone, x, y, alt, time_s=self.vehicle_s))

    def to_search(self) -> None:
        self.answer(self.poll())  # GUIDED
        self.answer(self.poll())  # arm
        self.answer(self.poll())  # take-off
        for d in self.plan.drones:
            self.at(d.id, d.waypoints[0].x, d.waypoints[0].y)  # climbed at waypoint 0: ready
        self.answer(self.poll())  # search started: SetCurrent(first item)
        self.answer(self.poll())  # AUTO
        assert self.coord.phase is RunPhase.SEARCHING

    def battery(self, drone: str, pct: int, after_s: float) -> None:
        """`drone` at its waypoint 0 reports `pct` %, `after_s` later on the vehicles' clock."""
        self.vehicle_s += after_s
        w = self.plan.drone(drone).waypoints[0]
        self.at(drone, w.x, w.y)
        self.send(Status(drone, "AUTO", True, pct))

    def what(self, drone: str | None = None) -> list[NoteKind]:
        return [n.what for n in self.notes if not isinstance(n, Trouble) and (drone is None or n.drone == drone)]

    def detail(self, what: NoteKind, drone: str) -> str:
        return next(n.detail for n in self.notes if not isinstance(n, Trouble) and n.what is what and n.drone == drone)

    def last_goto(self, drone: str) -> tuple[float, float]:
        goto = [c for c in self.sent if isinstance(c, GoTo) and c.drone == drone][-1]
        return (goto.x_m, goto.y_m)

    def troubles(self) -> list[Trouble]:
        return [n for n in self.notes if isinstance(n, Trouble)]


def test_a_guard_low_on_battery_leaves_only_once_its_relief_stands_by_and_nobody_replans():
    r = Run()
    r.to_search()
    assert r.coord.drones["d2"].phase is DronePhase.FINISHED  # at its one waypoint, to the end
    r.battery("d2", 60, 0.0)
    r.battery("d2", 19, 120.0)  # 41 % in 2 min: about 27 s to 10 %, the relief needs about 18 s
    assert not r.troubles() and r.coord.phase is RunPhase.SEARCHING
    assert NoteKind.RELIEF_TAKING_OFF in r.what("s1")
    r.answer(r.poll())  # s1: GUIDED
    r.answer(r.poll())  # arm
    r.answer(r.poll())  # take-off
    r.at("s1", *PAD)  # climbed: off to its stand-off, round the corner of the block
    r.poll()
    corners = r.coord.reliefs.reliefs["s1"].stand_off.corners
    assert corners  # the transit graph's way round the block
    for corner in corners:
        assert r.last_goto("s1") == corner
        r.at("s1", *corner)
        r.poll()
    stand_off = r.last_goto("s1")
    assert math.dist(stand_off, (4.0, 20.0)) == pytest.approx(1.1)
    assert NoteKind.RELIEVED not in r.what("d2")  # on its way: the guard holds its post
    r.at("s1", *stand_off)
    assert NoteKind.RELIEF_STARTED in r.what("s1") and NoteKind.RELIEVED in r.what("d2")
    guard, post = parse_started(r.detail(NoteKind.RELIEF_STARTED, "s1"))
    assert guard == "d2" and post == (4.0, 20.0)
    r.answer(r.poll())  # d2: GUIDED, then to its landing point
    landing = r.last_goto("d2")
    assert math.dist(landing, post) == pytest.approx(1.1) and math.dist(landing, stand_off) >= 1.1 * math.sqrt(2) - 1e-6
    r.at("d2", *landing)
    assert [c.mode for c in r.poll() if isinstance(c, SetMode) and c.drone == "d2"] == ["LAND"]
    assert r.last_goto("s1") == stand_off  # it waits at its stand-off while d2 is airborne
    r.at("d2", *landing, 0.0)
    r.send(Status("d2", "LAND", False, 18))  # down: s1 takes the post
    r.poll()
    assert r.last_goto("s1") == post
    r.at("s1", *post)
    assert r.coord.drones["s1"].phase is DronePhase.FINISHED and r.coord.drones["s1"].active
    d1 = r.coord.mission_map.drone("d1")
    r.send(ItemReached("d1", d1.reach_seq[1]))
    r.send(ItemReached("d1", d1.reach_seq[2]))
    assert NoteKind.SEARCH_COMPLETE in r.what()
    assert {c.drone for c in r.poll() if isinstance(c, SetMode) and c.mode == "LAND"} == {"d1", "s1"}
    assert not r.troubles() and NoteKind.REPLANNING not in r.what()


def test_a_guard_without_a_spare_replans_as_before():
    r = Run(spare=False)
    r.to_search()
    r.battery("d2", 19, 1.0)
    (trouble,) = r.troubles()
    assert trouble.kind is TroubleKind.LOW_BATTERY and "no spare" in trouble.detail
    assert r.coord.phase is RunPhase.REPLANNING


def test_a_relief_that_cannot_arrive_in_time_replans():
    r = Run()
    r.to_search()
    r.battery("d2", 60, 0.0)
    r.battery("d2", 19, 10.0)  # 4 %/s: 2 s to 10 %
    (trouble,) = r.troubles()
    assert trouble.kind is TroubleKind.LOW_BATTERY and "s1 needs" in trouble.detail
    assert r.coord.phase is RunPhase.REPLANNING and NoteKind.RELIEF_TAKING_OFF not in r.what()


@pytest.mark.parametrize("text", ["Battery failsafe", "Low battery level! Return advised"])  # ArduCopter 4.8, PX4 v1.12
def test_a_battery_failsafe_text_calls_the_relief_too(text):
    r = Run()
    r.to_search()
    r.send(Status("d2", "AUTO", True, None))
    r.send(AutopilotText("d2", 2, "Battery 1 is at 11.1V"))  # a text on the battery, no failsafe
    assert NoteKind.RELIEF_TAKING_OFF not in r.what("s1")
    r.send(AutopilotText("d2", 2, text))
    assert NoteKind.RELIEF_TAKING_OFF in r.what("s1") and not r.troubles()


def test_an_explorer_low_on_battery_on_its_route_replans():
    """Only a drone holding its post is relieved live: one flying its route re-plans."""
    r = Run()
    r.to_search()
    r.send(Status("d1", "AUTO", True, 19))
    (trouble,) = r.troubles()
    assert trouble.drone == "d1" and r.coord.phase is RunPhase.REPLANNING


def test_a_guard_at_a_hold_is_relieved_and_its_relief_flies_the_rest_of_its_route():
    """ring_plan's d2 holds (4, 4) until d1 reached its waypoint 2, then flies to (20, 4): its
    relief holds the post as long, then flies on to (20, 4), counted as d2's waypoint 1."""
    r = Run(ring_plan(guard_waits_for=2))
    r.to_search()
    hold = r.coord.mission_map.drone("d2").holds[0]
    r.send(MissionCurrent("d2", hold.seq))
    r.battery("d2", 60, 0.0)
    r.battery("d2", 19, 120.0)
    assert not r.troubles() and NoteKind.RELIEF_TAKING_OFF in r.what("s1")
    for _ in range(3):  # s1: GUIDED, arm, take-off
        r.answer(r.poll())
    r.at("s1", *PAD)
    r.poll()
    for corner in r.coord.reliefs.reliefs["s1"].stand_off.corners:
        r.at("s1", *corner)
        r.poll()
    r.at("s1", *r.last_goto("s1"))  # at its stand-off: d2 leaves and lands
    r.answer(r.poll())
    landing = r.last_goto("d2")
    r.at("d2", *landing)
    r.at("d2", *landing, 0.0)
    r.send(Status("d2", "LAND", False, 18))
    r.poll()
    assert r.last_goto("s1") == (4.0, 4.0)
    r.at("s1", 4.0, 4.0)
    r.poll()
    assert r.last_goto("s1") == (4.0, 4.0)  # holding: d1 is not at its waypoint 2 yet
    d1 = r.coord.mission_map.drone("d1")
    r.send(ItemReached("d1", d1.reach_seq[1]))
    r.send(ItemReached("d1", d1.reach_seq[2]))
    assert NoteKind.SEARCH_COMPLETE not in r.what()  # d2's route is not flown yet
    r.poll()
    assert r.last_goto("s1") == (20.0, 4.0)
    r.at("s1", 20.0, 4.0)
    assert 1 in r.coord.reached("d2") and NoteKind.SEARCH_COMPLETE in r.what()
    assert not r.troubles() and NoteKind.REPLANNING not in r.what()


def test_a_spare_whose_link_came_back_relieves():
    from fleet.manager.events import LinkLost, LinkRegained

    r = Run()
    r.to_search()
    r.send(LinkLost("s1"))
    r.send(LinkRegained("s1"))
    r.battery("d2", 19, 1.0)
    assert NoteKind.RELIEF_TAKING_OFF in r.what("s1") and [t.drone for t in r.troubles()] == ["s1"]
