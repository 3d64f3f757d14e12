"""The eroded flyable space and the doors and narrow spaces the clearance closes."""

import pytest
import shapely
from shapely import box

from planner.errors import FloorPlanError, NoPlanError
from planner.floors.catalogue import STANDARD_FLOORS, narrow_door
from planner.floors.floorplan import checked_floor
from planner.floors.flyable import MIN_REPORT_M2, flyable_space, without_closed_parts
from planner.floors.generated import corridor_office
from planner.planning import PlanOptions, make_plan
from planner.verifier import verify_plan


@pytest.mark.parametrize("wall_m", [0.1, 0.2, 0.5])
@pytest.mark.parametrize("door_m", [0.3, 0.5, 0.58])
def test_narrow_door_closes(door_m, wall_m):
    floor = narrow_door(door_m=door_m, wall_m=wall_m)
    space = flyable_space(floor, 0.3)
    assert len(space.components) == 2
    (closure,) = space.closures
    (door,) = closure.passages
    assert door.location[0] == pytest.approx(4 + wall_m / 2, abs=0.05)
    assert door.location[1] == pytest.approx(2.0, abs=0.05)
    assert door.width_m == pytest.approx(door_m, abs=0.03)
    assert closure.components == (1,)
    assert 15.5 < closure.unreachable_m2 < 16.5  # the other 4 m x 4 m room
    assert space.components[1].contains(shapely.Point(closure.cut_off_at))
    text = closure.describe()
    assert text.startswith(f"door near ({4 + wall_m / 2:.2f}, 2.00)") and "narrower than 0.60 m" in text


def test_door_wider_than_drone_stays_open():
    space = flyable_space(narrow_door(door_m=0.7), 0.3)
    assert len(space.components) == 1 and space.closures == ()
    closed = flyable_space(narrow_door(door_m=0.7), 0.4)
    assert len(closed.components) == 2 and "narrower than 0.80 m" in closed.report()[0]


def test_start_chooses_component():
    floor = narrow_door()
    right = flyable_space(floor, 0.3, start=(6.2, 2.0))
    assert right.reachable.covers(shapely.Point(6.2, 2.0))
    assert right.component_at((6.2, 2.0)) == right.main
    assert right.component_at((1.0, 2.0)) == 1 - right.main
    assert right.component_at((4.1, 2.0)) is None  # in the door: too close to its jambs
    assert right.closures[0].components == (1 - right.main,)
    assert right.closures[0].cut_off_at[0] < 4  # the left room is the one cut off
    with pytest.raises(FloorPlanError, match="start .* is not flyable"):
        flyable_space(floor, 0.3, start=(0.1, 0.1))


def test_narrow_closet_reported_as_no_drone_fits():
    room = shapely.union_all([box(0, 0, 4, 4), box(3.9, 1, 6, 1.4)])
    space = flyable_space(checked_floor(room.exterior.coords[:-1], name="closet"), 0.3)
    (closure,) = space.closures
    assert closure.components == ()
    assert "no drone fits" in closure.describe()
    assert closure.passages[0].width_m == pytest.approx(0.4, abs=0.02)
    assert 0.7 < closure.unreachable_m2 < 0.9


def _closet():
    room = shapely.union_all([box(0, 0, 4, 4), box(3.9, 1, 6, 1.4), box(1, 3.9, 1.3, 4.05)])
    return checked_floor(room.exterior.coords[:-1], name="closet")


def _office():
    return corridor_office(24)


@pytest.mark.parametrize("clearance_m", [0.2, 0.3, 0.45])
@pytest.mark.parametrize("make", [*STANDARD_FLOORS.values(), _closet, _office])
def test_small_pieces_are_dropped_as_their_overlay_would_drop_them(make, clearance_m):
    """Pieces too small to report are dropped before the reach is subtracted from them: the
    closures are those of the overlay on every piece, less those losing under MIN_REPORT_M2."""
    floor = make()
    every = flyable_space(floor, clearance_m, min_report_m2=0.0).closures
    kept = tuple(c for c in every if c.components or c.unreachable_m2 >= MIN_REPORT_M2)
    assert flyable_space(floor, clearance_m).closures == kept
    assert len(every) >= len(kept)


def test_nothing_flyable():
    corridor = checked_floor([(0, 0), (10, 0), (10, 0.5), (0, 0.5)], name="slot")
    with pytest.raises(FloorPlanError, match="slot: no flyable space"):
        flyable_space(corridor, 0.3)


@pytest.mark.parametrize("name", sorted(STANDARD_FLOORS))
def test_flyable_invariants(name):
    floor = STANDARD_FLOORS[name]()
    space = flyable_space(floor, 0.3)
    free = floor.polygon
    assert space.free.equals(free)
    for comp in space.components:
        assert free.contains(comp)
        # every point of the flyable space keeps the clearance (up to buffer discretisation)
        assert comp.distance(free.boundary) >= 0.3 - 1e-3
    assert [c.area for c in space.components] == sorted((c.area for c in space.components), reverse=True)
    assert space.geometry.area == pytest.approx(sum(c.area for c in space.components))
    if name != "narrow_door":
        assert len(space.components) == 1 and space.closures == ()


@pytest.mark.parametrize("door_m", [0.3, 0.5])
def test_parts_behind_closed_doors_left_out_and_the_rest_planned(door_m):
    """--leave-out-closed: the room behind a door no drone passes is left out, cut where the
    searched room's drones reach; the rest is planned and verified, the left-out part named."""
    floor = narrow_door(door_m=door_m)
    with pytest.raises(NoPlanError):  # the room behind the door is seen from nowhere flyable
        make_plan(floor, PlanOptions(drones=None, time_limit_s=60))
    rest, (closure,) = without_closed_parts(floor, 0.3)
    lost = floor.polygon.area - rest.polygon.area
    assert lost == pytest.approx(closure.unreachable_m2, rel=1e-6)  # what the report names, no more
    assert not flyable_space(rest, 0.3).closures
    assert rest.polygon.covers(shapely.Point(1.0, 2.0)) and not rest.polygon.covers(shapely.Point(6.0, 2.0))
    for error_m in (0.0, 0.3):
        outcome = make_plan(floor, PlanOptions(drones=None, position_error_m=error_m, leave_out_closed=True))
        assert outcome.plan.environment.polygon.equals(rest.polygon)
        assert outcome.plan.stats["left_out"] == [closure.describe()]
        assert verify_plan(outcome.plan).cleared


def test_a_floor_with_nothing_closed_is_left_as_it_is():
    floor = STANDARD_FLOORS["comb"]()
    assert without_closed_parts(floor, 0.3) == (floor, ())
