"""The seeded office families build valid floors whose rooms a drone can all reach."""

import pytest

from planner.floors.checks import RawFloor, RawRing, validate
from planner.floors.flyable import CLEARANCE_M, flyable_space
from planner.floors.offices import FAMILIES, office_floor
from planner.geometry.robust import nominal_clearance_m

SEEDS = range(20)
WITH_HOLES = {"pillar_rooms", "two_doors", "two_corridors", "corridor_loop"}


@pytest.mark.parametrize("family", FAMILIES)
def test_every_seed_gives_a_valid_floor_with_every_room_reachable(family):
    for seed in SEEDS:
        floor = office_floor(family, seed)
        raw = RawFloor(floor.name, RawRing("outer", floor.outer), tuple(RawRing("hole", h) for h in floor.holes))
        validate(raw)  # raises on any invalid ring
        assert floor.polygon.is_valid and floor.polygon.area > 100.0, floor.name
        for clearance_m in (CLEARANCE_M, nominal_clearance_m(CLEARANCE_M, 0.3)):
            assert flyable_space(floor, clearance_m).report() == (), (floor.name, clearance_m)
        if family in WITH_HOLES:
            assert floor.holes, floor.name


def test_the_same_seed_gives_the_same_floor():
    assert office_floor("suites", 4) == office_floor("suites", 4)
    assert office_floor("suites", 4) != office_floor("suites", 5)
