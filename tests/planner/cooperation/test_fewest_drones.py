"""Fewest drones: floors with a known witness plan, guard posts off G_v, and what a plan says
about smaller teams."""

import time
from pathlib import Path

import pytest
import shapely

from planner.budget import Budget
from planner.composed.structures import floor_structures, room_structures
from planner.cooperation.fewest_guards import fewer_guards
from planner.cooperation.guard_posts import PostViews, boundary_posts
from planner.cooperation.team_method import Outcome
from planner.cooperation.team_planning import plan_team
from planner.floors import catalogue
from planner.floors.floorplan import load_floor
from planner.floors.generated import corridor_office
from planner.plan_file import Plan, read_plan
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan

SEEDS = (0, 1, 2, 3)
WITNESSES = Path(__file__).resolve().parent / "data" / "witnesses"
FLOORS = sorted(p for p in WITNESSES.glob("*.json") if not p.name.endswith(".plan.json"))


def budget(s=60.0):
    return Budget(time.perf_counter, time.perf_counter() + s)


@pytest.mark.parametrize("path", FLOORS, ids=lambda p: p.stem)
def test_the_witness_clears_its_floor(path):
    """The witness is true: its plan clears the floor under every seeded timing."""
    witness = read_plan(path.with_suffix(".plan.json"))
    assert verify_plan(witness, seeds=SEEDS).cleared


@pytest.mark.parametrize("path", FLOORS, ids=lambda p: p.stem)
def test_the_planner_needs_no_more_drones_than_the_witness(path):
    witness = read_plan(path.with_suffix(".plan.json"))
    outcome = make_plan(load_floor(path), PlanOptions(drones=None))
    stats = outcome.plan.stats
    assert stats["drones"] <= len(witness.drones)
    assert stats["drones"] == stats["drones_lower_bound"] and stats["drones_above_lower_bound"] == 0
    assert stats["smaller_team"].startswith("ruled out: with a hole")
    assert verify_plan(outcome.plan, seeds=SEEDS).cleared


def test_a_guard_post_off_the_critical_points_saves_a_drone():
    """On staggered racks no critical point sees over every rack top, so one guard there
    leaves a hole enclosed; a post on the top wall sees them all (the witness's d2). Asked
    for 2 drones, the planner plans 2, its guard off G_v."""
    floor = load_floor(WITNESSES / "staggered-racks.json")
    fs = floor_structures(floor, 0.3)
    posts = PostViews.of(fs)
    assert all(posts.single(i).enclosed > 0 for i in posts.at_nodes)
    assert any(posts.single(i).enclosed == 0 for i in posts.off_nodes)
    outcome = make_plan(floor, PlanOptions(drones=2))
    division = outcome.route.result.division
    assert len(outcome.plan.drones) == 2 and division is not None and len(division.guards) == 1
    assert min(shapely.Point(division.guards[0]).distance(shapely.Point(p.xy)) for p in fs.cps) > 0.5
    assert verify_plan(outcome.plan, seeds=SEEDS).cleared


def test_boundary_posts_are_flyable_and_spread_along_the_flyable_edge():
    fs = floor_structures(catalogue.rack_hall(), 0.3)
    posts = boundary_posts(fs, spacing_m=1.0)
    assert all(fs.flyable.contains(shapely.Point(p)) for p in posts)
    edge = fs.flyable.boundary
    assert max(edge.distance(shapely.Point(p)) for p in posts) < 0.02
    assert len(posts) >= int(edge.length / 1.0) - len(fs.floor.holes) - 1


def test_posts_just_off_a_door_line_have_the_views_cast_on_every_wall():
    """Where the flyable edge runs through a door, boundary posts lie 0.31 m from every wall but
    a few cm off the line of the corridor's wall (the door's line). On a floor of rooms the views
    are culled at the doors, and those views were cast against too few walls: their rays left
    the floor, and `fewer_guards` stopped with "viewpoint ... is not inside the free space"."""
    floor = corridor_office(16, door_m=1.5)
    fs = room_structures(floor, 0.3)
    assert fs is not None and fs.view_cache is not None
    posts = PostViews.of(fs)
    near = [i for i in posts.off_nodes if min(abs(posts.posts[i][1]), abs(posts.posts[i][1] - 2.0)) < 0.05]
    assert len(near) >= 3
    for i in near:
        p = posts.posts[i]
        assert floor.polygon.exterior.distance(shapely.Point(p)) > 0.3
        assert posts.view(i).symmetric_difference(fs.space.view(p)).area < 1e-9, p


def test_sets_of_two_guards_grow_from_a_beam_of_single_posts():
    """Asked for two guards only, the search extends its beam of single posts to pairs; the
    division it finds verifies."""
    floor = load_floor(WITNESSES / "staggered-racks.json")
    fs = floor_structures(floor, 0.3)
    found = fewer_guards(fs, guards=range(2, 3), clearance_m=0.3, budget=budget())
    assert found.division is not None and len(found.division.guards) == 2 and found.sizes == (2,)
    plan = Plan(environment=floor, drones=found.division.drone_plans())
    assert verify_plan(plan, seeds=SEEDS).cleared


def test_a_plan_above_the_lower_bound_says_a_smaller_team_was_not_found_only():
    """The pinwheel has no hole (lower bound 1) and one drone finds no plan: the plan uses 2
    and says that a smaller team was not found, not that it was ruled out."""
    team = plan_team(catalogue.pinwheel(), budget=budget())
    assert len(team.drones) == 2 == team.lower_bound + 1
    smaller = team.smaller_team
    assert smaller.verdict == "not found (not ruled out: only 1 is proved, a search needs a drone)"
    assert smaller.tried == ("1 by single drone: no plan found",)
    assert [a.outcome for a in team.attempts] == [Outcome.NO_PLAN, Outcome.PLANNED]
    # the plan's stats keep it as one readable line, as plan files always had it
    assert str(smaller) == f"{smaller.verdict}; tried 1 by single drone: no plan found"
