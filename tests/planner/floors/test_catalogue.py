"""The standard floors: valid, realistic sizes, the shapes their names promise."""

import pytest
import shapely
from shapely.geometry import LineString

from planner.floors.catalogue import STANDARD_FLOORS, l_corridor, pillar_room, pinwheel, rack_hall
from planner.floors.floorplan import Floor, reflex_vertices
from planner.floors.flyable import flyable_space


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_standard_floor_is_valid_and_realistic(name):
    floor = STANDARD_FLOORS[name]()
    assert isinstance(floor, Floor) and floor.name == name
    assert floor.polygon.is_valid
    x0, y0, x1, y1 = floor.polygon.bounds
    assert 3 <= max(x1 - x0, y1 - y0) <= 60
    if name != "narrow_door":  # passages are at least 1 m wide: a 1 m drone still gets everywhere
        space = flyable_space(floor, 0.49)
        assert len(space.components) == 1 and space.closures == ()


def sees(floor, a, b):
    return floor.polygon.covers(LineString([a, b]))


def test_shapes():
    assert reflex_vertices(STANDARD_FLOORS["convex_room"]()) == ()
    assert reflex_vertices(l_corridor()) == ((1.5, 1.5),)
    assert len(pillar_room().holes) == 1 and len(reflex_vertices(pillar_room())) == 4
    hall = rack_hall()
    assert len(hall.holes) == 3
    racks = sorted(shapely.Polygon(h).bounds[1] for h in hall.holes)
    assert min(b - a for a, b in zip(racks, racks[1:])) - 1.2 >= 2.5  # aisles


def test_pinwheel_arms_bend_out_of_sight_of_the_junction():
    floor = pinwheel()
    centre = (0.0, 0.0)
    ends = [(5.25, 4.5), (-4.5, 5.25), (-5.25, -4.5)]  # the far end of each bent arm
    straight = [(5.5, 0.0), (0.0, 5.5), (-5.5, 0.0)]  # the straight part of each arm
    assert all(sees(floor, centre, p) for p in straight)
    assert not any(sees(floor, q, p) for p in ends for q in [(-0.9, -0.9), (0.9, 0.9), (0.9, -0.9), (-0.9, 0.9)])
    assert all(floor.polygon.contains(shapely.Point(p)) for p in ends)
