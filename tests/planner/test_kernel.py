"""Kernel points: a convex floor is taken as its own kernel, which is what cutting it by every
wall's half-plane gives."""

from pathlib import Path

import numpy as np
import pytest

from planner.composed.regions import decompose
from planner.floors.catalogue import STANDARD_FLOORS
from planner.floors.floorplan import checked_floor, load_floor
from planner.floors.flyable import flyable_space
from planner.floors.generated import corridor_office
from planner.search.critical_points import CriticalKind, _kernel, _point_in, kernel_point
from planner.search.space import Space

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*/*.json"))


def _spaces():
    """Floors, an office's core (its doors shut) and rooms, with and without a sensor range."""
    floors = [make() for make in STANDARD_FLOORS.values()] + [load_floor(p) for p in EXAMPLES]
    floors.append(checked_floor([(0, 0), (2, 0.5), (4, 0), (4, 4), (2, 3.5), (0, 4)], name="bowtie"))
    office = corridor_office(8)
    flyable = flyable_space(office).reachable
    regions = decompose(Space(office.polygon), flyable, 0.3)
    out = [(f.polygon, flyable_space(f).reachable) for f in floors]
    out += [(regions.core, flyable)] + [(r.polygon, flyable) for r in regions.rooms[:2]]
    return [(Space(poly, rng), fly) for poly, fly in out for rng in (None, 4.0)]


@pytest.mark.parametrize(("space", "flyable"), _spaces())
def test_a_kernel_point_is_the_one_every_half_plane_gives(space, flyable):
    point = kernel_point(space, flyable)
    if space.free.interiors:
        assert point is None
        return
    kernel = _kernel(space.free, np.asarray(space.free.exterior.coords))
    if not len(space.reflex):  # convex: every half-plane holds the floor
        assert kernel is not None and kernel.normalize().equals_exact(space.free.normalize(), 1e-9)
    reference = None if kernel is None else _point_in(kernel, space, flyable)
    assert (point is None) == (reference is None)
    if point is not None:
        assert point.kind is CriticalKind.KERNEL
        assert np.allclose(point.xy, reference.xy, rtol=0, atol=1e-9)


def test_convex_and_star_shaped_floors_are_among_those_checked():
    kinds = {(bool(len(s.reflex)), kernel_point(s, f) is not None) for s, f in _spaces()}
    assert {(False, True), (True, True), (True, False)} <= kinds
