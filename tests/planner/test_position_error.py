"""Plans robust to a position error M: the robust view, the plan that still clears when its
waypoints move by M, and `fleet plan --position-error`."""

import dataclasses
import json

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from fleet.cli import main
from planner.floors.floorplan import floor_from_rings
from planner.geometry import robust
from planner.geometry.robust import nominal_clearance_m
from planner.plan_file import Plan, read_plan
from planner.planning import PlanOptions, make_plan
from planner.search.space import Space
from planner.verifier import verify_plan

# A U: two arms joined at the bottom. A point plan peeks into each arm from the exact corner of
# the partition; moved by 0.2 m it no longer sees the whole arm.
U_ROOM = [(0, 0), (9, 0), (9, 8), (6, 8), (6, 3), (3, 3), (3, 8), (0, 8)]
L_ROOM = Polygon([(0, 0), (10, 0), (10, 4), (4, 4), (4, 10), (0, 10)])
PILLAR_ROOM = Polygon([(0, 0), (12, 0), (12, 8), (0, 8)], [[(5, 3), (7, 3), (7, 5), (5, 5)]])
ERROR_M = 0.2


def _moved(plan: Plan, error_m: float, rng: np.random.Generator) -> Plan:
    """The plan with every waypoint moved by `error_m` in a random direction (a point plan)."""
    drones = []
    for d in plan.drones:
        angles = rng.uniform(0.0, 2 * np.pi, len(d.waypoints))
        wps = tuple(
            dataclasses.replace(w, x=w.x + error_m * np.cos(a), y=w.y + error_m * np.sin(a))
            for w, a in zip(d.waypoints, angles)
        )
        drones.append(dataclasses.replace(d, waypoints=wps))
    return dataclasses.replace(plan, drones=tuple(drones), position_error_m=0.0)


def _cleared_when_moved(plan: Plan, trials: int) -> int:
    rng = np.random.default_rng(7)
    return sum(verify_plan(_moved(plan, ERROR_M, rng), seeds=()).cleared for _ in range(trials))


def test_a_point_plan_fails_moved_by_0_2_m_and_the_robust_plan_does_not():
    floor = floor_from_rings(U_ROOM, name="u")
    point = make_plan(floor, PlanOptions(drones=1)).plan
    robust = make_plan(floor, PlanOptions(drones=1, position_error_m=ERROR_M)).plan
    assert point.position_error_m == 0.0 and robust.position_error_m == ERROR_M
    assert verify_plan(point, seeds=()).cleared
    assert not verify_plan(point, seeds=(), position_error_m=ERROR_M).cleared
    assert _cleared_when_moved(point, 8) < 8
    assert verify_plan(robust, seeds=()).cleared  # at its own M: the worst case over positions
    assert _cleared_when_moved(robust, 8) == 8


def _sample_in(poly: Polygon, n: int, rng: np.random.Generator) -> list[Point]:
    minx, miny, maxx, maxy = poly.bounds
    out: list[Point] = []
    while len(out) < n:
        p = Point(rng.uniform(minx, maxx), rng.uniform(miny, maxy))
        if poly.contains(p):
            out.append(p)
    return out


@pytest.mark.parametrize("free", [L_ROOM, PILLAR_ROOM], ids=["L", "pillar"])
@pytest.mark.parametrize("range_m", [None, 6.0])
def test_every_point_of_a_robust_view_is_seen_from_every_position_within_m(free, range_m):
    rng = np.random.default_rng(3)
    space = Space(free, sensor_range_m=range_m, position_error_m=0.3)
    point_space = Space(free, sensor_range_m=range_m)
    inside = free.buffer(-nominal_clearance_m(0.3, 0.3))
    fat = free.buffer(1e-9)
    for q in _sample_in(inside, 6, rng):
        view = space.view((q.x, q.y))
        assert 0 < view.area <= point_space.view((q.x, q.y)).area + 1e-9
        seen = _sample_in(view, 40, rng)
        for p in _sample_in(q.buffer(0.3).intersection(free), 25, rng):
            for x in seen:
                assert fat.contains(LineString([p, x])), (q, p, x)
                assert range_m is None or p.distance(x) <= range_m + 1e-9


