"""Plans fitted to an endurance: routes cut into legs, guards relieved, every swap make-before-break."""

import math
from dataclasses import replace

import pytest
from verifier_helpers import CELL_M, l_corridor, plan, ring_corridor

from planner.endurance import fit_endurance, flights_s
from planner.errors import EnduranceError, PlanFileError
from planner.floors.flyable import flyable_space
from planner.plan_file import DronePlan, Endurance, Plan, Relief, ReliefKind, WaitFor, Waypoint, plan_from_json
from planner.starts import min_gap
from planner.verifier import format_report, verify_plan
from planner.verifier.schedule import Timing, plan_tracks
from planner.verifier.separation import closest_approach

SEPARATION_M = min_gap(0.3)  # the default: 1.1 m at the plans' 0.3 m clearance


def _fit(p: Plan, endurance: Endurance, pad=None, separation_m=None) -> Plan:
    flyable = flyable_space(p.environment, p.clearance_m).reachable
    return fit_endurance(p, endurance, flyable, pad=pad, separation_m=separation_m)


def _ring_team() -> Plan:
    """d1 sweeps the ring's bottom and right legs (16 s) while d2 guards the left leg from (1, 5)."""
    return plan(ring_corridor(), [(1, 1), (9, 1), (9, 9)], [(1, 5)])


def _legs(p: Plan, first: str) -> list[tuple[float, float]]:
    """The route flown by `first` and the chain of drones relieving it, hand-over points once."""
    relief = next((r for r in p.reliefs if r.relieved == first), None)
    out = [(w.x, w.y) for w in p.drone(first).waypoints[: None if relief is None else relief.waypoint + 1]]
    while relief is not None:
        after = next((r for r in p.reliefs if r.relieved == relief.relief), None)
        rest = p.drone(relief.relief).waypoints[
            relief.relief_waypoint + 1 : None if after is None else after.waypoint + 1
        ]
        out += [(w.x, w.y) for w in rest]
        relief = after
    return out


def _on_route(points, route) -> bool:
    """Every point lies on `route`'s polyline, in order."""
    seg = 0
    for p in points:
        while seg < len(route) - 1:
            a, b = route[seg], route[seg + 1]
            if math.isclose(math.dist(a, p) + math.dist(p, b), math.dist(a, b), abs_tol=1e-6):
                break
            seg += 1
        else:
            return False
    return True


def test_a_long_route_is_cut_into_legs_each_fitting():
    route = [(0.75, 9.0), (0.75, 0.75), (9.0, 0.75), (0.75, 0.75), (0.75, 9.0)]  # 33 s there and back
    p = plan(l_corridor(), route)
    fitted = _fit(p, Endurance(20.0, 2.0), pad=(0.75, 0.75))
    budget = 18.0
    flights = flights_s(fitted)
    assert all(down - up <= budget + 1e-6 for up, down in flights.values())
    assert len(fitted.reliefs) == fitted.stats["spares"] >= 2
    assert all(r.kind is ReliefKind.LEG for r in fitted.reliefs[:-1])
    # The legs fly the old route, in order, and the search ends when it did but for each swap on a
    # leg (the old drone's 1.1 m out of the way, the relief's 1.1 m onto its point: 2.2 s at 1 m/s).
    legs = _legs(fitted, "d1")
    assert _on_route(legs, route) and legs[0] == route[0] and legs[-1] == route[-1]
    swaps_s = 2 * SEPARATION_M * sum(r.kind is ReliefKind.LEG for r in fitted.reliefs)
    assert max(d for _, d in flights.values()) <= max(d for _, d in flights_s(p).values()) + swaps_s + 1e-6
    report = verify_plan(fitted, cell_m=CELL_M)
    assert report.cleared and report.separation.distance_m >= SEPARATION_M - 1e-6
    for r in fitted.reliefs:
        old, new = fitted.drone(r.relieved), fitted.drone(r.relief)
        here, landing = old.waypoints[r.waypoint], old.waypoints[-1]
        stand_off = new.waypoints[r.approach_waypoint]
        assert old.lands and r.waypoint == len(old.waypoints) - 2 and r.approach_waypoint == r.relief_waypoint - 1
        assert (new.waypoints[r.relief_waypoint].x, new.waypoints[r.relief_waypoint].y) == (here.x, here.y)
        assert math.dist((stand_off.x, stand_off.y), (here.x, here.y)) == pytest.approx(SEPARATION_M)
        assert math.dist((landing.x, landing.y), (here.x, here.y)) == pytest.approx(SEPARATION_M)
        assert WaitFor(r.relief, r.approach_waypoint) in here.wait_for  # the old drone waits for its relief
        assert WaitFor(r.relieved, r.waypoint + 1) in stand_off.wait_for  # which waits for it to be out of the way
        assert new.takeoff_s == pytest.approx(r.takeoff_s) and r.takeoff_s < r.handover_s
    spots = [(fitted.drone(r.relief).waypoints[0].x, fitted.drone(r.relief).waypoints[0].y) for r in fitted.reliefs]
    assert spots[0] == (0.75, 0.75)  # the spares wait at the pad, side by side
    assert all(math.dist(a, b) >= SEPARATION_M - 1e-6 for i, a in enumerate(spots) for b in spots[:i])


