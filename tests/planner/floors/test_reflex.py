"""One reflex-vertex test (`reflex_mask`) for the floor, the search's free space and the router."""

import numpy as np
import pytest

from planner.floors.catalogue import STANDARD_FLOORS
from planner.floors.floorplan import reflex_mask, reflex_vertices
from planner.floors.transit import TransitGraph
from planner.search.space import Space

L_SHAPE = np.array([(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)])  # counter-clockwise


def test_a_right_turn_is_reflex_with_the_region_on_the_left():
    assert reflex_mask(L_SHAPE).tolist() == [False, False, False, True, False, False]
    # the same ring clockwise (a hole's way round): every other corner juts into the region
    assert reflex_mask(L_SHAPE[::-1]).tolist() == [True, True, False, True, True, True]


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_the_floor_and_its_free_space_have_the_same_reflex_vertices(name):
    floor = STANDARD_FLOORS[name]()
    space = Space(floor.polygon)
    assert sorted(map(tuple, space.walls.a[space.reflex].tolist())) == sorted(reflex_vertices(floor))


@pytest.mark.parametrize(("name", "corners"), [("convex_room", 0), ("l_corridor", 1), ("pillar_room", 4)])
def test_the_transit_graph_turns_at_the_reflex_corners_only(name, corners):
    """Its corners are the reflex vertices of the flyable space shrunk by a margin: the room's
    own corners are convex; the L's inner corner and the pillar's four are reflex."""
    assert len(TransitGraph(STANDARD_FLOORS[name]().polygon).corners) == corners
