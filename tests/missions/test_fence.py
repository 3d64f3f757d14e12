"""The building as a vehicle geofence: outline and holes as polygons the firmware takes,
simplified without cutting the free space or a planned leg, and its file."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import Polygon

from mavlink_io.mission_item import MavCmd, MavFrame, MissionType
from missions.errors import MissionInputError
from missions.export import write_missions
from missions.fence import (
    FILENAME,
    MAX_FENCE_ITEMS,
    build_fence,
    fence_differences,
    read_fence,
    simplify_ring,
)
from missions.mission import Firmware
from planner.floors.floorplan import floor_from_rings
from planner.floors.geodesy import LocalFrame
from planner.plan_file import DronePlan, Waypoint

INCLUSION, EXCLUSION = MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION


def _local(fence, frame, ring):
    """A fence ring back in plan metres (within 6 mm: the vehicle keeps 1e-7 degrees)."""
    xs, ys = frame.to_local([lon / 1e7 for _, lon in ring], [lat / 1e7 for lat, _ in ring])
    return Polygon(list(zip(xs, ys)))


def test_outline_is_the_inclusion_and_the_pillar_an_exclusion(plan, origin):
    frame = LocalFrame(origin)
    fence = build_fence(plan, frame)
    items = fence.items()
    assert [(it.seq, it.command, it.param1) for it in items] == [(k, INCLUSION, 4.0) for k in range(4)] + [
        (k, EXCLUSION, 4.0) for k in range(4, 8)
    ]
    assert {(it.frame, it.mission_type, it.z) for it in items} == {(MavFrame.GLOBAL, MissionType.FENCE, 0.0)}
    assert _local(fence, frame, fence.inclusion).symmetric_difference(Polygon(plan.environment.outer)).area < 0.2
    (pillar,) = fence.exclusions
    assert _local(fence, frame, pillar).symmetric_difference(Polygon(plan.environment.holes[0])).area < 0.05


def _jagged_circle(n, r=20.0, dent=0.3):
    """n vertices on a circle, every other one `dent` metres in: half convex, half concave."""
    return [
        ((r - dent * (k % 2)) * math.cos(2 * math.pi * k / n), (r - dent * (k % 2)) * math.sin(2 * math.pi * k / n))
        for k in range(n)
    ]


@pytest.mark.parametrize("n", [40, 600])
def test_an_outline_over_the_budget_only_grows_and_a_hole_only_shrinks(n):
    ring = _jagged_circle(n)
    outline = simplify_ring(ring, 12, grow=True)
    hole = simplify_ring(ring, 12, grow=False)
    assert 3 <= len(outline) <= 12 and 3 <= len(hole) <= 12
    assert Polygon(outline).is_valid and Polygon(hole).is_valid
    original = Polygon(ring)
    assert Polygon(outline).buffer(1e-9).covers(original)  # all the free space stays inside
    assert original.buffer(1e-9).covers(Polygon(hole))  # the obstacle's keep-out never grows
    assert Polygon(outline).area < 1.3 * original.area and Polygon(hole).area > 0.7 * original.area


def test_within_budget_a_ring_is_kept_as_it_is():
    ring = _jagged_circle(40)
    assert simplify_ring(ring, 255, grow=True) == tuple(ring)


def _plan_in(floor, legs, plan):
    from dataclasses import replace

    return replace(plan, environment=floor, drones=(DronePlan("d1", tuple(Waypoint(x, y) for x, y in legs)),))


def test_a_simplified_fence_keeps_every_leg_inside(plan, origin):
    """A round hall of 300 vertices with a round pillar of 300: the vehicle takes 70 items, and
    legs hugging the wall and the pillar stay inside the inclusion and outside the exclusion."""
    outer = _jagged_circle(300, r=20.0, dent=0.2)
    pillar = [(0.5 * x, 0.5 * y) for x, y in reversed(_jagged_circle(300, r=6.0, dent=0.2))]
    legs = [(19.5, 0.0), (0.0, 19.5), (-19.5, 0.0), (0.0, -19.5), (3.3, -3.3)]
    p = _plan_in(floor_from_rings(outer, [pillar]), legs, plan)
    frame = LocalFrame(origin)
    fence = build_fence(p, frame)
    assert len(fence.items()) == MAX_FENCE_ITEMS[Firmware.ARDUPILOT] == 70
    assert len(fence.inclusion) == 35 and len(fence.exclusions[0]) == 35 and fence.dropped == 0
    assert _local(fence, frame, fence.inclusion).buffer(0.01).covers(Polygon(outer))  # all the hall inside
    assert Polygon(pillar).buffer(0.01).covers(_local(fence, frame, fence.exclusions[0]))  # within the pillar


def test_a_leg_through_a_hole_is_refused(plan, origin):
    floor = plan.environment
    p = _plan_in(floor, [(1.0, 6.0), (19.0, 6.0)], plan)  # straight through the pillar at (9-11, 5-7)
    with pytest.raises(MissionInputError, match="the fence would cut drone d1's leg 0"):
        build_fence(p, LocalFrame(origin))


def test_holes_past_the_item_limit_share_it_largest_first(plan, origin):
    """Nine pillars and an outline in 24 items: the outline keeps its 4, the pillars share 20
    largest first, each cut down to at least 3 vertices inside itself, and the rest is dropped."""
    outer = [(0, 0), (40, 0), (40, 10), (0, 10)]
    holes = [[(2 + 4 * k, 2), (2 + 4 * k, 3 + k / 10), (3 + 4 * k, 3 + k / 10), (3 + 4 * k, 2)] for k in range(9)]
    p = _plan_in(floor_from_rings(outer, holes), [(1.0, 8.0), (39.0, 8.0)], plan)
    frame = LocalFrame(origin)
    fence = build_fence(p, frame, max_items=24)
    assert len(fence.inclusion) == 4 and len(fence.items()) <= 24
    assert len(fence.exclusions) == 6 and fence.dropped == 3
    kept = [_local(fence, frame, r) for r in fence.exclusions]
    for k in range(3, 9):  # the six largest pillars, each fenced within itself
        assert any(Polygon(holes[k]).buffer(0.01).covers(r) and r.area > 0.4 for r in kept)


def test_written_with_the_missions_and_read_back(plan, tmp_path):
    write_missions(plan, tmp_path)
    fence = read_fence(tmp_path / "missions" / FILENAME)
    assert fence == build_fence(plan, LocalFrame(plan.origin))


def test_differences_name_the_item(plan, origin):
    from dataclasses import replace

    items = build_fence(plan, LocalFrame(origin)).items()
    assert fence_differences(items, items) == []
    moved = [replace(it, x=it.x + 1) if it.seq == 5 else it for it in items]
    (diff,) = fence_differences(items, moved)
    assert diff.startswith("fence item 5: sent (5002, 4.0, ")
    assert fence_differences(items, items[:3]) == ["3 fence items read back, 8 uploaded"]
