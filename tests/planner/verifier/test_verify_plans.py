"""Known-good plans are accepted and known-bad ones rejected, for the reason expected."""

import numpy as np
import pytest
from shapely.geometry import LineString, Point, box
from shapely.ops import unary_union
from verifier_helpers import (
    CELL_M,
    convex_room,
    floor,
    l_corridor,
    pillar_room,
    plan,
    ring_two_drones,
    room_tour,
    three_room_corridor,
)

from planner.verifier import Track, verify_plan, verify_tracks


def check(p, **kw):
    return verify_plan(p, cell_m=CELL_M, **kw)


def test_convex_room_one_static_drone_clears_at_once():
    report = check(plan(convex_room(), [(1.0, 1.0)]))
    assert report.cleared
    (nominal,) = report.timings
    assert nominal.cleared_at_s == 0.0 and nominal.contaminated_area_m2 == 0.0


def test_star_shaped_plus_cleared_at_once_from_its_centre_only():
    plus = floor(unary_union([box(0, 4, 10, 6), box(4, 0, 6, 10)]))
    assert check(plan(plus, [(5.0, 5.0)])).timings[0].cleared_at_s == 0.0
    assert not check(plan(plus, [(5.0, 8.0)])).cleared


def test_tracks_starting_late_wait_at_their_first_point():
    corridor = l_corridor()
    early = Track("d1", (0.0, 8.0), ((9.25, 0.75), (0.75, 0.75)))
    late = Track("d2", (5.0, 6.0), ((0.75, 9.25), (0.75, 9.0)))  # sees the y leg throughout
    report = verify_tracks(corridor, [early, late], cell_m=CELL_M)
    (flown,) = report.timings
    assert flown.name == "tracks" and flown.cleared and flown.cleared_at_s == 0.0
    alone = verify_tracks(corridor, [early], cell_m=CELL_M)
    assert alone.cleared and alone.timings[0].cleared_at_s > 6.0


def test_l_corridor_cleared_by_moving_to_the_corner():
    report = check(plan(l_corridor(), [(9.25, 0.75), (0.75, 0.75)]))
    assert report.cleared
    (nominal,) = report.timings
    # The far leg comes into full view only near the corner square (x < 1.5), 7.75 m away.
    assert 7.5 <= nominal.cleared_at_s <= 8.5


def test_l_corridor_rejected_when_the_drone_never_looks_round_the_corner():
    report = check(plan(l_corridor(), [(9.25, 0.75), (3.0, 0.75)]))
    assert not report.cleared
    (nominal,) = report.timings
    assert nominal.cleared_at_s is None
    # What stays is the hidden part of the other leg (x < 1.5, y well above 1.5).
    assert 5.0 < nominal.contaminated_area_m2 < 15.0
    (region,) = nominal.regions
    _, y0, x1, y1 = region.bbox
    assert x1 <= 1.5 + CELL_M and y0 >= 1.5 - CELL_M and y1 >= 9.5
    assert region.point[0] < 1.5 and region.point[1] > 1.5


@pytest.mark.parametrize("start", [(1.0, 1.0), (4.0, 1.0), (7.0, 7.0), (2.0, 4.0)])
def test_pillar_room_never_cleared_by_a_static_drone(start):
    report = check(plan(pillar_room(), [start]))
    assert not report.cleared
    assert report.timings[0].contaminated_area_m2 > 1.0


def test_pillar_room_not_cleared_by_one_drone_walking_round_it_twice():
    loop = [(1.5, 1.5), (6.5, 1.5), (6.5, 6.5), (1.5, 6.5)]
    report = check(plan(pillar_room(), loop * 2 + loop[:1]))
    assert not report.cleared
    (nominal,) = report.timings
    assert nominal.contaminated_area_m2 > 1.0
    assert nominal.end_s == pytest.approx(40.0)  # the whole walk was followed


def test_pillar_room_not_cleared_by_random_single_drone_tours():
    room = pillar_room()
    rng = np.random.default_rng(7)
    for _ in range(4):
        tour = [(1.0, 1.0)]
        while len(tour) < 7:
            q = tuple(rng.uniform(0.3, 7.7, 2))
            if room.polygon.contains(Point(q)) and room.polygon.covers(LineString([tour[-1], q])):
                tour.append(q)
        assert not check(plan(room, tour)).cleared


def test_two_drones_with_the_right_wait_clear_under_every_timing():
    report = check(ring_two_drones(guard_waits_for=2))
    assert report.cleared
    assert [t.name for t in report.timings] == ["nominal", "seed 0", "seed 1", "seed 2", "seed 3", "seed 4"]
    assert all(t.cleared for t in report.timings)
    # Different speeds give different clearing times: the timings really differ.
    assert len({round(t.cleared_at_s, 2) for t in report.timings}) > 1


def test_guard_leaving_too_early_is_caught_only_by_seeded_timings():
    report = check(ring_two_drones(guard_waits_for=1))
    nominal, *seeded = report.timings
    assert nominal.cleared  # the nominal timing hides the mistake
    assert not report.cleared
    failing = [t for t in seeded if not t.cleared]
    assert failing
    for t in failing:  # the left leg, left unguarded, is what stays contaminated
        assert any(r.point[0] < 2.0 and 2.0 < r.point[1] < 8.0 for r in t.regions)


def test_evader_slips_back_into_a_cleared_room_behind_the_drone():
    tour = room_tour(2.5, 7.0, 11.5)
    report = check(plan(three_room_corridor(), tour))
    assert not report.cleared
    (nominal,) = report.timings
    # The first room was seen whole from inside, yet it is contaminated at the end.
    assert any(r.bbox[0] <= 1.0 + CELL_M and r.bbox[3] >= 4.8 for r in nominal.regions)
    # A guard watching the corridor (and so every door) makes the same tour sound.
    assert check(plan(three_room_corridor(), tour, [(0.75, 0.75)])).cleared


def test_sensor_range_limits_what_is_seen():
    room = convex_room()  # 6 x 4 m
    assert check(plan(room, [(0.5, 2.0)])).cleared
    short = check(plan(room, [(0.5, 2.0)], sensor_range_m=3.0))
    assert not short.cleared
    (region,) = short.timings[0].regions
    assert region.bbox[0] >= 2.0 and abs(region.bbox[2] - 6.0) <= CELL_M
    walk = check(plan(room, [(0.5, 2.0), (5.5, 2.0)], sensor_range_m=3.0))
    assert walk.cleared and walk.timings[0].cleared_at_s > 0


def test_single_moving_drone_checks_one_timing_and_says_so():
    report = check(plan(l_corridor(), [(9.25, 0.75), (0.75, 0.75)], [(9.25, 1.0)]))
    assert len(report.timings) == 1 and report.notes


def test_floor_argument_replaces_the_plan_environment():
    p = plan(convex_room(), [(1.0, 1.0)])
    assert check(p).cleared
    assert not check(p, floor=pillar_room()).cleared


def test_waypoint_outside_the_free_space_is_a_problem():
    report = check(plan(l_corridor(), [(9.25, 0.75), (5.0, 5.0)]))
    assert not report.cleared and not report.timings
    assert any("waypoint 1" in p for p in report.problems)
    report = check(plan(l_corridor(), [(9.25, 0.75), (0.75, 9.25)]))  # cuts the inner corner
    assert any("segment" in p for p in report.problems)
