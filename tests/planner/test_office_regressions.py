"""Floors of the seeded office families (planner.floors.offices) that broke the planner in
benchmarks/layouts.py (issue 23)."""

import math
from pathlib import Path

import shapely

from planner.budget import Budget
from planner.composed.structures import room_structures
from planner.cooperation.division import divide
from planner.cooperation.methods import one_drone
from planner.cooperation.static_cover import static_cover
from planner.cooperation.team_planning import plan_team
from planner.errors import PlanningTimeout
from planner.floors.floorplan import checked_floor, load_floor
from planner.floors.offices import office_floor
from planner.geometry.robust import nominal_clearance_m
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.single_drone import MIN_ROOMS, plan_single_drone
from planner.starts import min_gap
from planner.verifier import verify_plan

DATA = Path(__file__).parent / "data"


def test_core_points_keep_the_clearance_from_the_shut_doors():
    # dogleg_stubs seed 1 at M = 0.3: a core viewpoint 0.11 m from a shut door's line raised
    # PositionErrorError ("its 0.3 m error disk leaves the free space") before any planning.
    f = office_floor("dogleg_stubs", 1)
    floor = checked_floor(f.outer, f.holes, name=f.name, simplify_m=0.03)
    clearance_m = nominal_clearance_m(0.3, 0.3)
    fs = room_structures(floor, clearance_m, position_error_m=0.3)
    assert fs is not None and len(fs.cps) > 10


def test_a_part_whose_critical_points_failed_in_geos_is_planned():
    # A part of two_corridors seed 5 that division by guards gave the one-drone search:
    # taking views away left a collection with a sliver, and GEOS failed ("found two shells in
    # EdgeRing list", then "Overlay input is mixed-dimension"): `fleet plan` refused the floor.
    floor = load_floor(DATA / "two-corridors-5-part.json", simplify_m=0.0)
    route = plan_single_drone(floor, clearance_m=0.3)
    plan = Plan(environment=floor, drones=(DronePlan("d1", tuple(Waypoint(x, y) for x, y in route.waypoints)),))
    assert verify_plan(plan, seeds=()).cleared


def _office(family: str, seed: int):
    f = office_floor(family, seed)
    return checked_floor(f.outer, f.holes, name=f.name, simplify_m=0.03)


def test_a_nook_office_is_held_by_one_corridor_guard_while_one_explorer_clears_the_rooms():
    # nook_rooms seed 0: the guard's view through a door cut a room so that the part left, as a
    # floor of its own, had no plan (its drone kept off the view's edge and could not see into
    # the wedge by the door); division by guards added guards up to 13 and gave up.
    floor = _office("nook_rooms", 0)
    fs = room_structures(floor, 0.3, min_rooms=MIN_ROOMS)
    division = divide(fs, max_drones=13, clearance_m=0.3, budget=Budget(lambda: 0.0, 1.0), min_guards=1)
    assert (division.drones, len(division.guards)) == (2, 1)
    plan = Plan(environment=floor, drones=division.drone_plans())
    assert verify_plan(plan, seeds=()).cleared


def test_on_an_office_of_rooms_the_division_comes_before_a_one_drone_search_that_takes_all_its_time(monkeypatch):
    # closet_rooms seed 0: the one-drone search took its 75 % of the time limit and found
    # nothing; the division then had what was left, and the static cover (17 posts, door points
    # 0.7 m apart) was refused by the team-start rule: no plan in 60 s.
    floor = _office("closet_rooms", 0)
    now = [0.0]

    def hopeless(floor, *, budget, **kw):
        now[0] = budget.deadline_s
        raise PlanningTimeout("planning time limit reached")

    monkeypatch.setattr(one_drone, "plan_single_drone", hopeless)
    team = plan_team(floor, budget=Budget(lambda: now[0], 60.0, 60.0), min_gap_m=min_gap(0.3))
    assert [a.method for a in team.attempts][:2] == ["division by guards", "single drone"]
    assert (team.method, len(team.drones)) == ("division by guards", 2)
    assert verify_plan(Plan(environment=floor, drones=team.drones), seeds=()).cleared


def test_the_static_cover_of_an_office_of_rooms_sees_it_all_from_posts_the_start_gap_apart():
    # nook_rooms seed 0: the cover's door points, 0.7 m apart, were refused by the team-start
    # rule (1.1 m), and no door point sees into the nooks
    floor = _office("nook_rooms", 0)
    fs = room_structures(floor, 0.3, min_rooms=MIN_ROOMS)
    cover = static_cover(fs, min_gap_m=min_gap(0.3))
    assert min(math.dist(p, q) for i, p in enumerate(cover) for q in cover[:i]) >= min_gap(0.3)
    assert fs.space.free.difference(shapely.union_all([fs.view_at(p) for p in cover])).area < 1e-3
