"""Teams at a limited sensor range: the static cover, the division by guards and the sweep
honour it, stay within the static cover at the same range, and verify at that range under
the nominal and seeded random timings."""

import math
import time

import shapely

from planner.budget import Budget
from planner.composed.structures import floor_structures
from planner.cooperation.division import divide
from planner.cooperation.methods.sweeps import widest_view
from planner.cooperation.static_cover import static_cover
from planner.cooperation.sweep import sweep
from planner.cooperation.synchronise import synchronised_drones
from planner.cooperation.team_search import TeamGraph
from planner.floors import catalogue
from planner.plan_file import Plan
from planner.verifier import verify_plan
from planner.verifier.schedule import moving_drones

SEEDS = (0, 1, 2, 3)


def test_the_static_cover_at_a_range_sees_everything_within_range():
    floor = catalogue.pillar_room()
    unlimited = len(static_cover(floor_structures(floor, 0.3)))
    fs = floor_structures(floor, 0.3, sensor_range_m=2.5)
    cover = static_cover(fs)
    seen = shapely.union_all([fs.space.view(p) for p in cover])
    assert fs.space.free.difference(seen).area < 1e-3
    assert all(fs.space.view(p).area <= math.pi * 2.5**2 for p in cover)
    assert len(cover) > unlimited


def test_a_division_at_a_range_holds_clipped_views_and_verifies():
    """(Called directly: `plan_team` takes the line sweep here, which also reaches 2.)"""
    floor = catalogue.pillar_room(6.0, 1.0)
    fs = floor_structures(floor, 0.3, sensor_range_m=2.5)
    cover = static_cover(fs)
    division = divide(fs, max_drones=len(cover) - 1, clearance_m=0.3, budget=Budget(time.perf_counter, math.inf))
    assert division.drones == 2 < len(cover)  # a hole: 2 at any range
    held = [fs.space.view(g) for g in division.guards]
    assert held and all(v.area <= math.pi * 2.5**2 for v in held)
    # the parts are bounded by the guard's range: none of them meets the held views
    assert all(p.region.intersection(v).area < 1e-6 for p in division.parts for v in held)
    plan = Plan(environment=floor, drones=division.drone_plans(), sensor_range_m=2.5)
    assert verify_plan(plan, seeds=SEEDS).cleared


def test_a_sweep_at_a_range_verifies_under_random_timings():
    """A 6 m square room at 2 m: one drone never clears it (the unseen floor round its range is
    one piece); two do, one holding while the other sweeps, in turn."""
    floor = catalogue.convex_room(6.0, 6.0)
    fs = floor_structures(floor, 0.3, sensor_range_m=2.0)
    swept = sweep(TeamGraph(fs, strategy="sampled"), 2, widest_view(fs))
    plan = Plan(environment=floor, drones=synchronised_drones(fs, swept.starts, swept.moves), sensor_range_m=2.0)
    assert moving_drones(plan) == 2 and len(plan.drones) < len(static_cover(fs))
    report = verify_plan(plan, seeds=SEEDS)
    assert report.cleared and len(report.timings) == 1 + len(SEEDS)