def test_transits_fly_flyable_space():
    p = plan(l_corridor(), [(0.75, 0.75), (9.0, 0.75), (0.75, 0.75)])
    fitted = _fit(p, Endurance(14.0, 0.0), pad=(0.75, 9.0))
    flyable = flyable_space(p.environment, p.clearance_m).reachable
    from shapely.geometry import LineString

    for r in fitted.reliefs:
        transit = [(w.x, w.y) for w in fitted.drone(r.relief).waypoints[: r.relief_waypoint + 1]]
        assert flyable.buffer(1e-6).covers(LineString(transit))
    assert len(fitted.drone(fitted.reliefs[0].relief).waypoints) > 3  # round the corner, not through it


def test_guard_relieved_make_before_break_verifies():
    p = _ring_team()
    assert verify_plan(p, cell_m=CELL_M).cleared
    fitted = _fit(p, Endurance(16.0, 2.0), pad=(1.0, 9.0))
    kinds = {r.relieved: r.kind for r in fitted.reliefs}
    assert kinds["d1"] is ReliefKind.LEG and kinds["d2"] is ReliefKind.GUARD
    report = verify_plan(fitted, cell_m=CELL_M)
    assert report.cleared and len(report.swaps) == len(fitted.reliefs)
    assert all(s.held and s.nominal_gap_s >= 0 for s in report.swaps)


def _guard_relief(waits: bool) -> Plan:
    """d2 guards the ring's left leg while d1 sweeps it; s1 takes off at 14 s from the top-left
    corner and reaches d2's post at 18 s. Make-before-break: d2 lands only then; broken: at once."""
    p = _ring_team()
    d2 = DronePlan("d2", (Waypoint(1, 5, (WaitFor("s1", 1),) if waits else ()),), lands=True)
    s1 = DronePlan("s1", (Waypoint(1, 9), Waypoint(1, 5, (WaitFor("d2", 0),))), takeoff_s=14.0)
    return replace(
        p,
        drones=(p.drones[0], d2, s1),
        endurance=Endurance(30.0, 0.0),
        reliefs=(Relief("s1", "d2", 0, 1, ReliefKind.GUARD, 14.0, 18.0, 1),),
    )


def test_make_before_break_swap_accepted():
    report = verify_plan(_guard_relief(waits=True), cell_m=CELL_M)
    assert report.cleared
    (swap,) = report.swaps
    assert swap.held and swap.nominal_gap_s == pytest.approx(0.0)


def test_break_before_make_swap_rejected_with_the_uncovered_area():
    report = verify_plan(_guard_relief(waits=False), cell_m=CELL_M)
    assert not report.cleared
    (swap,) = report.swaps
    assert not swap.held and not swap.waits and swap.nominal_gap_s == pytest.approx(-18.0)
    assert swap.least_gap_s <= swap.nominal_gap_s
    assert f"d2 may leave {-swap.least_gap_s:.2f} s before s1 arrives" in swap.problem()
    nominal = report.timings[0]
    assert not nominal.cleared and nominal.contaminated_area_m2 > 1.0
    # What d2 left unguarded leaked into the bottom leg, behind d1, where nobody looks again.
    x0, y0, x1, y1 = nominal.regions[0].bbox
    assert y1 <= 2.05 and x0 >= 1.9 and x1 <= 8.1


