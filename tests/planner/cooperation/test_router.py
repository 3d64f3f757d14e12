"""The division's router (`planner.floors.routes` stages): shortest flyable paths, found even where
G_v and its near corners miss."""

from dataclasses import replace

import networkx as nx
import shapely
from shapely.geometry import LineString

from planner.composed.structures import floor_structures
from planner.cooperation import division
from planner.cooperation.division import floor_router
from planner.floors import catalogue


def test_a_path_round_the_corner_follows_the_flyable_space():
    fs = floor_structures(catalogue.l_corridor(), 0.3)
    a, b = (0.75, 7.5), (7.5, 0.75)  # the two ends of the L: no straight flight
    path = floor_router(fs).path(a, b)
    assert path[0] == a and path[-1] == b and len(path) > 2
    assert shapely.covers(fs.flyable.buffer(1e-6), LineString(path))


def test_every_corner_is_tried_when_the_graphs_have_no_path(monkeypatch):
    """On HouseExpo 00922f91 the near-corner graph left two rooms of one flyable space apart and
    the team planner gave up with "no flyable path"; the router now falls back to every corner."""
    fs = floor_structures(catalogue.l_corridor(), 0.3)
    empty = nx.Graph()
    monkeypatch.setattr(division, "cornered_graph", lambda *args, **kwargs: empty)
    router = floor_router(replace(fs, gv=nx.Graph()))
    a, b = (0.75, 7.5), (7.5, 0.75)
    path = router.path(a, b)
    assert path[0] == a and path[-1] == b and len(path) > 2
    assert shapely.covers(fs.flyable.buffer(1e-6), LineString(path))
