"""Visibility polygons of many viewpoints on one large floor, computed once each."""

from __future__ import annotations

from planner.shadows import Space
from planner.visibility import visibility_polygon

Point = tuple[float, float]


class ViewCache:
    """`view(p)`: the region of the free space seen from p, cached by point."""

    def __init__(self, space: Space):
        self.space = space
        self._views: dict[Point, object] = {}

    def view(self, p: Point):
        if p not in self._views:
            self._views[p] = visibility_polygon(self.space.walls, p)
        return self._views[p]
