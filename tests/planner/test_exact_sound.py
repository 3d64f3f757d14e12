"""The exact search is sound: every plan it returns verifies."""

from pathlib import Path

from planner.floors.floorplan import load_floor
from planner.plan_file import DronePlan, Plan, Waypoint
from planner.single_drone import plan_exact
from planner.verifier import verify_plan

DATA = Path(__file__).parent / "data"


def _verified(floor) -> bool:
    route = plan_exact(floor)
    plan = Plan(environment=floor, drones=(DronePlan("d1", tuple(Waypoint(x, y) for x, y in route.waypoints)),))
    return verify_plan(plan).cleared


def test_open_c_shape_plan_verifies():
    # Its old plan kept a clear pocket apart from a vanishing contaminated sliver by a seen
    # wedge that narrowed to nothing: 990 of 1,055 m2 contaminated at the verifier's cells.
    assert _verified(load_floor(DATA / "open-c-shape.json"))
