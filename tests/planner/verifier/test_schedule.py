"""Timings: arrival and departure times, wait_for, seeded speed scales, deadlocks."""

import numpy as np
import pytest
from verifier_helpers import CELL_M, convex_room, plan, ring_corridor

from planner.verifier import verify_plan
from planner.verifier.schedule import Timing, find_deadlock, plan_tracks, timings


def _at(track, t):
    return (
        float(np.interp(t, track.t_s, [p[0] for p in track.xy])),
        float(np.interp(t, track.t_s, [p[1] for p in track.xy])),
    )


def test_nominal_timing_flies_at_plan_speed_and_waits():
    p = plan(ring_corridor(), [(1, 1), (9, 1), (9, 9)], [(1, 1, [("d1", 2)]), (5, 1)], speed_m_s=2.0)
    d1, d2 = plan_tracks(p, Timing("nominal"))
    assert d1.t_s == (0.0, 4.0, 8.0) and d1.xy == ((1, 1), (9, 1), (9, 9))
    assert d2.t_s == (0.0, 8.0, 10.0)  # waits at (1, 1) until d1 reaches (9, 9)
    assert d2.xy == ((1, 1), (1, 1), (5, 1))


def test_wait_for_waypoint_zero_or_a_reached_event_does_not_delay():
    p = plan(convex_room(), [(1, 1), (5, 1)], [(1, 3, [("d1", 0)]), (5, 3)])
    _, d2 = plan_tracks(p, Timing("nominal"))
    assert d2.t_s == (0.0, 4.0)


@pytest.mark.parametrize("seed", range(8))
def test_seeded_timings_scale_speeds_and_respect_waits(seed):
    p = plan(ring_corridor(), [(1, 1), (9, 1), (9, 9)], [(1, 1, [("d1", 1)]), (1, 2), (5, 1)])
    d1, d2 = plan_tracks(p, Timing(f"seed {seed}", seed))
    for seg, length in enumerate((8.0, 8.0)):
        duration = d1.t_s[seg + 1] - d1.t_s[seg]
        assert length / 1.5 <= duration <= length / 0.5
    # d2 stays at (1, 1) until d1 reaches (9, 1).
    d1_at_1 = d1.t_s[1]
    assert _at(d2, d1_at_1 * 0.999) == pytest.approx((1, 1))
    assert d2.xy[1] == (1, 1) and d2.t_s[1] == pytest.approx(d1_at_1)


def test_seeded_timings_are_reproducible_and_differ_between_seeds():
    p = plan(ring_corridor(), [(1, 1), (9, 1), (9, 9)], [(1, 1), (1, 9)])
    assert plan_tracks(p, Timing("a", 3)) == plan_tracks(p, Timing("b", 3))
    assert plan_tracks(p, Timing("a", 3)) != plan_tracks(p, Timing("b", 4))
    assert [t.name for t in timings((7, 8))] == ["nominal", "seed 7", "seed 8"]


def test_cyclic_waits_are_a_deadlock():
    p = plan(convex_room(), [(1, 1, [("d2", 1)]), (5, 1)], [(1, 3, [("d1", 1)]), (5, 3)])
    cycle = find_deadlock(p)
    assert set(cycle) == {("d1", 1), ("d2", 1)}
    report = verify_plan(p, cell_m=CELL_M)
    assert not report.cleared and not report.timings
    assert report.deadlock == cycle and "deadlock" in report.problems[0]


def test_waiting_for_a_later_waypoint_of_the_same_drone_is_a_deadlock():
    p = plan(convex_room(), [(1, 1), (3, 1, [("d1", 2)]), (5, 1)])
    assert find_deadlock(p) == (("d1", 2),)
    assert find_deadlock(plan(convex_room(), [(1, 1), (3, 1), (5, 1, [("d1", 1)])])) is None


def test_a_longer_chain_of_waits_is_no_deadlock():
    p = plan(convex_room(), [(1, 1, [("d2", 1)]), (5, 1)], [(1, 3), (5, 3, [("d3", 1)]), (5, 2)], [(3, 2), (3, 3)])
    assert find_deadlock(p) is None
    d1, d2, _ = plan_tracks(p, Timing("nominal"))
    assert d1.t_s[1] == pytest.approx(d2.t_s[1]) == pytest.approx(4.0)


def test_closest_approach_is_exact_between_samples():
    from planner.verifier.separation import closest_approach
    from planner.verifier.tracks import Track

    a = Track("a", (0.0, 10.0), ((0.0, 0.0), (10.0, 0.0)))
    b = Track("b", (0.0, 10.0), ((10.0, 1.0), (0.0, 1.0)))  # they pass 1 m apart at t = 5
    waiting = Track("c", (20.0,), ((3.0, 4.0),))  # at its only point all along
    sep = closest_approach([a, b, waiting])
    assert (sep.distance_m, sep.t_s, sep.drones) == (pytest.approx(1.0), pytest.approx(5.0), ("a", "b"))
    assert closest_approach([a]) is None
