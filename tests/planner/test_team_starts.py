"""Team starts apart (`planner.starts`): every drone's waypoint 0 at least 2 x clearance + 0.5 m
from every other's, in the flyable space, the plan still clearing."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import pytest
from shapely.geometry import Point

from planner.errors import FloorPlanError, NoPlanError
from planner.floors import catalogue
from planner.floors.flyable import flyable_space
from planner.plan_file import Waypoint
from planner.planning import PlanOptions, make_plan
from planner.starts import min_gap, separate_starts
from planner.verifier import verify_plan

GAP = min_gap(0.3)


def starts_of(plan):
    return [(d.waypoints[0].x, d.waypoints[0].y) for d in plan.drones]


def assert_apart_and_flyable(plan, floor):
    fly = flyable_space(floor, 0.3).reachable
    for a, b in itertools.combinations(starts_of(plan), 2):
        assert math.dist(a, b) >= GAP - 1e-9
    assert all(fly.covers(Point(p)) for p in starts_of(plan))


@pytest.mark.parametrize("start", [(1.0, 1.0), (15.0, 2.0)])
def test_one_start_places_the_team_near_it_and_the_plan_still_clears(start):
    floor = catalogue.rack_hall()
    plan = make_plan(floor, PlanOptions(drones=None, start=start)).plan
    assert len(plan.drones) == 2 and start in starts_of(plan)
    assert all(math.dist(start, p) <= 3 * GAP for p in starts_of(plan))  # placed near it
    assert_apart_and_flyable(plan, floor)
    report = verify_plan(plan)
    assert report.cleared and report.separation is not None
    # flying from the launch site to where the team plan starts: guard holds until all are there
    assert any(w.wait_for for d in plan.drones for w in d.waypoints)


def test_one_start_per_drone_is_where_each_starts():
    floor = catalogue.rack_hall()
    plan = make_plan(floor, PlanOptions(drones=None, start=(1.0, 1.0), team_starts=((5.0, 1.0),))).plan
    assert starts_of(plan) == [(1.0, 1.0), (5.0, 1.0)]
    assert verify_plan(plan).cleared


def test_a_plan_already_apart_is_left_alone():
    floor = catalogue.rack_hall()
    plan = make_plan(floor, PlanOptions(drones=None)).plan
    again = separate_starts(
        plan, flyable_space(floor, 0.3).reachable, min_gap_m=GAP, judge=lambda p, full: (True, None)
    )
    assert again is plan


def test_gathering_waits_for_every_drone_at_its_old_start():
    """Drones flown from launch points to the old starts: no old start is left before every
    drone got to its own (sound by construction, no judge needed)."""
    floor = catalogue.rack_hall()
    plan = make_plan(floor, PlanOptions(drones=None)).plan  # division: starts far apart
    fly = flyable_space(floor, 0.3).reachable

    def never(p, full):
        raise AssertionError("gathering alone needs no judge")

    moved = separate_starts(plan, fly, starts=[(15.0, 2.0)], min_gap_m=GAP, judge=never)
    for old, new in zip(plan.drones, moved.drones):
        k = next(i for i, w in enumerate(new.waypoints) if (w.x, w.y) == (old.waypoints[0].x, old.waypoints[0].y))
        others = {(c.drone, c.waypoint) for c in new.waypoints[k].wait_for}
        for other_old, other_new in zip(plan.drones, moved.drones):
            if other_new.id != new.id:
                j = next(
                    i
                    for i, w in enumerate(other_new.waypoints)
                    if (w.x, w.y) == (other_old.waypoints[0].x, other_old.waypoints[0].y)
                )
                assert (other_new.id, j) in others
    assert verify_plan(moved).cleared


def test_bad_starts_are_refused_in_one_line():
    floor = catalogue.rack_hall()
    with pytest.raises(FloorPlanError, match="not flyable"):
        make_plan(floor, PlanOptions(drones=2, start=(1.0, 1.0), team_starts=((5.0, 6.0),)))  # inside a rack
    with pytest.raises(FloorPlanError, match=r"0\.50 m apart: drones need 1\.10 m"):
        make_plan(floor, PlanOptions(drones=2, start=(1.0, 1.0), team_starts=((1.5, 1.0),)))
    with pytest.raises(FloorPlanError, match="3 starts given for 2 drone"):
        make_plan(floor, PlanOptions(drones=2, start=(1.0, 1.0), team_starts=((5.0, 1.0), (9.0, 1.0))))


def test_no_clearing_start_nearby_is_a_no_plan_error():
    floor = catalogue.rack_hall()
    plan = make_plan(floor, PlanOptions(drones=None, start=(1.0, 1.0))).plan
    together = tuple(replace(d, waypoints=(Waypoint(1.0, 1.0), *d.waypoints[1:])) for d in plan.drones)
    shared = replace(plan, drones=together)  # the whole team on one point, as team sweeps plan it
    with pytest.raises(NoPlanError, match="start where a teammate does"):
        separate_starts(shared, flyable_space(floor, 0.3).reachable, min_gap_m=GAP, judge=lambda p, full: (False, None))


def test_every_timing_is_checked_only_for_the_plan_returned():
    """Launch points are screened on the nominal timing; the full check (every seeded timing, as
    costly each) only for one about to be returned, and a failed full check means trying on."""
    floor = catalogue.rack_hall()
    plan = make_plan(floor, PlanOptions(drones=None, start=(1.0, 1.0))).plan
    together = tuple(replace(d, waypoints=(Waypoint(1.0, 1.0), *d.waypoints[1:])) for d in plan.drones)
    shared = replace(plan, drones=together)
    asked: list[bool] = []
    answers = iter([(True, GAP / 2), (True, GAP), (True, GAP)])  # too close; apart; apart
    fulls = iter([False, True])  # the first apart one fails under some timing

    def judge(p, full):
        asked.append(full)
        return (next(fulls), None) if full else next(answers)

    chosen = separate_starts(shared, flyable_space(floor, 0.3).reachable, min_gap_m=GAP, judge=judge)
    assert asked == [False, False, True, False, True]
    assert chosen.drones != shared.drones
