"""Plans built in code for the missions tests (with guard holds: the planner emits none yet)."""

from __future__ import annotations

import pytest

from planner.floors.floorplan import floor_from_rings
from planner.floors.geodesy import GeoOrigin
from planner.plan_file import DronePlan, Plan, WaitFor, Waypoint

ORIGIN = GeoOrigin(47.3977419, 8.545594, 488.0)


def make_plan(origin: GeoOrigin | None = ORIGIN, **kw) -> Plan:
    """Two drones in a 20 x 12 m room with a pillar; d1 waits at its waypoint 1 for d2's 2."""
    floor = floor_from_rings([(0, 0), (20, 0), (20, 12), (0, 12)], [[(9, 5), (11, 5), (11, 7), (9, 7)]], origin=origin)
    d1 = DronePlan(
        "d1",
        (
            Waypoint(1.0, 1.0),
            Waypoint(5.0, 1.0, (WaitFor("d2", 2),)),
            Waypoint(5.0, 10.5),
            Waypoint(18.25, 10.5),
        ),
    )
    d2 = DronePlan(
        "d2",
        (
            Waypoint(19.0, 1.0),
            Waypoint(15.0, 3.0),
            Waypoint(15.0, 9.0),
            Waypoint(2.0, 9.0, (WaitFor("d1", 3), WaitFor("d1", 2))),
        ),
    )
    args = dict(environment=floor, drones=(d1, d2), origin=origin, speed_m_s=1.25, altitude_m=1.5)
    args.update(kw)
    return Plan(**args)


@pytest.fixture
def origin() -> GeoOrigin:
    return ORIGIN


@pytest.fixture(name="make_plan")
def make_plan_fixture():
    return make_plan


@pytest.fixture
def plan() -> Plan:
    return make_plan()
