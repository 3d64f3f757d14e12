"""The one router: stages tried cheapest first, straight flights before any, paths cached on request."""

import pytest
import shapely
from shapely.geometry import LineString

from planner.errors import NoPlanError
from planner.floors import catalogue
from planner.floors.flyable import flyable_space
from planner.floors.routes import PointsStage, Router, TransitStage

A, B = (0.75, 7.5), (7.5, 0.75)  # the two ends of the L corridor: no straight flight


class Never:
    def __init__(self):
        self.asked = 0

    def path(self, router, a, b):
        self.asked += 1
        return None


def test_stages_are_tried_in_turn_until_one_finds_a_path():
    fly = flyable_space(catalogue.l_corridor(), 0.3).reachable
    never = Never()
    router = Router(fly, [never, TransitStage(fly)], cache=True)
    path = router.path(A, B)
    assert path[0] == A and path[-1] == B and len(path) > 2
    assert shapely.covers(fly.buffer(1e-6), LineString(path))
    assert router.path(A, B) is path and never.asked == 1  # found once
    assert router.path(A, (0.75, 5.0)) == [A, (0.75, 5.0)] and never.asked == 1  # a straight flight
    with pytest.raises(NoPlanError, match="no flyable path from 0.75,7.50 to 7.50,0.75"):
        Router(fly, [never]).path(A, B)


def test_the_lazy_point_search_finds_the_same_way_round_as_the_corners():
    fly = flyable_space(catalogue.l_corridor(), 0.3).reachable
    corner = (0.8, 0.8)  # in sight of both ends
    lazy = Router(fly, [PointsStage([corner], near=1)]).path(A, B)
    assert lazy == [A, corner, B]
