"""Floors of the seeded office families (planner.floors.offices) that broke the planner in
benchmarks/layouts.py (issue 23)."""

from pathlib import Path

from planner.composed.structures import room_structures
from planner.floors.floorplan import checked_floor, load_floor
from planner.floors.offices import office_floor
from planner.geometry.robust import nominal_clearance_m
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.single_drone import plan_single_drone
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
