"""Division by guards keeps the parts its explorers clear one by one farther apart than the
verifier's raster resolves (issue 23, benchmarks/layouts.py: pillar_rooms seed 2 at M = 0)."""

import time
from pathlib import Path

import shapely

from planner.budget import Budget
from planner.composed.structures import floor_structures
from planner.cooperation.division import division_at, joined_parts
from planner.cooperation.guard_posts import unseen_parts
from planner.floors.floorplan import load_floor
from planner.plan_file import Plan
from planner.verifier import verify_plan

DATA = Path(__file__).parents[1] / "data"
# The guard posts of the 6-drone plan `fleet plan` gave (division by guards): its explorer
# cleared the 9.1 m2 west of a pillar first, and at the verifier's 0.104 m cells the parts
# beside it (0.94 and 0.31 m2, 4 and 10 cm away across the guards' seen wedges) let the
# contamination back in: 10.5 m2 left, though 0.05 and 0.08 m cells clear it.
GUARDS = ((14.9525, 0.2475), (7.3975, -0.4475), (1.0, 2.55), (17.6, 2.55), (2.0, -2.95))


def test_parts_a_thin_seen_strip_parts_are_cleared_as_one():
    floor = load_floor(DATA / "pillar-rooms-2.json")
    fs = floor_structures(floor, 0.3)
    parts = unseen_parts(fs.space.free, [fs.space.view(g) for g in GUARDS])
    joined = joined_parts(fs.space.free, parts)
    assert len(joined) == len(parts) - 2
    west = shapely.Point(7.019, 5.118)
    (merged,) = [p for p in joined if p.covers(west)]
    assert merged.area > 9.12 + 0.94 + 0.31 - 0.01
    division = division_at(fs, GUARDS, parts, 0.3, Budget(time.perf_counter, time.perf_counter() + 120.0), {})
    assert division is not None
    plan = Plan(environment=floor, drones=division.drone_plans())
    assert verify_plan(plan).cleared