def test_position_error_is_written_to_the_plan_and_verified_at_it(tmp_path, capsys):
    floor = tmp_path / "u.json"
    floor.write_text(json.dumps({"units": "m", "outer": [list(p) for p in U_ROOM]}))
    out = tmp_path / "out"
    assert main(["plan", str(floor), "-o", str(out), "--drones", "1", "--position-error", "0.2"]) == 0
    assert "position error 0.2 m" in capsys.readouterr().out
    plan = read_plan(out / "plan.json")
    assert plan.position_error_m == 0.2 and plan.stats["verified"] is True
    assert main(["verify", str(out / "plan.json")]) == 0
    assert "0.2" in capsys.readouterr().out


def test_negative_position_error_on_plan_is_one_line_and_exit_2(tmp_path, capsys):
    floor = tmp_path / "u.json"
    floor.write_text(json.dumps({"units": "m", "outer": [list(p) for p in U_ROOM]}))
    assert main(["plan", str(floor), "-o", str(tmp_path / "o"), "--position-error", "-1"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "fleet plan: error: --position-error must be 0 or more metres, got -1"
    ]


def test_no_robust_plan_says_so_in_one_line_naming_the_error(tmp_path, capsys):
    # A 2 m corridor with two pairs of 4 x 4 m rooms off 1.2 m doors: one drone clears it by
    # peeking into each room from its door line (a point plan); 0.45 m back from that line the
    # room's corners beside the door are hidden, and inside the room the corridor is.
    floor = tmp_path / "comb.json"
    top, bottom = [], []
    for cx in (3.0, 9.0):
        for y0, sign, side in ((2.0, 1, top), (0.0, -1, bottom)):
            y1, y2 = y0 + sign * 0.2, y0 + sign * 4.2
            side += [[cx - 0.6, y0], [cx - 0.6, y1], [cx - 2, y1], [cx - 2, y2], [cx + 2, y2], [cx + 2, y1]]
            side += [[cx + 0.6, y1], [cx + 0.6, y0]]
    ring = [[0, 0], [0, 2], *top, [12, 2], [12, 0], *reversed(bottom)]
    floor.write_text(json.dumps({"units": "m", "outer": ring}))
    assert main(["plan", str(floor), "-o", str(tmp_path / "p"), "--drones", "1", "--position-error", "0"]) == 0
    capsys.readouterr()
    code = main(["plan", str(floor), "-o", str(tmp_path / "o"), "--drones", "1", "--position-error", "0.45"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1
    assert "for drones anywhere within 0.45 m of their points" in err[0]


@pytest.mark.parametrize("arm_m", [0.7, 0.8, 0.9])
def test_a_kernel_point_keeps_the_position_error_inside_the_kernel(arm_m):
    # A narrow L: its kernel is the arm_m square at the bend; a point there sees both arms only
    # while the drone stays in it.
    ring = [(0, 0), (8, 0), (8, arm_m), (arm_m, arm_m), (arm_m, 8), (0, 8)]
    plan = make_plan(floor_from_rings(ring, name="narrow L"), PlanOptions(drones=1, position_error_m=0.3)).plan
    (only,) = plan.drones[0].waypoints
    assert 0.3 < only.x < arm_m - 0.3 and 0.3 < only.y < arm_m - 0.3
    assert verify_plan(plan, seeds=()).cleared


def test_of_a_fan_of_windows_ending_on_one_wall_only_the_outer_two_are_kept():
    # Seven windows from one vertex, in angle order: the first five end on wall 4, then one on
    # wall 2, one on no wall; a second vertex's two windows both stay (a run of two).
    angles = np.array([0.3, 0.1, 0.2, 0.0, 0.4, 0.5, 0.6, 1.0, 1.1])
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    vertex = np.array([7, 7, 7, 7, 7, 7, 7, 9, 9])
    wall = np.array([4, 4, 4, 4, 4, 2, -1, 5, 5])
    assert robust.fan_sides(vertex, u, wall).tolist() == [False, False, False, True, True, True, True, True, True]
