"""The kernel point's cheap test: the walls' widened half-planes, cut from a box, are empty
exactly where the overlays on the floor itself find no kernel."""

from pathlib import Path

import numpy as np
import pytest
import shapely

from planner.critical_points import KERNEL_SLACK_M, _cut
from planner.floors.buildings import corridor_office
from planner.floors.catalogue import STANDARD_FLOORS
from planner.floors.floorplan import checked_floor, load_floor
from planner.shadows import Space

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*/*.json"))


def _thin_star(h: float):
    """Two wedges pointing at each other, their tips h apart: a kernel h high."""
    return checked_floor([(0, 0), (2, 1), (4, 0), (4, 4), (2, 1 + h), (0, 4)], name=f"thin-star-{h:g}")


def _floors():
    yield from (make() for make in STANDARD_FLOORS.values())
    yield from (_thin_star(h) for h in (1.0, 1e-3, 1e-5))
    yield corridor_office(8)
    yield from (load_floor(p) for p in EXAMPLES)


def _cheap_and_exact(floor):
    space = Space(floor.polygon)
    ring = np.asarray(space.free.exterior.coords)
    bounds = space.free.bounds
    box = shapely.box(*bounds).buffer(KERNEL_SLACK_M, join_style="mitre")
    return _cut(box, ring, bounds, KERNEL_SLACK_M), _cut(space.free, ring, bounds)


@pytest.mark.parametrize("floor", list(_floors()), ids=lambda f: f.name)
def test_the_widened_half_planes_are_empty_where_the_floor_has_no_kernel(floor):
    cheap, kernel = _cheap_and_exact(floor)
    assert (cheap is None) == (kernel is None)
    if kernel is not None:
        assert kernel.difference(cheap).area < 1e-12  # the widened kernel holds the kernel


def test_floors_with_and_without_a_kernel_are_among_those_checked():
    assert _cheap_and_exact(_thin_star(1e-5))[1] is not None
    assert _cheap_and_exact(corridor_office(8))[1] is None