def test_spare_on_the_ground_sees_nothing():
    """s1 waits at the top-left corner until 14 s: were it watching from t = 0 the broken swap would clear."""
    p = _guard_relief(waits=False)
    early = replace(p, drones=(*p.drones[:2], replace(p.drones[2], takeoff_s=0.0)))
    assert verify_plan(early, cell_m=CELL_M).timings[0].cleared
    assert not verify_plan(p, cell_m=CELL_M).timings[0].cleared


def test_transit_longer_than_the_budget_is_refused_in_one_line():
    p = plan(l_corridor(), [(0.75, 9.0), (0.75, 0.75), (9.0, 0.75)])
    with pytest.raises(EnduranceError) as err:
        _fit(p, Endurance(10.0, 3.0), pad=(9.0, 0.75))
    assert "cannot fit the" in str(err.value) and "transit from the spares' pad (9.00, 0.75)" in str(err.value)
    assert "\n" not in str(err.value)


def test_plan_file_records_who_relieves_whom_where_and_when():
    fitted = _fit(_ring_team(), Endurance(16.0, 2.0), pad=(1.0, 9.0))
    data = fitted.to_json()
    assert data["endurance_s"] == 16.0 and data["reserve_s"] == 2.0
    assert data["stats"]["spares"] == len(fitted.reliefs) and data["stats"]["longest_flight_s"] <= 14.0
    assert data["separation_m"] == SEPARATION_M
    guard = next(r for r in data["reliefs"] if r["relieves"] == "d2")
    assert guard["kind"] == "guard" and (guard["x"], guard["y"]) == (1, 5)
    assert guard["approach_waypoint"] == guard["relief_waypoint"] - 1
    # at its stand-off 1.1 s before d2's battery would run out: d2 still flies 1.1 m out of the way
    assert guard["handover_s"] <= 14.0 - SEPARATION_M + 1e-6 and 0 < guard["takeoff_s"] < guard["handover_s"]
    by_id = {d["id"]: d for d in data["drones"]}
    assert by_id["d2"]["lands"] is True and by_id[guard["relief"]]["takeoff_s"] == guard["takeoff_s"]
    assert "lands" not in by_id[guard["relief"]] and "takeoff_s" not in by_id["d1"]
    back = plan_from_json(data)
    assert back.reliefs == fitted.reliefs and back.endurance == fitted.endurance
    assert back.separation_m == fitted.separation_m
    assert [(d.id, d.takeoff_s, d.lands) for d in back.drones] == [(d.id, d.takeoff_s, d.lands) for d in fitted.drones]
    assert verify_plan(back, cell_m=CELL_M).cleared


def test_plan_file_refuses_a_relief_of_a_drone_that_does_not_land():
    data = _guard_relief(waits=True).to_json()
    data["drones"][1].pop("lands")
    with pytest.raises(PlanFileError, match=r"reliefs\[0\]: d2 must land after its last waypoint"):
        plan_from_json(data)
    data = _guard_relief(waits=True).to_json()
    data["reliefs"][0]["relief"] = "s9"
    with pytest.raises(PlanFileError, match=r"reliefs\[0\] names unknown \(s9, 1\)"):
        plan_from_json(data)


def test_no_endurance_leaves_the_file_as_it_was():
    data = _ring_team().to_json()
    assert not {"endurance_s", "reserve_s", "reliefs"} & data.keys()
    assert all(not {"lands", "takeoff_s"} & d.keys() for d in data["drones"])


def test_fitted_plan_keeps_drones_the_separation_apart():
    """Main's hand-over flew the relief onto the very point its guard held: 0.00 m apart."""
    fitted = _fit(_ring_team(), Endurance(16.0, 2.0), pad=(1.0, 9.0))
    assert fitted.separation_m == SEPARATION_M
    report = verify_plan(fitted, cell_m=CELL_M)
    assert report.cleared and report.separated
    assert report.separation.distance_m >= SEPARATION_M - 1e-6


