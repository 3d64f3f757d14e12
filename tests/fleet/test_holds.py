"""The guard-hold release rule and its bookkeeping (`fleet.manager.holds`), without a run."""

from __future__ import annotations

from fleet.manager.events import SetCurrent
from fleet.manager.holds import GuardHolds, waits_for, waits_met
from missions.mission_map import DroneMap, Hold
from planner.plan_file import WaitFor

FIRST = Hold(1, 4, 5, (WaitFor("d1", 2),))
LAST = Hold(3, 8, 9, (WaitFor("d1", 4), WaitFor("d3", 0)))


def _holds(*, lands: bool = False) -> GuardHolds:
    return GuardHolds(DroneMap("d2", 11, (2, 3, 6, 7), (FIRST, LAST), 10, "d2.waypoints", "d2.plan", lands=lands))


def test_a_hold_is_due_only_at_its_post_once_what_it_waits_for_is_reached():
    holds = _holds()
    assert holds.at(4) == FIRST and holds.at(5) is None and holds.post(1) and not holds.post(2)
    assert not holds.due(FIRST, True, {"d1": {0, 1}})  # d1 not at its waypoint 2 yet
    assert not holds.due(FIRST, False, {"d1": {2}})  # not at its post
    assert holds.due(FIRST, True, {"d1": {2}})
    # a drone not in the run waits for nothing; one in it is waited for
    assert waits_met(LAST, {"d1": {4}}) and not waits_met(LAST, {"d1": {4}, "d3": set()})
    assert waits_for(LAST, "d3") and not waits_for(FIRST, "d3")


def test_one_release_at_a_time_a_refusal_waits_and_a_released_hold_is_gone():
    holds = _holds()
    assert holds.release("d2", FIRST) == SetCurrent("d2", 5)
    assert not holds.due(FIRST, True, {"d1": {2}})  # in flight
    holds.refused(10.0, 2.0)
    assert holds.deadline() == 12.0 and not holds.due(FIRST, True, {"d1": {2}})
    holds.tick(11.9)
    assert not holds.due(FIRST, True, {"d1": {2}})
    holds.tick(12.0)
    assert holds.deadline() is None and holds.due(FIRST, True, {"d1": {2}})
    holds.release("d2", FIRST)
    assert holds.accepted() == (1, False)
    assert holds.at(4) is None and holds.at(8) == LAST  # released: its item no longer holds


def test_a_relieved_drones_last_hold_is_its_post():
    holds = _holds(lands=True)
    holds.release("d2", FIRST)
    assert holds.accepted() == (1, False)
    holds.release("d2", LAST)
    holds.abandon()  # every vehicle holds while the team re-plans: the release no longer counts
    assert holds.releasing is None and holds.at(8) == LAST
    holds.release("d2", LAST)
    assert holds.accepted() == (3, True)
