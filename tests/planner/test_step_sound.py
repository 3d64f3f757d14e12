"""`planner.search.moves.step_sound`: a step of one drone is sound unless a hole can hide, in mid-step, a
point that both ends see."""

import shapely

from planner.floors.floorplan import floor_from_rings
from planner.search.moves import step_sound
from planner.search.shadows import shadow_at
from planner.search.space import Space


def room_with_pillar(x0, y0, x1, y1, size=10.0):
    return Space(
        floor_from_rings(
            [(0, 0), (size, 0), (size, size), (0, size)], [[(x0, y0), (x1, y0), (x1, y1), (x0, y1)]]
        ).polygon
    )


def sound(space, a, b):
    return step_sound(space, shadow_at(space, [a]), shadow_at(space, [b]))


def test_a_pillar_that_fits_beside_a_long_step_hides_a_point_both_ends_see():
    space = room_with_pillar(4.5, 6.0, 5.5, 7.0)
    a, b = (2.0, 3.0), (8.0, 3.0)
    p = shapely.Point(5.0, 9.5)  # seen from both ends, hidden by the pillar from (5, 3)
    assert not any(c.contains(p) for c in shadow_at(space, [a]).components + shadow_at(space, [b]).components)
    assert not sound(space, a, b)


def test_a_step_shorter_than_the_pillar_is_sound():
    space = room_with_pillar(4.5, 6.0, 5.5, 7.0)
    assert sound(space, (4.9, 3.0), (5.1, 3.0))


def test_a_long_step_is_sound_when_nothing_lies_beyond_the_pillar():
    """The pillar fits beside the step, but what it could hide in mid-step is outside the room."""
    space = room_with_pillar(4.5, 8.8, 5.5, 9.6)
    assert sound(space, (2.0, 3.0), (8.0, 3.0))


def test_a_step_whose_line_crosses_the_pillar_cannot_be_hidden_by_it():
    space = room_with_pillar(4.5, 6.0, 5.5, 7.0)
    assert sound(space, (5.0, 1.0), (5.0, 4.0))


def test_without_holes_every_step_is_sound():
    space = Space(floor_from_rings([(0, 0), (10, 0), (10, 10), (0, 10)]).polygon)
    assert sound(space, (1.0, 1.0), (9.0, 9.0))