def test_separation_below_two_clearances_is_refused_in_one_line():
    with pytest.raises(EnduranceError, match=r"^a separation of 0.5 m is less than two clearances \(0.6 m\)"):
        _fit(_ring_team(), Endurance(16.0, 2.0), pad=(1.0, 9.0), separation_m=0.5)


def test_plan_closer_than_its_separation_is_not_verified():
    """A hand-over at the post itself (plans before stand-offs) holds make-before-break, but
    puts two drones on one point: a plan promising 1.1 m is refused, saying so."""
    p = replace(_guard_relief(waits=True), separation_m=SEPARATION_M)
    report = verify_plan(p, cell_m=CELL_M)
    assert all(t.cleared for t in report.timings) and all(s.held for s in report.swaps)
    assert not report.separated and not report.cleared
    assert report.separation.distance_m == pytest.approx(0.0) and set(report.separation.drones) == {"d2", "s1"}
    lines = format_report(report, "plan.json")
    assert any(line.startswith("  problem: closest approach: ") and "separation 1.1 m" in line for line in lines)
    assert lines[-1] == "NOT VERIFIED: 0 of 6 timings leave contamination, drones closer than the separation"


def test_a_stand_off_whose_gap_opens_a_hole_is_rejected():
    """Every swap rule holds (s1 at its stand-off before d2 leaves, d2 out of the way before s1
    moves on), but s1 stands off down the bottom leg and takes d2's post the long way round:
    meanwhile the top leg's contamination runs down the unguarded left leg into the bottom leg,
    cleared before and never seen again."""
    p = _ring_team()
    d2 = DronePlan("d2", (Waypoint(1, 5, (WaitFor("s1", 1),)), Waypoint(1, 3.9)), lands=True)
    route = [(9, 1), (9, 9), (1, 9), (1, 5)]
    s1 = DronePlan("s1", (Waypoint(7, 1), Waypoint(5, 1, (WaitFor("d2", 1),)), *(Waypoint(*q) for q in route)), 10.0)
    hole = replace(
        p,
        drones=(p.drones[0], d2, s1),
        endurance=Endurance(30.0, 0.0),
        reliefs=(Relief("s1", "d2", 0, 5, ReliefKind.GUARD, 10.0, 12.0, 1),),
    )
    report = verify_plan(hole, cell_m=CELL_M)
    (swap,) = report.swaps
    assert swap.held and swap.nominal_gap_s == pytest.approx(0.0)
    assert not report.cleared
    nominal = report.timings[0]
    assert not nominal.cleared and nominal.contaminated_area_m2 > 5.0
    x0, y0, x1, y1 = nominal.regions[0].bbox
    assert y1 <= 2.05 and x0 >= 1.9 and x1 <= 8.1  # the bottom leg


def test_spares_wait_at_the_pad_side_by_side_and_take_off_apart():
    """Two guards equally far from the pad are due at once: on main both spares waited on the
    one pad point and took off from it together (0.00 m apart). Now each has its own spot."""
    p = plan(ring_corridor(), [(1, 1), (9, 1)], [(1, 5)], [(5, 9)])
    p = replace(p, drones=(replace(p.drones[0], takeoff_s=2.0), *p.drones[1:]))  # flies 8 s of 9: no relief
    fitted = _fit(p, Endurance(9.0, 0.0), pad=(1.0, 9.0))  # both guards 4 m from it, due at 7.9 s
    spares = [fitted.drone(r.relief) for r in fitted.reliefs if r.relieved in ("d2", "d3")]
    assert len(spares) == 2
    a, b = ((s.waypoints[0].x, s.waypoints[0].y) for s in spares)
    assert a == (1.0, 9.0) and math.dist(a, b) >= SEPARATION_M - 1e-6
    tracks = plan_tracks(fitted, Timing("nominal"))
    assert closest_approach(tracks).distance_m >= SEPARATION_M - 1e-6
