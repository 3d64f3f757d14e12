"""Division by guards: sealed parts, plans that verify, extra drones that finish sooner."""

import time
from pathlib import Path

import shapely

from planner.budget import Budget
from planner.composed.structures import floor_structures
from planner.cooperation.division import divide
from planner.floors import catalogue
from planner.floors.floorplan import load_floor
from planner.geometry.visibility import visibility_polygon
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan
from planner.verifier.schedule import moving_drones

SEEDS = (0, 1, 2, 3)
WAREHOUSE = Path(__file__).resolve().parents[3] / "examples" / "generated" / "warehouse-1-07.json"


def budget(s=120.0):
    return Budget(time.perf_counter, time.perf_counter() + s)


def test_parts_are_sealed_by_walls_and_guard_views():
    """What bounds a part is wall or seen by a guard, so an evader cannot leave it unseen;
    and no part encloses a hole (the shadow behind it would never clear)."""
    floor = load_floor(WAREHOUSE)
    fs = floor_structures(floor, 0.3)
    division = divide(fs, max_drones=5, clearance_m=0.3, budget=budget())
    assert len(division.guards) >= 1 and division.parts
    views = shapely.union_all([visibility_polygon(fs.space.walls, g) for g in division.guards])
    walls = fs.space.free.boundary.buffer(1e-6)
    for part in division.parts:
        assert not part.region.interiors
        open_edges = part.region.boundary.difference(walls)
        assert open_edges.difference(views.buffer(1e-5)).length < 1e-6
        assert not part.region.intersection(views).area > 1e-3


def test_every_part_is_cleared_by_its_route():
    fs = floor_structures(load_floor(WAREHOUSE), 0.3)
    division = divide(fs, max_drones=5, clearance_m=0.3, budget=budget())
    for part in division.parts:
        seen = shapely.union_all([visibility_polygon(fs.space.walls, p) for p in part.route])
        assert part.region.difference(seen).area < 1e-3  # every point of it is seen on the way
        assert all(fs.flyable.covers(shapely.Point(p)) for p in part.route)
    route = division.explorers[0]
    assert all(fs.flyable.covers(shapely.LineString([a, b])) for a, b in zip(route, route[1:]))


def test_rack_hall_and_pillar_room_divided_by_one_guard_verify():
    for make_floor in (catalogue.rack_hall, catalogue.pinwheel):
        outcome = make_plan(make_floor(), PlanOptions(drones=None))
        assert outcome.plan.stats["method"] == "division by guards"
        assert len(outcome.plan.drones) == 2 == len(outcome.route.result.division.guards) + 1
        assert verify_plan(outcome.plan, seeds=SEEDS).cleared


def test_extra_drones_explore_parts_at_the_same_time_and_finish_sooner():
    floor = load_floor(WAREHOUSE)
    fewest = make_plan(floor, PlanOptions(drones=None))
    more = make_plan(floor, PlanOptions(drones=3))
    assert len(fewest.plan.drones) == 2 and len(more.plan.drones) == 3
    assert len(more.route.result.division.explorers) == 2
    assert more.plan.stats["smaller_team"].startswith("found: 2 by division by guards")  # 3 by choice
    assert more.plan.stats["makespan_s"] < 0.8 * fewest.plan.stats["makespan_s"]
    helps = [e["content"]["help"] for e in more.deliberation if e.get("type") == "AssistanceRequest"]
    assert "I" in helps and "II" in helps  # the second explorer by Type I help, the guard by Type II
    report = verify_plan(more.plan, seeds=SEEDS)  # explorers fly at once: every seeded timing clears
    assert report.cleared and len(report.timings) == (1 + len(SEEDS) if moving_drones(more.plan) > 1 else 1)


def test_guard_posts_are_assigned_by_the_protocol():
    outcome = make_plan(load_floor(WAREHOUSE), PlanOptions(drones=None))
    requests = [e for e in outcome.deliberation if e.get("type") == "AssistanceRequest"]
    accepts = [e for e in outcome.deliberation if e.get("type") == "Accept"]
    posts = outcome.route.result.division.guards
    assert len(requests) >= len(posts) and len(accepts) == len(posts)
    assert {tuple(r["content"]["watch"][0]) for r in requests} == {(round(x, 4), round(y, 4)) for x, y in posts}
    guards = [d for d in outcome.plan.drones if len(d.waypoints) == 1]
    assert {e["to"] for e in accepts} == {d.id for d in guards}
