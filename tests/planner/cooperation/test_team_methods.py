"""Team methods are a list: a method added to it (here a toy in this module, registered by one
line) is tried in its turn, wins where it needs the fewest drones, and loses where it does not."""

import time

from planner.budget import Budget
from planner.cooperation.methods import METHODS
from planner.cooperation.synchronise import drone_ids
from planner.cooperation.team_method import Attempt, Outcome, Planned, TeamContext, TeamResult
from planner.cooperation.team_planning import plan_team
from planner.floors import catalogue
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.verifier import verify_plan

SEEDS = (0, 1, 2, 3)
# two opposite corners of the 8 m pillar room: each sees what the pillar hides from the other
CORNERS = ((0.5, 0.5), (7.5, 7.5))


class FixedPosts:
    """A toy team method: a drone held at each of the given posts (a static cover by hand)."""

    name = "fixed posts"
    per_size = False

    def __init__(self, posts: tuple[tuple[float, float], ...]):
        self.posts = posts

    def applies(self, context: TeamContext) -> bool:
        return len(self.posts) <= context.limit

    def plan(self, context: TeamContext, drones: int) -> TeamResult | None:
        context.attempts.append(Attempt(len(self.posts), self.name, Outcome.PLANNED, 0.0))
        ids = drone_ids(len(self.posts))
        return Planned(self.name, tuple(DronePlan(i, (Waypoint(*p),)) for i, p in zip(ids, self.posts)), 0.0, 0.0)


def budget() -> Budget:
    return Budget(time.perf_counter, time.perf_counter() + 60.0)


def test_a_method_registered_first_with_the_fewest_drones_is_the_plan():
    floor = catalogue.pillar_room()
    team = plan_team(floor, budget=budget(), methods=(FixedPosts(CORNERS), *METHODS))
    assert team.method == "fixed posts" and [a.method for a in team.attempts] == ["fixed posts"]
    assert [(d.waypoints[0].x, d.waypoints[0].y) for d in team.drones] == list(CORNERS)
    assert team.lower_bound == 2 and team.smaller_team.verdict.startswith("ruled out: with a hole")
    assert verify_plan(Plan(environment=floor, drones=team.drones), seeds=SEEDS).cleared
    assert plan_team(floor, budget=budget()).method == "static cover"  # unregistered, it is not tried


def test_a_method_needing_more_drones_gives_way_to_a_later_one_needing_fewer():
    floor = catalogue.pillar_room()
    three = (*CORNERS, (0.5, 7.5))
    team = plan_team(floor, budget=budget(), methods=(FixedPosts(three), *METHODS))
    assert team.attempts[0].method == "fixed posts"
    assert (team.method, len(team.drones)) == ("static cover", 2)
